"""``evlog check``: a run and an expectation file in, a report out, one pass over the run."""

from __future__ import annotations

from pathlib import Path

from evlog.check.expectation_file import load_expectations
from evlog.check.expectations import (
    PEOPLE_METRICS,
    ExpectationFile,
    GridExpectation,
    MetricExpectation,
)
from evlog.check.grid_checks import GridCheck
from evlog.check.metrics import metric_check
from evlog.check.outcome import Check, FrameView
from evlog.check.people_metrics import PeopleScore
from evlog.check.people_truth import AnnotatedPeople, load_people
from evlog.check.recorded_truth import GroundTruth, find_recording, load_ground_truth
from evlog.check.report import CheckReport
from evlog.measurements import GridGeometry
from evlog.runs.grid_frames import chosen_frames
from evlog.runs.run_reader import read_run_info
from evlog.runs.selection import FrameRange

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
    people: AnnotatedPeople | None = None
    tolerance = float(info.config.get("sync", {}).get("tolerance", _DEFAULT_TOLERANCE_S))
    if expectations.metrics or expectations.people is not None:
        path, notes = find_recording(info, recording, expectations.recording)
        report.recording, report.notes = path, notes
        if expectations.metrics:
            truth = load_ground_truth(path)
            truth.check_grid(info.geometry)
        if expectations.people is not None:
            inputs = info.config.get("inputs", {})
            people = load_people(path, expectations.people, info.frame_id, inputs)
    checks = _checks(expectations, info.geometry, truth, people, tolerance)
    figures = _figures(expectations, info.geometry, people, tolerance)
    paired = paired_people = 0
    for frame in chosen_frames(info, FrameRange()):
        near = truth.near(frame.stamp_ns, tolerance) if truth is not None else None
        annotated = people.near(frame.stamp_ns, tolerance) if people is not None else None
        paired += near is not None
        paired_people += annotated is not None
        view = FrameView(info.geometry, frame, near, annotated)
        for check in (*checks, *figures):
            check.offer(view)
    if truth is not None:
        report.notes.append(
            f"ground truth: {truth.path} {truth.topic}, {paired} frames of the run paired "
            f"within {tolerance:g} s"
        )
    if people is not None:
        report.notes.append(_people_note(people, paired_people, tolerance, figures))
    report.outcomes = [check.outcome() for check in checks]
    return report


def _checks(
    expectations: ExpectationFile,
    geometry: GridGeometry,
    truth: GroundTruth | None,
    people: AnnotatedPeople | None,
    tolerance: float,
) -> list[Check]:
    """The evaluator of each expectation, in the file's order."""
    motion_tolerance = truth.motion_tolerance if truth is not None else 0.0
    checks: list[Check] = []
    for e in expectations.items:
        if isinstance(e, GridExpectation):
            checks.append(GridCheck(e, geometry))
        elif e.metric in PEOPLE_METRICS:
            assert people is not None
            assert expectations.people is not None
            checks.append(PeopleScore(e, people, expectations.people, geometry, tolerance))
        else:
            checks.append(metric_check(e, geometry, motion_tolerance))
    return checks


def _figures(
    expectations: ExpectationFile,
    geometry: GridGeometry,
    people: AnnotatedPeople | None,
    tolerance: float,
) -> list[PeopleScore]:
    """The three figures against annotated people, for the report's note (none without)."""
    source = expectations.people
    if people is None or source is None:
        return []
    return [
        PeopleScore(MetricExpectation(m, "", m), people, source, geometry, tolerance)
        for m in PEOPLE_METRICS
    ]


def _people_note(
    people: AnnotatedPeople, paired: int, tolerance: float, figures: list[PeopleScore]
) -> str:
    """One line: the annotated people's source, pairing, and the three figures."""
    values = []
    for figure in figures:
        value = figure.value()
        values.append(
            f"{figure.expectation.metric} " + ("undefined" if value is None else f"{value:.3f}")
        )
    lost = sum(people.unplaced.values())
    unplaced = "; ".join(f"{n} {why}" for why, n in people.unplaced.items())
    return (
        f"annotated people: {people.source}, {people.positions} positions at "
        f"{len(people.instants)} stamps ({lost} not placed{': ' + unplaced if lost else ''}), "
        f"{paired} frames of the run paired within {tolerance:g} s; " + ", ".join(values)
    )
