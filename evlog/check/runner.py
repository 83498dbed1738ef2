"""``evlog check``: a run and an expectation file in, a report out, one pass over the run."""

from __future__ import annotations

from pathlib import Path

from evlog.check.expectation_file import load_expectations
from evlog.check.expectations import GridExpectation
from evlog.check.grid_checks import GridCheck
from evlog.check.ground_truth import GroundTruth, find_recording, load_ground_truth
from evlog.check.metrics import metric_check
from evlog.check.outcome import Check, FrameView
from evlog.check.report import CheckReport
from evlog.export.request import chosen_frames
from evlog.export.selection import FrameRange
from evlog.output.run_reader import read_run_info

__all__ = ["check_run"]

_DEFAULT_TOLERANCE_S = 0.05


def check_run(run: Path, expect: Path, recording: Path | None = None) -> CheckReport:
    """Evaluate every expectation of the file ``expect`` on the run ``run``.

    ``recording``: the run's recording (for the ground truth), when it is neither
    where the expectation file's ``recording`` says nor beside the run.

    Raises:
        ConfigError: the expectation file is malformed, or names a place outside the
            run's grid.
        RecordingError: the run cannot be read; metrics are asked for and the
            recording cannot be found, is another one, or has no ground truth.

    """
    expectations = load_expectations(expect)
    info = read_run_info(run)
    report = CheckReport(run, expect)
    truth: GroundTruth | None = None
    if expectations.metrics:
        path, notes = find_recording(info, recording, expectations.recording)
        report.recording, report.notes = path, notes
        truth = load_ground_truth(path)
        truth.check_grid(info.geometry)
    motion_tolerance = truth.motion_tolerance if truth is not None else 0.0
    checks: list[Check] = [
        GridCheck(e, info.geometry)
        if isinstance(e, GridExpectation)
        else metric_check(e, info.geometry, motion_tolerance)
        for e in expectations.items
    ]
    tolerance = float(info.config.get("sync", {}).get("tolerance", _DEFAULT_TOLERANCE_S))
    paired = 0
    for frame in chosen_frames(info, FrameRange()):
        near = truth.near(frame.stamp_ns, tolerance) if truth is not None else None
        paired += near is not None
        view = FrameView(info.geometry, frame, near)
        for check in checks:
            check.offer(view)
    if truth is not None:
        report.notes.append(
            f"ground truth: {truth.path} {truth.topic}, {paired} frames of the run paired "
            f"within {tolerance:g} s"
        )
    report.outcomes = [check.outcome() for check in checks]
    return report
