"""Metrics of a run against its recording's ground truth, with thresholds.

Precision, recall and the two delays: docs/export_check.md#evlog-check-a-ci-gate-on-runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.cell_classes import CellClass, footprint
from evlog.check.expectations import DECISIONS, MetricExpectation
from evlog.check.grid_checks import place_cells
from evlog.check.outcome import FrameView, Outcome, bounds, share_outcome
from evlog.check.recorded_truth import AgentTruth
from evlog.evidence import Decision
from evlog.evidence.focal_sets import HS
from evlog.measurements import GridGeometry

__all__ = ["ClassScore", "DelayCheck", "StaticCheck", "metric_check"]

_TRUE_CLASSES: Final = {
    "human": (CellClass.STATIC_HUMAN, CellClass.MOBILE_HUMAN),
    "object": (CellClass.STATIC_OBJECT, CellClass.MOBILE_OBJECT),
    "free": (CellClass.FREE,),
}


class ClassScore:
    """Precision or recall of the decision for one class."""

    def __init__(self, expectation: MetricExpectation, geometry: GridGeometry) -> None:
        assert expectation.klass is not None
        self.expectation = expectation
        self._region: NDArray[np.bool_] | None = None
        if expectation.place is not None:
            self._region = np.zeros(geometry.shape, dtype=bool)
            self._region[place_cells(expectation.place, geometry, expectation.where)] = True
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
        if self._region is not None:
            truth &= self._region
            decided &= self._region
        self.hits += int((truth & decided).sum())
        self.decided += int(decided.sum())
        self.actual += int(truth.sum())
        self.frames += 1

    def outcome(self) -> Outcome:
        """The score against ``min`` / ``max``."""
        e = self.expectation
        base = self.decided if e.metric == "precision" else self.actual
        what = f"cells decided {e.klass}" if e.metric == "precision" else f"{e.klass} cells"
        scope = f"{e.cells} cells" + (f" of {e.place}" if e.place is not None else "")
        return share_outcome(
            e.name, self.hits, base, what, (e.minimum, e.maximum), bounds(e.minimum, e.maximum),
            f"{self.frames} frames with ground truth, {scope}",
        )  # fmt: skip


def _delay_threshold(e: MetricExpectation) -> str:
    parts = []
    if e.max_frames is not None:
        parts.append(f"<= {e.max_frames} frames")
    if e.max_seconds is not None:
        parts.append(f"<= {e.max_seconds:g} s")
    return ", ".join(parts)


@dataclass(slots=True)
class _Delay:
    """One delay: who, from which frame, to which (None: not yet), seen until when."""

    agent: str
    start: tuple[int, float]
    """``(frame index, seconds since the run's first frame)`` where it starts."""
    end: tuple[int, float] | None = None
    last: tuple[int, float] | None = None
    """The last frame of its window (the person in view, or still standing)."""
    note: str = ""

    def length(self) -> tuple[int, float]:
        """Frames and seconds from the start to the end (or to the window's end)."""
        stop = self.end or self.last or self.start
        return stop[0] - self.start[0], stop[1] - self.start[1]


def _over(e: MetricExpectation, frames: int, seconds: float) -> bool:
    """Whether ``frames`` / ``seconds`` exceed the expectation's allowance."""
    return (e.max_frames is not None and frames > e.max_frames) or (
        e.max_seconds is not None and seconds > e.max_seconds + 1e-9
    )


def _describe(d: _Delay) -> str:
    frames, seconds = d.length()
    if d.end is not None:
        text = f"frame {d.start[0]} -> {d.end[0]}: {frames} frames, {seconds:.2f} s"
    else:
        text = f"frame {d.start[0]} -> never (window of {frames} frames, {seconds:.2f} s)"
    return f"{d.agent}: {text}" + (f", {d.note}" if d.note else "")


def _delay_outcome(e: MetricExpectation, delays: Sequence[_Delay], nothing: str) -> Outcome:
    """The worst delay; a window that ended early, shorter than allowed, is not judged."""
    threshold = _delay_threshold(e)
    judged = [d for d in delays if d.end is not None or _over(e, *d.length())]
    kept = {id(d) for d in judged}
    detail = "; ".join(
        _describe(d) + ("" if id(d) in kept else " (too short to judge)") for d in delays
    )
    if not judged:
        why = nothing if not delays else f"nothing to judge ({len(delays)} windows too short)"
        return Outcome(e.name, passed=False, measured=why, threshold=threshold, detail=detail)
    never = [d for d in judged if d.end is None]
    if never:
        d = never[0]
        measured = f"never ({d.agent}, from frame {d.start[0]})"
        return Outcome(e.name, passed=False, measured=measured, threshold=threshold, detail=detail)
    worst = max(judged, key=_Delay.length)
    frames, seconds = worst.length()
    measured = f"{frames} frames, {seconds:.2f} s ({worst.agent}, from frame {worst.start[0]})"
    return Outcome(e.name, not _over(e, frames, seconds), measured, threshold, detail)


def _people(view: FrameView, name: str | None) -> list[AgentTruth]:
    assert view.truth is not None
    return [a for a in view.truth.agents if a.human and name in {None, a.name}]


class DelayCheck:
    """Detection delay: from a person entering the view to the decision human on it.

    Each entry into view opens a window that ends at the first frame whose decision
    is human on one of the person's cells, or when it leaves the view (a window
    shorter than the allowance, then, is not judged).
    """

    def __init__(self, expectation: MetricExpectation) -> None:
        self.expectation = expectation
        self._open: dict[str, _Delay] = {}
        self._delays: list[_Delay] = []

    def offer(self, view: FrameView) -> None:
        """Open, extend or close the window of each person of the frame's ground truth."""
        if view.truth is None:
            return
        here = (view.grid.index, view.grid.time_s)
        for agent in _people(view, self.expectation.agent):
            delay = self._open.get(agent.name)
            if not agent.in_view:
                self._open.pop(agent.name, None)
                continue
            if delay is None:
                delay = self._open[agent.name] = _Delay(agent.name, here)
                self._delays.append(delay)
            if delay.end is not None:
                continue
            delay.last = here
            cells = footprint(view.geometry, agent.x, agent.y, agent.radius)
            if any(view.grid.decision[c] == Decision.HUMAN for c in cells):
                delay.end = here

    def outcome(self) -> Outcome:
        """The worst delay against ``max_frames`` / ``max_seconds``."""
        agent = self.expectation.agent
        nothing = f"{agent} never enters the view" if agent else "no person enters the view"
        return _delay_outcome(self.expectation, self._delays, nothing)


@dataclass(slots=True)
class _Track:
    """What one person did, frame by frame: where, its class, its cell's label."""

    frames: list[tuple[int, float]] = field(default_factory=list)
    positions: list[tuple[float, float]] = field(default_factory=list)
    static: list[bool] = field(default_factory=list)
    """The ground truth says static human."""
    in_view: list[bool] = field(default_factory=list)
    labelled_hs: list[bool] = field(default_factory=list)
    """The max-mass label of one of its cells is Hs."""


class StaticCheck:
    """Time to static: from a person seen standing to its cell's max-mass label Hs.

    For each stay the ground truth calls static (it began where the person last
    moved more than the motion tolerance), each stretch of frames with the person in
    view is a window: the clock starts at its first frame and stops at the first
    frame one of the person's cells is Hs. A window that ends first, shorter than the
    allowance, is not judged.
    """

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
        for agent in _people(view, self.expectation.agent):
            track = self._tracks.setdefault(agent.name, _Track())
            cells = footprint(self.geometry, agent.x, agent.y, agent.radius)
            track.frames.append((view.grid.index, view.grid.time_s))
            track.positions.append((agent.x, agent.y))
            track.static.append(agent.cell_class == CellClass.STATIC_HUMAN)
            track.in_view.append(agent.in_view)
            track.labelled_hs.append(any(int(view.grid.label[c]) == HS for c in cells))

    def _stays(self, track: _Track) -> list[tuple[int, int, int]]:
        """``(stopped, static, end)`` positions in the track of each static stay."""
        stays = []
        n, i = len(track.frames), 0
        while i < n:
            if not track.static[i]:
                i += 1
                continue
            end = i
            while end + 1 < n and track.static[end + 1]:
                end += 1
            stopped = i
            while (
                stopped > 0
                and math.dist(track.positions[stopped - 1], track.positions[i])
                <= self.motion_tolerance
            ):
                stopped -= 1
            stays.append((stopped, i, end))
            i = end + 1
        return stays

    def outcome(self) -> Outcome:
        """The worst time to Hs against ``max_frames`` / ``max_seconds``."""
        delays = []
        for name, track in self._tracks.items():
            for stopped, static, end in self._stays(track):
                note = (
                    f"stopped at frame {track.frames[stopped][0]}, static in truth from "
                    f"frame {track.frames[static][0]}"
                )
                for first, last in _stretches(track.in_view, stopped, end):
                    delay = _Delay(name, track.frames[first], last=track.frames[last], note=note)
                    hs = next((k for k in range(first, last + 1) if track.labelled_hs[k]), None)
                    delay.end = None if hs is None else track.frames[hs]
                    delays.append(delay)
        agent = self.expectation.agent
        nothing = f"{agent or 'no person'} is seen standing long enough to be static"
        return _delay_outcome(self.expectation, delays, nothing)


def _stretches(flags: Sequence[bool], first: int, last: int) -> list[tuple[int, int]]:
    """The runs ``(start, end)`` of True in ``flags[first : last + 1]``."""
    runs = []
    k = first
    while k <= last:
        if not flags[k]:
            k += 1
            continue
        start = k
        while k + 1 <= last and flags[k + 1]:
            k += 1
        runs.append((start, k))
        k += 1
    return runs


def metric_check(
    expectation: MetricExpectation, geometry: GridGeometry, motion_tolerance: float
) -> ClassScore | DelayCheck | StaticCheck:
    """The evaluator of one metric expectation."""
    if expectation.metric in {"precision", "recall"}:
        return ClassScore(expectation, geometry)
    if expectation.metric == "detection_delay":
        return DelayCheck(expectation)
    return StaticCheck(expectation, geometry, motion_tolerance)
