"""Grid messages that cover only the cells that say something: windows of the run's grid.

Every cell outside a message's window is exactly vacuous, so a reader that pastes the
window into a vacuous grid gets the full grid back, bit for bit. See docs/outputs.md.
"""

from __future__ import annotations

import json
from typing import Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled, inline
from evlog.evidence.focal_sets import THETA
from evlog.measurements import GridGeometry

__all__ = [
    "GRID_METADATA_KEY",
    "VACUOUS_DECISION",
    "VACUOUS_LABEL",
    "VACUOUS_OCCUPANCY",
    "Window",
    "estimate_window",
    "geometry_record",
    "perception_window",
]

GRID_METADATA_KEY: Final = "grid"
"""The key of the run's ``evlog`` metadata that holds the full grid (JSON): its rows,
columns, resolution, origin and frame, and what its messages' windows mean."""

VACUOUS_LABEL: Final = THETA
"""The label of a vacuous cell: Theta, the set that holds all its mass."""
VACUOUS_DECISION: Final = 0
"""The decision of a vacuous cell: unknown."""
VACUOUS_OCCUPANCY: Final = -1
"""The occupancy of a vacuous cell: unknown (m(Theta) = 1 > 0.5)."""

_ONE: Final = int(np.float32(1.0).view(np.uint32))
"""The bits of float32 1.0: a vacuous cell's mass on its last set (Omega, Theta)."""


class Window(NamedTuple):
    """The rows ``[row, row + rows)`` and columns ``[col, col + cols)`` of a grid."""

    row: int
    col: int
    rows: int
    cols: int

    @classmethod
    def whole(cls, geometry: GridGeometry) -> Window:
        """Every cell of ``geometry``."""
        return cls(0, 0, geometry.rows, geometry.cols)

    @property
    def cells(self) -> int:
        """How many cells the window holds."""
        return self.rows * self.cols

    def geometry(self, grid: GridGeometry) -> GridGeometry:
        """The window as a grid of its own: its origin is the corner of its first cell."""
        return GridGeometry(
            self.rows,
            self.cols,
            grid.resolution,
            grid.origin_x + self.col * grid.resolution,
            grid.origin_y + self.row * grid.resolution,
        )


def _window(bounds: tuple[int, int, int, int]) -> Window:
    """The window of ``(first row, end row, first col, end col)``; no cell: 1 x 1 at (0, 0).

    A message with no cell at all is not a grid every viewer takes, so an empty window
    is written as the grid's first cell, which is vacuous then too.
    """
    first_row, end_row, first_col, end_col = bounds
    if end_row <= first_row:
        return Window(0, 0, 1, 1)
    return Window(first_row, first_col, end_row - first_row, end_col - first_col)


@inline
def _span(bits: NDArray[np.generic], count: int) -> tuple[int, int]:
    """The first non-zero of ``bits[:count]`` and one past the last: ``(count, 0)`` if none."""
    low = 0
    while low < count and bits[low] == 0:
        low += 1
    if low == count:
        return count, 0
    high = count - 1
    while bits[high] == 0:
        high -= 1
    return low, high + 1


@compiled
def _bounds(
    planes: NDArray[np.uint32], first: int, end: int, left: int, right: int
) -> tuple[int, int, int, int]:
    """The bounding box of the cells of ``planes`` ``(k, rows, cols)`` that are not vacuous.

    Vacuous, bitwise: the last plane's bits are float32 1.0 and every other plane's 0
    (so -0.0 and subnormal masses count as evidence). Only rows ``[first, end)`` and
    columns ``[left, right)`` are read: the caller knows every other cell is vacuous.
    Returns ``(first row, end row, first col, end col)``, end row = first row when
    every cell is vacuous.
    """
    last = planes.shape[0] - 1
    width = max(right - left, 0)
    first_row, end_row, first_col, end_col = end, 0, right, 0
    bits = np.empty(width, np.uint32)
    for r in range(first, end):
        # each cell's bits, or-ed plane by plane (loops the compiler vectorizes): 0
        # only where the cell is vacuous
        for c in range(width):
            bits[c] = planes[last, r, left + c] ^ _ONE
        for p in range(last):
            for c in range(width):
                bits[c] |= planes[p, r, left + c]
        low, high = _span(bits, width)
        if low < high:
            first_row, end_row = min(first_row, r), r + 1
            first_col, end_col = min(first_col, left + low), max(end_col, left + high)
    if end_row == 0:
        return 0, 0, 0, 0
    return first_row, end_row, first_col, end_col


def perception_window(
    planes: NDArray[np.float32], bounds: tuple[int, int, int, int] | None = None
) -> Window:
    """The window of a perception grid ``(4, rows, cols)``: its cells not exactly m(Omega) = 1.

    ``bounds``: ``(first row, end row, first col, end col)``, a box outside which every
    cell is known to be vacuous (only the box is read); ``None``: the whole grid.
    """
    _, rows, cols = planes.shape
    first, end, left, right = (0, rows, 0, cols) if bounds is None else bounds
    return _window(_bounds(planes.view(np.uint32), first, end, left, right))


def estimate_window(
    planes: NDArray[np.float32], evidence: NDArray[np.uint8] | None = None
) -> Window:
    """The window of the filter's estimate ``(8, rows, cols)``: its cells not exactly m(Theta) = 1.

    A vacuous cell's label, decision and occupancy are those of m(Theta) = 1 (Theta,
    unknown, -1): they depend on the masses only. ``evidence``: ``(rows, cols)``, 1
    where a cell is not vacuous, as the filter knows it (one byte a cell to read, not
    32); ``None``: the planes are read.
    """
    if evidence is not None:
        return _window(_mask_bounds(evidence))
    _, rows, cols = planes.shape
    return _window(_bounds(planes.view(np.uint32), 0, rows, 0, cols))


@compiled
def _mask_bounds(mask: NDArray[np.uint8]) -> tuple[int, int, int, int]:
    """The bounding box of the non-zero cells of ``mask`` ``(rows, cols)``, as :func:`_bounds`."""
    rows, cols = mask.shape
    first_row, end_row, first_col, end_col = rows, 0, cols, 0
    for r in range(rows):
        low, high = _span(mask[r], cols)
        if low < high:
            first_row, end_row = min(first_row, r), r + 1
            first_col, end_col = min(first_col, low), max(end_col, high)
    if end_row == 0:
        return 0, 0, 0, 0
    return first_row, end_row, first_col, end_col


def geometry_record(geometry: GridGeometry, frame_id: str) -> str:
    """The run's full grid as its ``evlog`` metadata holds it (:data:`GRID_METADATA_KEY`)."""
    return json.dumps(
        {
            "rows": geometry.rows,
            "cols": geometry.cols,
            "resolution": geometry.resolution,
            "origin": [geometry.origin_x, geometry.origin_y],
            "frame_id": frame_id,
            "windows": (
                "each /evlog/grid, /evlog/occupancy and /evlog/perception message covers "
                "a window of this grid (its own origin and size); every cell outside it "
                "is vacuous: m(Theta) = 1, label Theta, decision 0, occupancy -1; "
                "m(Omega) = 1 in /evlog/perception"
            ),
        }
    )
