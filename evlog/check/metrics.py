"""Metrics of a run against its recording's ground truth, with thresholds.

Each run frame is paired with the ground truth nearest its stamp (within the run's
``sync.tolerance``); frames with no ground truth near them are left out.

- **precision / recall** of the decision (spec section 6: unknown, human, object,
  free) for one class, over the frames asked for: true class human = STATIC_HUMAN or
  MOBILE_HUMAN, object = STATIC_OBJECT or MOBILE_OBJECT, free = FREE. Precision is
  the share of the cells decided that class that truly are; recall the share of the
  cells truly of that class decided so. ``cells`` narrows the cells counted: ``all``,
  ``decided`` (the decision is not unknown) or ``in_view`` (centre inside the field
  of view the run stores).
- **detection_delay**: for each person, from the first frame the ground truth has it
  in view until the first frame whose decision is human on one of its cells.
- **time_to_static**: for each time the ground truth makes a person static, from
  the frame it stopped (the first of the frames it stood within the ground truth's
  motion tolerance of that spot) until its cell's max-mass label is Hs, within that
  stay.

Delays are counted in frames and in seconds between the frames' stamps; the worst
person counts. A delay that never ends, or a measure with nothing to measure (no
person in view, no cell decided that class), fails.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Final

import numpy as np

from evlog.check.expectations import DECISIONS, MetricExpectation
from evlog.check.outcome import FrameView, Outcome
from evlog.evidence import Decision
from evlog.evidence.frames import HS
from evlog.measurements import GridGeometry
from evlog.simulate.ground_truth import CellClass, footprint

__all__ = ["ClassScore", "DelayCheck", "StaticCheck", "metric_check"]

_TRUE_CLASSES: Final = {
    "human": (CellClass.STATIC_HUMAN, CellClass.MOBILE_HUMAN),
    "object": (CellClass.STATIC_OBJECT, CellClass.MOBILE_OBJECT),
    "free": (CellClass.FREE,),
}


class ClassScore:
    """Precision or recall of the decision for one class."""

    def __init__(self, expectation: MetricExpectation) -> None:
        assert expectation.klass is not None
        self.expectation = expectation
        self._truth = np.array(_TRUE_CLASSES[expectation.klass], np.uint8)
        self._decision = DECISIONS[expectation.klass]
        self.hits = self.decided = self.actual = self.frames = 0

    def offer(self, view: FrameView) -> None:
        """Count the frame's cells, if it has ground truth and is in the range."""
        if view.truth is None or view.grid.index not in self.expectation.frames:
            return
        truth = np.isin(view.classes(), self._truth)
        decided = view.grid.decision == self._decision
        scope = self.expectation.cells
        if scope != "all":
            kept = view.in_view() if scope == "in_view" else view.grid.decision != Decision.UNKNOWN
            truth &= kept
            decided &= kept
        self.hits += int((truth & decided).sum())
        self.decided += int(decided.sum())
        self.actual += int(truth.sum())
        self.frames += 1

    def outcome(self) -> Outcome:
        """The score against ``min`` / ``max``."""
        e = self.expectation
        base = self.decided if e.metric == "precision" else self.actual
        threshold = _range(e.minimum, e.maximum)
        what = f"cells decided {e.klass}" if e.metric == "precision" else f"{e.klass} cells"
        if base == 0:
            return Outcome(
                e.name, False, f"undefined: no {what}", threshold,
                f"{self.frames} frames with ground truth, {e.cells} cells",
            )  # fmt: skip
        score = self.hits / base
        passed = (e.minimum is None or score >= e.minimum - 1e-12) and (
            e.maximum is None or score <= e.maximum + 1e-12
        )
        return Outcome(
            e.name, passed, f"{score:.3f} ({self.hits} of {base} {what})", threshold,
            f"{self.frames} frames with ground truth, {e.cells} cells",
        )  # fmt: skip


def _range(low: float | None, high: float | None) -> str:
    if high is None:
        return f">= {low:g}"
    if low is None:
        return f"<= {high:g}"
    return f"{low:g}..{high:g}"


def _delay_threshold(e: MetricExpectation) -> str:
    parts = []
    if e.max_frames is not None:
        parts.append(f"<= {e.max_frames} frames")
    if e.max_seconds is not None:
        parts.append(f"<= {e.max_seconds:g} s")
    return ", ".join(parts)


@dataclass(slots=True)
class _Delay:
    """One measured delay: who, from which frame to which (None: never)."""

    agent: str
    start: tuple[int, float]
    """``(frame index, seconds since the run's first frame)`` where it starts."""
    end: tuple[int, float] | None = None
    note: str = ""


def _delay_outcome(e: MetricExpectation, delays: Sequence[_Delay], nothing: str) -> Outcome:
    threshold = _delay_threshold(e)
    if not delays:
        return Outcome(e.name, False, nothing, threshold)

    def key(d: _Delay) -> tuple[float, float]:
        if d.end is None:
            return (math.inf, math.inf)
        return (d.end[0] - d.start[0], d.end[1] - d.start[1])

    worst = max(delays, key=key)
    detail = "; ".join(
        f"{d.agent}: frame {d.start[0]} -> "
        + ("never" if d.end is None else f"frame {d.end[0]}")
        + (f" ({d.note})" if d.note else "")
        for d in delays
    )
    if worst.end is None:
        return Outcome(e.name, False, f"never ({worst.agent}, from frame {worst.start[0]})",
                       threshold, detail)  # fmt: skip
    frames, seconds = key(worst)
    passed = (e.max_frames is None or frames <= e.max_frames) and (
        e.max_seconds is None or seconds <= e.max_seconds + 1e-9
    )
    measured = f"{int(frames)} frames, {seconds:.2f} s ({worst.agent})"
    return Outcome(e.name, passed, measured, threshold, detail)


class DelayCheck:
    """Detection delay: a person in view until the decision is human on its cells."""

    def __init__(self, expectation: MetricExpectation) -> None:
        self.expectation = expectation
        self._delays: dict[str, _Delay] = {}

    def offer(self, view: FrameView) -> None:
        """Start or end the delay of each person of the frame's ground truth."""
        if view.truth is None:
            return
        here = (view.grid.index, view.grid.time_s)
        for agent in view.truth.agents:
            if not agent.human or self.expectation.agent not in {None, agent.name}:
                continue
            delay = self._delays.get(agent.name)
            if delay is None:
                if not agent.in_view:
                    continue
                delay = self._delays[agent.name] = _Delay(agent.name, here)
            if delay.end is not None:
                continue
            cells = footprint(view.geometry, agent.x, agent.y, agent.radius)
            if any(view.grid.decision[c] == Decision.HUMAN for c in cells):
                delay.end = here

    def outcome(self) -> Outcome:
        """The worst delay against ``max_frames`` / ``max_seconds``."""
        agent = self.expectation.agent
        nothing = f"{agent} never enters the view" if agent else "no person enters the view"
        return _delay_outcome(self.expectation, list(self._delays.values()), nothing)


@dataclass(slots=True)
class _Track:
    """What one person did, frame by frame: where, its class, its cell's label."""

    frames: list[tuple[int, float]] = field(default_factory=list)
    positions: list[tuple[float, float]] = field(default_factory=list)
    static: list[bool] = field(default_factory=list)
    """The ground truth says static human."""
    labelled_hs: list[bool] = field(default_factory=list)
    """The max-mass label of its centre cell is Hs."""


class StaticCheck:
    """Time to static: a person stops until its cell's max-mass label is Hs."""

    def __init__(
        self, expectation: MetricExpectation, geometry: GridGeometry, motion_tolerance: float
    ) -> None:
        self.expectation = expectation
        self.geometry = geometry
        self.motion_tolerance = motion_tolerance
        """The ground truth's: how far (metres) a standing person may sway."""
        self._tracks: dict[str, _Track] = {}

    def offer(self, view: FrameView) -> None:
        """Record where each person is, and what the run says of its cell."""
        if view.truth is None:
            return
        for agent in view.truth.agents:
            if not agent.human or self.expectation.agent not in {None, agent.name}:
                continue
            track = self._tracks.setdefault(agent.name, _Track())
            cell = self.geometry.cell_of(agent.x, agent.y)
            track.frames.append((view.grid.index, view.grid.time_s))
            track.positions.append((agent.x, agent.y))
            track.static.append(agent.cell_class == CellClass.STATIC_HUMAN)
            track.labelled_hs.append(cell is not None and int(view.grid.label[cell]) == HS)

    def _delays(self, name: str, track: _Track) -> list[_Delay]:
        delays = []
        n = len(track.frames)
        i = 0
        while i < n:
            if not track.static[i] or (i > 0 and track.static[i - 1]):
                i += 1
                continue
            end = i
            while end + 1 < n and track.static[end + 1]:
                end += 1
            # the stay began where the person last moved more than the tolerance
            x, y = track.positions[i]
            start = i
            while (
                start > 0 and math.dist(track.positions[start - 1], (x, y)) <= self.motion_tolerance
            ):
                start -= 1
            delay = _Delay(name, track.frames[start], note=f"static in truth from frame "
                           f"{track.frames[i][0]}")  # fmt: skip
            hs = next((k for k in range(start, end + 1) if track.labelled_hs[k]), None)
            delay.end = None if hs is None else track.frames[hs]
            delays.append(delay)
            i = end + 1
        return delays

    def outcome(self) -> Outcome:
        """The worst time to Hs against ``max_frames`` / ``max_seconds``."""
        delays = [d for name, t in self._tracks.items() for d in self._delays(name, t)]
        agent = self.expectation.agent
        nothing = f"{agent or 'no person'} stands still long enough to be static in truth"
        return _delay_outcome(self.expectation, delays, nothing)


def metric_check(
    expectation: MetricExpectation, geometry: GridGeometry, motion_tolerance: float
) -> ClassScore | DelayCheck | StaticCheck:
    """The evaluator of one metric expectation."""
    if expectation.metric in {"precision", "recall"}:
        return ClassScore(expectation)
    if expectation.metric == "detection_delay":
        return DelayCheck(expectation)
    return StaticCheck(expectation, geometry, motion_tolerance)
