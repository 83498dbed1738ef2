"""The CSV summaries of a run: ``frames.csv`` and ``timeline.csv``.

Their columns and number format: docs/outputs.md#the-csv-tables.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from typing import IO, Final, TypeVar

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import FILTER_SETS, Decision, theta_name, theta_set
from evlog.measurements import GridGeometry
from evlog.output.frame_record import FRAME_COUNTS, FrameRecord

__all__ = [
    "FRAMES_COLUMNS",
    "MAIN_SETS",
    "TIMELINE_COLUMNS",
    "FramesTable",
    "TimelineTable",
    "cell_centre",
    "float32_text",
    "float64_text",
    "seconds_text",
]

_SET_NAMES: Final = tuple(theta_name(s) for s in FILTER_SETS)
MAIN_SETS: Final = ("Hs", "Hm", "Hs+Hm", "Hs+Hm+Os+Om", "F")
"""The sets whose belief and plausibility ``timeline.csv`` reports."""


FRAMES_COLUMNS: Final = (
    "frame",
    "stamp_ns",
    "t",
    *(f"cells:{name}" for name in _SET_NAMES),
    "mean_ignorance",
    "conflict_eq2_sum",
    "conflict_eq13_sum",
    "conflict_eq14_sum",
    *FRAME_COUNTS,
)
"""The columns of ``frames.csv``, in order."""

TIMELINE_COLUMNS: Final = (
    "frame",
    "stamp_ns",
    "t",
    "row",
    "col",
    "x",
    "y",
    *(f"m:{name}" for name in _SET_NAMES),
    *(f"bel:{name}" for name in MAIN_SETS),
    *(f"pl:{name}" for name in MAIN_SETS),
    "label",
    "decision",
    "staticity_counter",
)
"""The columns of ``timeline.csv``, in order."""

_DECISION_NAMES: Final = {int(d): d.name.lower() for d in Decision}


_Float = TypeVar("_Float", np.float32, np.float64)


def _shortest(value: _Float) -> str:
    """The shortest decimal that reads back as ``value`` in its own precision."""
    if value == 0 or 1e-4 <= abs(value) < 1e16:
        return np.format_float_positional(value, unique=True, trim="-")
    return np.format_float_scientific(value, unique=True, trim="-")


def float32_text(value: float) -> str:
    """``0.6`` for the float32 nearest 0.6 (not ``0.600000024``); ``0`` for 0."""
    return _shortest(np.float32(value))


def float64_text(value: float) -> str:
    """The shortest decimal that reads back as the float64 ``value``; ``0`` for 0."""
    return _shortest(np.float64(value))


def seconds_text(ns: int) -> str:
    """Integer nanoseconds as exact decimal seconds: ``1500000000`` -> ``'1.5'``."""
    sign, ns = ("-", -ns) if ns < 0 else ("", ns)
    whole, part = divmod(ns, 10**9)
    return f"{sign}{whole}" if part == 0 else f"{sign}{whole}.{part:09d}".rstrip("0")


def _decimals(value: float) -> int:
    """Decimals of ``value``'s shortest float32 decimal (a grid's origin, resolution)."""
    text = float32_text(value)
    if "e" in text:
        return 9
    return len(text.partition(".")[2])


def cell_centre(geometry: GridGeometry, row: int, col: int) -> tuple[float, float]:
    """The centre of cell ``(row, col)`` in metres, rounded to the grid's own decimals.

    ``origin + (col + 0.5) * resolution`` in binary floating point is ``7.6e-08``
    where the centre is 0 (the origin and resolution are not exact binary
    fractions, and pass through the float32 of the grid message); the centre has
    one decimal more than the origin and resolution as written (``-3.8``, ``0.1``:
    two), to which it is rounded, at most nanometres.
    """
    x, y = geometry.centre_of(row, col)
    places = 1 + max(
        _decimals(geometry.resolution), _decimals(geometry.origin_x), _decimals(geometry.origin_y)
    )
    places = min(places, 9)
    return round(x, places), round(y, places)


class _Clock:
    """``t``: seconds since the first frame, from the first stamp seen (or given)."""

    __slots__ = ("first_ns",)

    def __init__(self, first_ns: int | None) -> None:
        self.first_ns = first_ns

    def since_first(self, stamp_ns: int) -> str:
        if self.first_ns is None:
            self.first_ns = stamp_ns
        return seconds_text(stamp_ns - self.first_ns)


class FramesTable:
    """Writes ``frames.csv`` row by row: a :class:`~evlog.output.frame_record.FrameSink`."""

    def __init__(self, stream: IO[str]) -> None:
        self._csv = csv.writer(stream, lineterminator="\n")
        self._csv.writerow(FRAMES_COLUMNS)
        self._clock = _Clock(None)
        self._masks = np.array(FILTER_SETS, np.int64)

    def write(self, record: FrameRecord) -> None:
        """The frame's row."""
        per_label = np.bincount(record.readings.label.reshape(-1), minlength=32)[self._masks]
        self._csv.writerow(
            [
                record.index,
                record.stamp_ns,
                self._clock.since_first(record.stamp_ns),
                *(int(n) for n in per_label),
                float64_text(record.mean_ignorance),
                float64_text(record.conflict_eq2),
                float64_text(record.conflict_eq13),
                float64_text(record.conflict_eq14),
                *record.counts.values(),
            ]
        )


class TimelineTable:
    """Writes ``timeline.csv``: the tracked ``cells`` of a grid, every frame.

    A :class:`~evlog.output.frame_record.FrameSink` for a run's tracked cells
    (:meth:`write`), or rows from any source of their masses (:meth:`write_cells`).
    ``first_stamp_ns``: the run's first frame, that ``t`` counts from (default: the
    first frame written).
    """

    def __init__(
        self,
        stream: IO[str],
        geometry: GridGeometry,
        cells: Sequence[tuple[int, int]],
        *,
        first_stamp_ns: int | None = None,
    ) -> None:
        self.cells = tuple(cells)
        self._centres = [
            (float64_text(x), float64_text(y))
            for x, y in (cell_centre(geometry, r, c) for r, c in self.cells)
        ]
        self._clock = _Clock(first_stamp_ns)
        self._csv = csv.writer(stream, lineterminator="\n")
        self._csv.writerow(TIMELINE_COLUMNS)
        main = [theta_set(name) for name in MAIN_SETS]
        # bel(A) and pl(A) are sums of the masses of the filter's sets inside / meeting A
        self._bel = np.array([[s & ~a == 0 for a in main] for s in FILTER_SETS], np.float64)
        self._pl = np.array([[s & a != 0 for a in main] for s in FILTER_SETS], np.float64)

    def write(self, record: FrameRecord) -> None:
        """The rows of the frame's tracked cells (none when it tracks none)."""
        tracked = record.tracked
        if tracked is not None:
            self.write_cells(
                record.index,
                record.stamp_ns,
                tracked.masses,
                tracked.labels,
                tracked.decisions,
                tracked.counters,
            )

    def write_cells(
        self,
        frame: int,
        stamp_ns: int,
        masses: NDArray[np.float32],
        labels: NDArray[np.uint8],
        decisions: NDArray[np.uint8],
        counters: NDArray[np.float64],
    ) -> None:
        """Rows for :attr:`cells`: masses ``(k, 8)``; labels, decisions, counters ``(k,)``.

        bel and pl are summed in float64 from the float32 masses, then written as
        the float32 they round to (the precision of the masses they come from).
        """
        m = masses.astype(np.float64)
        bel = (m @ self._bel).astype(np.float32)
        pl = (m @ self._pl).astype(np.float32)
        t = self._clock.since_first(stamp_ns)
        for i, ((row, col), (x, y)) in enumerate(zip(self.cells, self._centres, strict=True)):
            self._csv.writerow(
                [
                    frame,
                    stamp_ns,
                    t,
                    row,
                    col,
                    x,
                    y,
                    *(_shortest(v) for v in masses[i].astype(np.float32)),
                    *(_shortest(v) for v in bel[i]),
                    *(_shortest(v) for v in pl[i]),
                    theta_name(int(labels[i])),
                    _DECISION_NAMES.get(int(decisions[i]), str(int(decisions[i]))),
                    float64_text(float(counters[i])),
                ]
            )
