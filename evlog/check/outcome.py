"""The outcome of one expectation, and the frame view every check looks at."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from evlog.check.people_truth import AnnotatedInstant
from evlog.check.recorded_truth import TruthFrame
from evlog.measurements import GridGeometry
from evlog.runs.grid_frames import GridFrame

__all__ = ["Check", "FrameView", "Outcome", "bounds", "polygon_mask", "share_outcome"]


@dataclass(frozen=True, slots=True)
class Outcome:
    """Whether an expectation held, what was measured, and against what."""

    name: str
    passed: bool
    measured: str
    threshold: str
    detail: str = ""
    """More on the measure (which frame, which agent, counts), for reports."""


def bounds(low: float | None, high: float | None) -> str:
    """A figure's allowed range as a report shows it: ``>= 0.5``, ``<= 0.2``, ``0.5..0.9``."""
    if high is None:
        return f">= {low:g}"
    if low is None:
        return f"<= {high:g}"
    return f"{low:g}..{high:g}"


def share_outcome(
    name: str,
    hits: int,
    base: int,
    what: str,
    limits: tuple[float | None, float | None],
    threshold: str,
    detail: str,
) -> Outcome:
    """The share ``hits`` of ``base`` ``what`` against ``limits`` (min, max; None: none).

    Undefined, and failed, when there is nothing to count (``base`` 0); the limits hold
    give or take 1e-12, so that a share written in the file as its decimal passes.
    """
    if base == 0:
        return Outcome(
            name,
            passed=False,
            measured=f"undefined: no {what}",
            threshold=threshold,
            detail=detail,
        )
    score = hits / base
    low, high = limits
    passed = (low is None or score >= low - 1e-12) and (high is None or score <= high + 1e-12)
    return Outcome(name, passed, f"{score:.3f} ({hits} of {base} {what})", threshold, detail)


def polygon_mask(geometry: GridGeometry, corners: NDArray[np.float64]) -> NDArray[np.bool_]:
    """``(rows, cols)`` True where a cell's centre lies inside the polygon ``corners``.

    ``corners``: ``(k, 2)`` metres, closed implicitly. Even-odd rule, by scanlines:
    on each row of centres, a centre is inside when an odd number of the polygon's
    edges cross the row to its left.
    """
    xs, ys = geometry.cell_centres()
    start, end = corners, np.roll(corners, -1, axis=0)
    y0, y1 = start[:, 1][None, :], end[:, 1][None, :]
    row_y = ys[:, None]
    # edges crossing each row: half-open in y, so a vertex on a row counts once
    crosses = (y0 <= row_y) != (y1 <= row_y)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (row_y - y0) / (y1 - y0)
    x_cross = start[:, 0][None, :] + t * (end[:, 0] - start[:, 0])[None, :]
    # a crossing that is not one sits right of every centre: it never counts
    beyond = xs[-1] + 1.0
    x_cross = np.sort(np.where(crosses, np.clip(x_cross, xs[0] - 1.0, beyond), beyond), axis=1)
    # one searchsorted for all rows: shift row r by r * span, rows stay apart
    span = beyond - xs[0] + 2.0
    rows, edges = x_cross.shape
    shift = np.arange(rows)[:, None] * span
    flat = (x_cross + shift).ravel()
    left = np.searchsorted(flat, (xs[None, :] + shift).ravel(), side="left").reshape(rows, -1)
    left -= (np.arange(rows) * edges)[:, None]
    mask: NDArray[np.bool_] = left % 2 == 1
    return mask


class FrameView:
    """One frame of the run with what checks derive from it, computed at most once."""

    def __init__(
        self,
        geometry: GridGeometry,
        grid: GridFrame,
        truth: TruthFrame | None,
        people: AnnotatedInstant | None = None,
    ) -> None:
        self.geometry = geometry
        self.grid = grid
        self.truth = truth
        self.people = people
        """The annotated people paired with the frame, in the run's frame."""
        self._classes: NDArray[np.uint8] | None = None
        self._in_view: NDArray[np.bool_] | None = None

    def classes(self) -> NDArray[np.uint8]:
        """``(rows, cols)`` true CellClass of each cell (the frame must have truth)."""
        assert self.truth is not None
        if self._classes is None:
            self._classes = self.truth.classes()
        return self._classes

    def in_view(self) -> NDArray[np.bool_]:
        """``(rows, cols)`` True where a cell's centre is in the stored field of view.

        All False when the run stores no field of view (made before it did).
        """
        if self._in_view is None:
            corners = self.grid.source.field_of_view
            if corners is not None and len(corners) >= 3:
                self._in_view = polygon_mask(self.geometry, corners)
            else:
                self._in_view = np.zeros(self.geometry.shape, dtype=bool)
        return self._in_view


class Check(Protocol):
    """An expectation being evaluated: it sees every frame, then gives its outcome."""

    def offer(self, view: FrameView) -> None:
        """Look at one frame of the run (frames come in order)."""

    def outcome(self) -> Outcome:
        """The verdict, once every frame has been offered."""
