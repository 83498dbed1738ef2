"""Packages that import a module at the first use of its names: docs/architecture.md#start-up.

Importing one module of a package (the config imports ``evlog.recording.options``)
runs the package's ``__init__``, which must not import the rest. Each public name
still works as it did when the packages imported every module.
"""

from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import evlog

LAZY = ("evlog.evidence", "evlog.odometry", "evlog.recording", "evlog.ros", "evlog.sensors")
ROOT = Path(evlog.__file__).parent


def declared(package: str) -> dict[str, str]:
    """Each name the package's ``__init__`` imports for type checkers, and its module."""
    source = ROOT.joinpath(*package.split(".")[1:], "__init__.py").read_text(encoding="utf-8")
    names: dict[str, str] = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(package):
            names |= {alias.name: node.module for alias in node.names}
    return names


def loaded_by_importing(package: str) -> list[str]:
    """The evlog modules a fresh interpreter holds after ``import package``."""
    code = f"import json, sys, {package}\nprint(json.dumps([*sys.modules]))"
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    loaded: list[str] = json.loads(done.stdout)
    return [name for name in loaded if name.split(".")[0] == "evlog"]


@pytest.mark.parametrize("package", LAZY)
def test_importing_a_package_imports_none_of_its_modules(package: str) -> None:
    assert sorted(loaded_by_importing(package)) == sorted({"evlog", "evlog._lazy", package})


@pytest.mark.parametrize("package", LAZY)
def test_every_public_name_is_its_module_s_and_only_those_are(package: str) -> None:
    module = importlib.import_module(package)
    names = declared(package)
    assert sorted(names) == sorted(module.__all__)
    for name, where in names.items():
        assert getattr(module, name) is getattr(importlib.import_module(where), name), name
    assert set(names) <= set(dir(module))
    with pytest.raises(AttributeError, match=f"module {package!r} has no attribute 'nothing'"):
        _ = module.nothing


def test_a_name_spelled_as_its_module_stays_the_name_once_the_module_is_imported() -> None:
    """``evlog.recording.frames`` is the function, also after ``frames.py`` is imported
    by its own path (as the pipeline does) before the package's name is first used."""
    code = (
        "import evlog.recording.frames as first\n"
        "from evlog.recording import frames, open_recording\n"
        "import evlog.recording\n"
        "print(type(first).__name__, frames.__name__, evlog.recording.frames is frames)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert done.stdout.split() == ["function", "frames", "True"]


def test_a_submodule_not_exported_is_still_imported_from_its_package() -> None:
    from evlog.recording import detections  # noqa: PLC0415  (the import under test)

    assert detections.__name__ == "evlog.recording.detections"
