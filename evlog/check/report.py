"""The report of ``evlog check``: a table on stdout, and JUnit XML for CI systems."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from evlog.check.outcome import Outcome
from evlog.output.atomic import atomic_output

__all__ = ["CheckReport", "format_table", "write_junit"]


@dataclass(slots=True)
class CheckReport:
    """Every expectation's outcome, in the file's order, and where they came from."""

    run: Path
    expectations: Path
    recording: Path | None = None
    """The recording read for the ground truth, if any metric needed it."""
    outcomes: list[Outcome] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def failures(self) -> int:
        """How many expectations failed."""
        return sum(not o.passed for o in self.outcomes)

    @property
    def passed(self) -> bool:
        """Whether every expectation held."""
        return self.failures == 0


def _columns(rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return ["  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
            for row in rows]  # fmt: skip


def format_table(report: CheckReport) -> str:
    """The outcomes as a text table, and a closing count line."""
    rows = [("expectation", "result", "measured", "threshold")]
    rows += [
        (o.name, "pass" if o.passed else "FAIL", o.measured, o.threshold) for o in report.outcomes
    ]
    lines = _columns(rows)
    lines.insert(1, "-" * max(len(line) for line in lines))
    total = len(report.outcomes)
    lines.append(
        f"{report.expectations}: {total} expectations, {total - report.failures} passed, "
        f"{report.failures} failed"
    )
    return "\n".join(lines)


def write_junit(report: CheckReport, target: Path) -> None:
    """Write ``report`` as JUnit XML at ``target`` (atomically; replaces a file).

    One ``testsuite`` (the expectation file), one ``testcase`` per expectation with a
    ``failure`` for each that failed, the run, recording and details in ``system-out``;
    times are 0, so that the report depends only on the run and the expectations.
    """
    suite_name = report.expectations.name.removesuffix(".yaml").removesuffix(".expect")
    total, failures = str(len(report.outcomes)), str(report.failures)
    root = ET.Element("testsuites", name="evlog check", tests=total, failures=failures,
                      errors="0", time="0")  # fmt: skip
    suite = ET.SubElement(root, "testsuite", name=suite_name, tests=total, failures=failures,
                          errors="0", skipped="0", time="0")  # fmt: skip
    properties = ET.SubElement(suite, "properties")
    for name, value in (
        ("run", report.run),
        ("expectations", report.expectations),
        ("recording", report.recording or ""),
    ):
        ET.SubElement(properties, "property", name=name, value=str(value))
    log = []
    for outcome in report.outcomes:
        case = ET.SubElement(suite, "testcase", classname=f"evlog.check.{suite_name}",
                             name=outcome.name, time="0")  # fmt: skip
        if not outcome.passed:
            failure = ET.SubElement(
                case,
                "failure",
                message=f"measured {outcome.measured}; expected {outcome.threshold}",
            )
            failure.text = outcome.detail or None
        verdict = "pass" if outcome.passed else "FAIL"
        log.append(f"{verdict} {outcome.name}: {outcome.measured} ({outcome.detail})")
    ET.SubElement(suite, "system-out").text = "\n".join([*report.notes, *log])
    ET.indent(root)
    read = [p for p in (report.run, report.expectations, report.recording) if p is not None]
    with atomic_output(target, force=True, inputs=read) as scratch:
        ET.ElementTree(root).write(scratch, encoding="utf-8", xml_declaration=True)
