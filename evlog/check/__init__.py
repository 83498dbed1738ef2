"""Checking a run against expectations: the CI gate of ``evlog check``.

The file, the checks and the metrics: docs/export_check.md#evlog-check-a-ci-gate-on-runs.

>>> report = check_run(Path("out/paper.run.mcap"), Path("sample_data/paper.expect.yaml"))
>>> print(format_table(report)); report.passed
"""

from evlog.check.expectation_file import load_expectations
from evlog.check.expectations import ExpectationFile
from evlog.check.outcome import Outcome
from evlog.check.report import CheckReport, format_table, write_junit
from evlog.check.runner import check_run

__all__ = [
    "CheckReport",
    "ExpectationFile",
    "Outcome",
    "check_run",
    "format_table",
    "load_expectations",
    "write_junit",
]
