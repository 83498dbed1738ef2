"""Metrics on hand-made frames: precision and recall, delays, their windows."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pytest

from evlog.cell_classes import CellClass, encode_runs
from evlog.check.expectations import MetricExpectation, Place
from evlog.check.metrics import ClassScore, DelayCheck, StaticCheck
from evlog.check.outcome import FrameView
from evlog.check.recorded_truth import AgentTruth, TruthFrame
from evlog.evidence import Decision, theta_set
from evlog.measurements import GridGeometry
from evlog.runs.grid_frames import GridFrame
from evlog.runs.run_reader import RunFrame
from evlog.runs.selection import FrameRange

GEOMETRY = GridGeometry(5, 5, 1.0)
CELL = (2, 2)


@dataclass
class Step:
    """One hand-made frame: the person, the truth about it, what the run says."""

    x: float = 2.5
    static: bool = False
    in_view: bool = True
    label: str = "Theta"
    decision: Decision = Decision.UNKNOWN


def views(steps: Sequence[Step]) -> list[FrameView]:
    out = []
    for i, step in enumerate(steps):
        stamp = 10**9 * i
        label = np.full(GEOMETRY.shape, theta_set("Theta"), np.uint8)
        decision = np.full(GEOMETRY.shape, Decision.UNKNOWN, np.uint8)
        cell = (2, int(step.x))
        label[cell], decision[cell] = theta_set(step.label), step.decision
        masses = np.zeros((8, *GEOMETRY.shape), np.float32)
        source = RunFrame(stamp, None, masses, label, decision, None, None, None)
        grid = GridFrame(i, float(i), stamp, masses, label, decision,
                         np.zeros(GEOMETRY.shape, np.int8), source)  # fmt: skip
        kind = CellClass.STATIC_HUMAN if step.static else CellClass.MOBILE_HUMAN
        classes = np.zeros(GEOMETRY.shape, np.uint8)
        classes[cell] = kind
        agent = AgentTruth(
            "p", human=True, cell_class=int(kind), x=step.x, y=2.5, radius=0.1, in_view=step.in_view
        )
        truth = TruthFrame(stamp, GEOMETRY.shape, *encode_runs(classes), (agent,))
        out.append(FrameView(GEOMETRY, grid, truth))
    return out


def delay(metric: str, steps: Sequence[Step], **limits: int) -> tuple[bool, str, str]:
    expectation = MetricExpectation("m", "here", metric, **limits)  # type: ignore[arg-type]
    check = (
        DelayCheck(expectation)
        if metric == "detection_delay"
        else StaticCheck(expectation, GEOMETRY, motion_tolerance=0.05)
    )
    for view in views(steps):
        check.offer(view)
    outcome = check.outcome()
    return outcome.passed, outcome.measured, outcome.detail


def test_time_to_static_counts_from_the_stop() -> None:
    # walks until frame 3, stands from there; static in truth from 5; Hs at 7
    steps = [Step(x=0.5 + 0.5 * i) for i in range(4)]
    steps += [Step(x=2.0, static=i >= 5, label="Hs" if i >= 7 else "Hm") for i in range(4, 10)]
    steps[3].x = 2.0
    assert delay("time_to_static", steps, max_frames=4)[:2] == (
        True, "4 frames, 4.00 s (p, from frame 3)",
    )  # fmt: skip
    assert not delay("time_to_static", steps, max_frames=3)[0]


def test_time_to_static_windows_are_the_stretches_in_view() -> None:
    steps = [Step(x=2.0, static=True, label="Hm", in_view=i not in {2, 3}) for i in range(10)]
    steps[8].label = steps[9].label = "Hs"
    passed, measured, detail = delay("time_to_static", steps, max_frames=4)
    # frames 0-1 in view, too short to judge; then 4 -> Hs at 8
    assert (passed, measured) == (True, "4 frames, 4.00 s (p, from frame 4)")
    assert "frame 0 -> never (window of 1 frames, 1.00 s)" in detail
    assert "(too short to judge)" in detail
    assert not delay("time_to_static", steps, max_frames=0)[0]  # the first window is judged


def test_time_to_static_that_never_comes_fails() -> None:
    steps = [Step(x=2.0, static=True, label="Hm") for _ in range(10)]
    assert delay("time_to_static", steps, max_frames=5)[:2] == (
        False, "never (p, from frame 0)",
    )  # fmt: skip
    nobody_still = [Step(x=0.5 + 0.4 * i) for i in range(10)]
    assert delay("time_to_static", nobody_still, max_frames=5)[:2] == (
        False, "no person is seen standing long enough to be static",
    )  # fmt: skip


def test_detection_delay_per_entry_into_view() -> None:
    steps = [Step(in_view=2 <= i <= 5 or i == 8) for i in range(10)]
    steps[4].decision = steps[5].decision = Decision.HUMAN
    passed, measured, detail = delay("detection_delay", steps, max_frames=2)
    assert (passed, measured) == (True, "2 frames, 2.00 s (p, from frame 2)")
    assert "p: frame 8 -> never (window of 0 frames, 0.00 s) (too short to judge)" in detail
    assert not delay("detection_delay", steps, max_frames=1)[0]
    never_seen = [Step(in_view=False) for _ in range(4)]
    assert delay("detection_delay", never_seen, max_frames=1)[1] == "no person enters the view"


@pytest.mark.parametrize(
    ("metric", "klass", "scope", "measured"),
    [
        ("precision", "human", "all", "0.500 (1 of 2 cells decided human)"),
        ("recall", "human", "all", "1.000 (1 of 1 human cells)"),
        ("recall", "free", "all", "0.083 (2 of 24 free cells)"),
        ("recall", "free", "decided", "0.667 (2 of 3 free cells)"),
        ("precision", "object", "all", "undefined: no cells decided object"),
    ],
)
def test_precision_and_recall(metric: str, klass: str, scope: str, measured: str) -> None:
    (view,) = views([Step(decision=Decision.HUMAN)])
    view.grid.decision[0, 0] = Decision.HUMAN  # a false alarm on free floor
    view.grid.decision[0, 1:3] = Decision.FREE
    expectation = MetricExpectation(
        "m", "here", metric, klass, scope, frames=FrameRange(), minimum=0.0
    )
    score = ClassScore(expectation, GEOMETRY)
    score.offer(view)
    assert score.outcome().measured == measured


def wall_view() -> FrameView:
    """Row 4 is a wall (static object); the run decides it object but at (4, 0)."""
    (view,) = views([Step(decision=Decision.HUMAN)])
    truth = view.truth
    assert truth is not None
    classes = truth.classes()
    classes[4, :] = CellClass.STATIC_OBJECT
    wall = TruthFrame(truth.stamp_ns, truth.shape, *encode_runs(classes), truth.agents)
    view = FrameView(GEOMETRY, view.grid, wall)
    view.grid.decision[4, :] = Decision.OBJECT
    view.grid.decision[4, 0] = Decision.HUMAN  # where a sound cone lingers
    view.grid.decision[3, 3] = Decision.OBJECT  # an obstacle that is not
    return view


@pytest.mark.parametrize(
    ("metric", "region", "measured"),
    [
        ("recall", None, "0.800 (4 of 5 object cells)"),
        ("precision", None, "0.800 (4 of 5 cells decided object)"),
        ("recall", Place("cells", (4.0, 4.0), (1.0, 4.0)), "1.000 (4 of 4 object cells)"),
        ("recall", Place("metres", (0.0, 1.0), (4.0, 5.0)), "0.000 (0 of 1 object cells)"),
        (
            "precision",
            Place("cells", (3.0, 4.0), (3.0, 3.0)),
            "0.500 (1 of 2 cells decided object)",
        ),
    ],
)
def test_object_scores_in_a_region(metric: str, region: Place | None, measured: str) -> None:
    expectation = MetricExpectation(
        "m", "here", metric, "object", "all", region, FrameRange(), minimum=0.5
    )
    score = ClassScore(expectation, GEOMETRY)
    score.offer(wall_view())
    outcome = score.outcome()
    assert outcome.measured == measured
    assert outcome.passed == (float(measured.split(maxsplit=1)[0]) >= 0.5)
    if region is not None:
        assert str(region) in outcome.detail
