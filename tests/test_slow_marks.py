"""``make test`` keeps a fast test of each fault: every row of docs/robustness.md's
tables names a test that is not marked slow (``tests/conftest.py``'s ``SLOW``, or a
``slow`` mark on the test or its module)."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from tests.conftest import PROPERTIES, SLOW

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = re.compile(r"(tests/[\w/]+\.py)?(?:::(\w+))?")


def marked_slow(path: str, name: str | None) -> bool:
    """Whether the test ``path::name`` (or every test of ``path``) is left out of make test."""
    if f"{path}::{name}" in (*SLOW, *PROPERTIES):
        return True
    module = importlib.import_module(path.removesuffix(".py").replace("/", "."))
    marks = getattr(module, "pytestmark", [])
    marks = list(marks) if isinstance(marks, list) else [marks]
    if name is not None:
        marks += getattr(getattr(module, name), "pytestmark", [])
    return any(mark.name == "slow" for mark in marks)


def rows() -> list[tuple[str, list[tuple[str, str | None]]]]:
    """Each table row of docs/robustness.md that names tests: its first cell, its tests."""
    found = []
    for line in (ROOT / "docs" / "robustness.md").read_text(encoding="utf-8").splitlines():
        if not line.startswith("| ") or "tests/" not in line:
            continue
        path, tests = "", []
        for match in REFERENCE.finditer(line.rsplit(" | ", 1)[-1]):
            path = match.group(1) or path
            if path and (match.group(1) or match.group(2)):
                tests.append((path, match.group(2)))
        found.append((line.split(" | ", 1)[0].strip("| ")[:60], tests))
    return found


def test_the_doc_has_rows_of_tests() -> None:
    assert len(rows()) > 50
    assert marked_slow("tests/check/test_leg_benchmark.py", None)  # its pytestmark
    assert marked_slow(
        "tests/test_real_logs.py", "test_leg_benchmark_every_scan_the_pose_covers_makes_a_frame"
    )
    assert not marked_slow("tests/test_real_logs.py", "test_corridor_every_scan_makes_a_frame")


@pytest.mark.parametrize(("fault", "tests"), rows(), ids=lambda x: x if isinstance(x, str) else "")
def test_every_fault_of_the_robustness_doc_keeps_a_fast_test(
    fault: str, tests: list[tuple[str, str | None]]
) -> None:
    assert any(not marked_slow(path, name) for path, name in tests), (fault, tests)
