"""What one frame of a run gives its outputs: one typed record, and the sinks for it.

docs/architecture.md#types-records-and-dependencies.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Final, Protocol

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import CellReadings, PerceptionGrid
from evlog.measurements import Pose2D

__all__ = [
    "FRAME_COUNTS",
    "FrameCounts",
    "FrameRecord",
    "FrameSink",
    "SensorView",
    "TrackedCells",
]


@dataclass(frozen=True, slots=True)
class FrameCounts:
    """Per-frame counts, in the order of ``frames.csv`` and ``FrameStats``.

    What the sensor models made of the frame's readings, then what reading the
    recording found wrong around the frame (:class:`~evlog.measurements.FrameIssues`).
    Added up over a run (``+``) they are the run's totals.
    """

    depth_beams: int = 0
    """Beams of the depth scan."""
    invalid_ranges: int = 0
    """Beams with a NaN, negative or below ``range_min`` range (vacuous cells)."""
    no_return_ranges: int = 0
    """Beams with no return: ``+inf`` or beyond ``range_max`` (free up to the range)."""
    detections_placed: int = 0
    """Detections that put H in their cell."""
    detections_ignored: int = 0
    """Detections out of view, off the grid, on a wall or not finite."""
    sound_sources_kept: int = 0
    """Sound sources whose cone was drawn."""
    sound_sources_ignored: int = 0
    """Sound sources too faint, or with a non-finite bearing."""
    detections_dropped: int = 0
    """Detections of the frame's message that reading left out."""
    sound_sources_dropped: int = 0
    """Sound sources of the frame's message that reading left out."""
    skipped_before: int = 0
    """Depth messages that made no frame since the previous frame."""
    time_gap: int = 0
    """1: more than ``sync.max_gap`` seconds since the previous frame."""
    pose_jump: int = 0
    """1: the depth sensor moved faster than ``sync.max_speed`` since then."""

    def values(self) -> tuple[int, ...]:
        """The counts in :data:`FRAME_COUNTS` order."""
        return tuple(getattr(self, name) for name in FRAME_COUNTS)

    def __add__(self, other: FrameCounts) -> FrameCounts:
        return FrameCounts(*(a + b for a, b in zip(self.values(), other.values(), strict=True)))


FRAME_COUNTS: Final = tuple(f.name for f in fields(FrameCounts))
"""The names of :class:`FrameCounts`' fields, in order: ``frames.csv`` columns and
``evlog_msgs/msg/FrameStats`` fields."""


@dataclass(frozen=True, slots=True)
class TrackedCells:
    """The tracked cells (``timeline.cells``, ``timeline.points``) at one frame.

    Row ``i`` of each array is the run's ``i``-th tracked cell, in the order the
    sinks were given the cells.
    """

    masses: NDArray[np.float32]
    """``(k, 8)`` masses in FILTER_SETS order."""
    labels: NDArray[np.uint8]
    """``(k,)`` bitmasks of the max-mass sets."""
    decisions: NDArray[np.uint8]
    """``(k,)`` decisions (:class:`~evlog.evidence.Decision`: unknown, human, object, free)."""
    counters: NDArray[np.float64]
    """``(k,)`` staticity counters (frames or seconds)."""


@dataclass(frozen=True, slots=True)
class SensorView:
    """Where the depth sensor stood at a frame and what it could see, in the world."""

    pose: Pose2D
    """The depth sensor's pose in the grid's frame."""
    field_of_view: NDArray[np.float64]
    """``(k, 2)`` corners of its field of view out to the video model's range, metres."""


@dataclass(frozen=True, slots=True)
class FrameRecord:
    """Everything one frame of a run gives its outputs.

    The arrays are the filter's own: valid until the filter's next step, so a sink
    must use (or pack) them in :meth:`FrameSink.write`.
    """

    index: int
    """The frame's index in the run, from 0 (every frame the filter saw)."""
    stamp_ns: int
    """The frame's stamp: the depth message's header stamp, in nanoseconds."""
    perception: PerceptionGrid
    """The fused perception grid over Omega, eqs (1)-(2)."""
    planes: NDArray[np.float32]
    """``(8, rows, cols)`` the estimate's masses over Theta, FILTER_SETS order."""
    read: Callable[[], CellReadings]
    """Computes the estimate's label, decision and occupancy per cell (spec section 6),
    once per filter step (:meth:`~evlog.evidence.EvidentialFilter.readings`)."""
    conflict_eq2: float
    """Conflict mass moved onto F by the perception rule, eq (2), summed over cells."""
    conflict_eq13: float
    """Mass moved to "mobile" by eq (13) (free cells now seen occupied), summed."""
    conflict_eq14: float
    """Mass moved to F by eq (14) (occupied cells now seen free), summed."""
    mean_ignorance: float
    """The mean of ``m(Theta)`` over the grid's cells."""
    counts: FrameCounts
    tracked: TrackedCells | None = None
    """The tracked cells at this frame; None when the run tracks none."""
    view: SensorView | None = None
    """The depth sensor's pose and field of view, when known (runs from before the
    scene was written have none)."""
    perception_cdr: bytes | None = None
    """The ``/evlog/perception`` message already serialized, as another run of the
    same layouts holds it (a replay copies it instead of packing it again)."""
    evidence: NDArray[np.uint8] | None = None
    """``(rows, cols)``: 1 where a cell of :attr:`planes` is not vacuous, as the filter
    knows it (:meth:`~evlog.evidence.EvidentialFilter.evidence`); ``None``: unknown."""

    @property
    def readings(self) -> CellReadings:
        """The estimate's label, decision and occupancy per cell, read when asked for.

        A frame whose grid no output writes (``output.every``) and that no table or
        tracked cell reads costs no pass over the grid's cells.
        """
        return self.read()


class FrameSink(Protocol):
    """An output of a run that takes each frame's record, in frame order."""

    def write(self, record: FrameRecord) -> None:
        """Write what this output holds of ``record``'s frame."""
