"""Checking a run against expectations: the CI gate of ``evlog check``.

An expectation file (:mod:`~evlog.check.expectation_file`, read into the records of
:mod:`~evlog.check.expectations`) says what the grid must show
in places at frames (:mod:`~evlog.check.grid_checks`) and how well the run must do
against its recording's ground truth (:mod:`~evlog.check.metrics`, with
:mod:`~evlog.check.recorded_truth`). :func:`check_run` evaluates them in one pass over
the run; :mod:`~evlog.check.report` prints the table and writes JUnit XML.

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
