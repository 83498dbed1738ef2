"""The expectations of ``evlog check`` as checked records: on the grid, and metrics."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

from evlog.check.people_truth import PeopleSource
from evlog.evidence import Decision
from evlog.runs.selection import FrameRange

__all__ = [
    "CELL_SCOPES",
    "CLASSES",
    "DECISIONS",
    "METRICS",
    "PEOPLE_METRICS",
    "TRUTH_METRICS",
    "Condition",
    "ExpectationFile",
    "GridExpectation",
    "MetricExpectation",
    "Place",
    "When",
]

DECISIONS: Final = {d.name.lower(): int(d) for d in Decision}
"""Decision names as the file writes them -> their values in the run's grid."""
TRUTH_METRICS: Final = ("precision", "recall", "detection_delay", "time_to_static")
"""Metrics against the simulated ground truth (``evlog_msgs/msg/GroundTruth``)."""
PEOPLE_METRICS: Final = ("people_mobile", "static_mobile", "control_mobile")
"""Metrics against annotated people (:mod:`~evlog.check.people_truth`)."""
METRICS: Final = TRUTH_METRICS + PEOPLE_METRICS
CLASSES: Final = ("human", "object", "free")
CELL_SCOPES: Final = ("all", "decided", "in_view")


@dataclass(frozen=True, slots=True)
class When:
    """A frame of the run: by index, by seconds since the first frame, or by stamp."""

    kind: str
    """``frame``, ``time`` or ``stamp``."""
    value: float

    def __str__(self) -> str:
        if self.kind == "frame":
            return f"frame {int(self.value)}"
        return f"t = {self.value:g} s" if self.kind == "time" else f"stamp {self.value:.3f}"


@dataclass(frozen=True, slots=True)
class Place:
    """One cell, the cell of a world point, or a rectangle of cells or of metres."""

    kind: str
    """``cell``, ``point``, ``cells`` (rows / cols, inclusive) or ``metres``."""
    a: tuple[float, float]
    """The cell ``(row, col)`` or point ``(x, y)``; rectangles: rows or x range."""
    b: tuple[float, float] | None = None
    """Rectangles: the cols or y range."""

    def __str__(self) -> str:
        if self.kind == "cell":
            return f"cell ({int(self.a[0])}, {int(self.a[1])})"
        if self.kind == "point":
            return f"point ({self.a[0]:g}, {self.a[1]:g}) m"
        assert self.b is not None
        if self.kind == "cells":
            return (
                f"rows {int(self.a[0])}..{int(self.a[1])} x cols {int(self.b[0])}..{int(self.b[1])}"
            )
        return f"x {self.a[0]:g}..{self.a[1]:g} m, y {self.b[0]:g}..{self.b[1]:g} m"


@dataclass(frozen=True, slots=True)
class Condition:
    """What a cell must show: all of its parts hold."""

    labels: tuple[str, ...] = ()
    """Max-mass label: one of these set names (empty: any)."""
    decisions: tuple[str, ...] = ()
    """Decision: one of these names (empty: any)."""
    ranges: tuple[tuple[str, float, float], ...] = ()
    """``(field, min, max)``: the field's value within, inclusive."""

    def __str__(self) -> str:
        parts = []
        if self.labels:
            parts.append("label " + " or ".join(self.labels))
        if self.decisions:
            parts.append("decision " + " or ".join(self.decisions))
        parts += [f"{name} in [{lo:g}, {hi:g}]" for name, lo, hi in self.ranges]
        return ", ".join(parts)


@dataclass(frozen=True, slots=True)
class GridExpectation:
    """What the grid shows at one frame in one place."""

    name: str
    where: str
    """``file: expect[i]``, for errors."""
    when: When
    place: Place
    condition: Condition
    count: tuple[int | None, int | None] | None
    """Regions: (min, max) cells meeting the condition; None: all of them."""


@dataclass(frozen=True, slots=True)
class MetricExpectation:
    """A measure of the run against its recording's ground truth, with thresholds."""

    name: str
    where: str
    metric: str
    klass: str | None = None
    """precision / recall: ``human``, ``object`` or ``free``."""
    cells: str = "all"
    """precision / recall: which cells count (:data:`CELL_SCOPES`)."""
    place: Place | None = None
    """precision / recall: only the cells of this region (None: the whole grid)."""
    frames: FrameRange = field(default_factory=FrameRange)
    minimum: float | None = None
    maximum: float | None = None
    agent: str | None = None
    """Delays: the person (ground-truth agent name); None: every person."""
    max_frames: int | None = None
    max_seconds: float | None = None


@dataclass(frozen=True, slots=True)
class ExpectationFile:
    """A checked expectation file."""

    path: Path
    recording: Path | None
    """Its ``recording`` key, resolved against the file's folder."""
    items: tuple[GridExpectation | MetricExpectation, ...]
    """In the file's order."""
    people: PeopleSource | None = None
    """Its ``people`` key: where annotated people come from (None: no such key)."""

    @property
    def metrics(self) -> tuple[MetricExpectation, ...]:
        """The expectations that need the simulated ground truth."""
        return tuple(
            e for e in self.items if isinstance(e, MetricExpectation) and e.metric in TRUTH_METRICS
        )

    @property
    def people_metrics(self) -> tuple[MetricExpectation, ...]:
        """The expectations that need annotated people."""
        return tuple(
            e for e in self.items if isinstance(e, MetricExpectation) and e.metric in PEOPLE_METRICS
        )
