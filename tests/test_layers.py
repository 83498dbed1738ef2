"""evlog's layers import downwards only, and no module imports itself round a cycle.

The order, lowest first, is the one docs/architecture.md shows. Every import counts,
those under ``TYPE_CHECKING`` and inside functions too: a type-only arrow still
makes each side know the other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import evlog

LAYERS = [
    {"evlog", "errors", "settings", "yaml_file", "interrupts", "allocator", "_compile", "_lazy"},
    {"measurements", "evidence", "cell_classes"},
    {"ros", "sensors", "odometry"},
    {"recording"},
    {"output"},
    {"runs"},
    {"config", "grid_choice"},
    {"pipeline"},
    {"run_replay", "batch", "simulate", "check", "export"},
    {"cli", "__main__"},
]
ROOT = Path(evlog.__file__).parent
MODULES = {
    ".".join(("evlog", *p.relative_to(ROOT).with_suffix("").parts)).removesuffix(".__init__"): p
    for p in sorted(ROOT.rglob("*.py"))
}


def layer(module: str) -> int:
    top = module.split(".")[1] if "." in module else module
    found = [i for i, names in enumerate(LAYERS) if top in names]
    assert found, f"{module} is in no layer: add {top!r} to LAYERS and docs/architecture.md"
    return found[0]


def imports(module: str) -> set[str]:
    """The evlog modules ``module`` imports (a name imported from a package: the package)."""
    found = set()
    for node in ast.walk(ast.parse(MODULES[module].read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [f"{node.module}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in names:
            target = name
            while target not in MODULES and "." in target:
                target = target.rsplit(".", 1)[0]
            if target in MODULES and target != module:
                found.add(target)
    return found


def test_every_module_belongs_to_a_layer_and_imports_none_above_its_own() -> None:
    above = [
        f"{module} (layer {layer(module)}) imports {other} (layer {layer(other)})"
        for module in MODULES
        for other in sorted(imports(module))
        if layer(other) > layer(module)
    ]
    assert above == []


def test_no_import_cycle() -> None:
    graph = {module: imports(module) for module in MODULES}
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            cycle = path[path.index(module) :]
            raise AssertionError(" -> ".join([*cycle, module]))
        if module not in done:
            for other in sorted(graph[module]):
                visit(other, [*path, module])
            done.add(module)

    for module in MODULES:
        visit(module, [])


def test_the_output_layer_reads_no_run() -> None:
    """``evlog/output/`` writes; reading runs back is :mod:`evlog.runs`' alone."""
    readers = {m for m in MODULES if m.startswith("evlog.output")}
    assert not {other for m in readers for other in imports(m) if other.startswith("evlog.runs")}
