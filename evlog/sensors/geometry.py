"""Planar geometry of the grid seen from a sensor: cell centres, windows, bearings.

The spec's boundaries are inclusive within :data:`LENGTH_TOLERANCE` and
:data:`ANGLE_TOLERANCE`, so that rounding in ``atan2`` and ``hypot`` decides nothing.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import GridGeometry

if TYPE_CHECKING:
    from evlog.evidence.support import Bounds

__all__ = [
    "ANGLE_TOLERANCE",
    "LENGTH_TOLERANCE",
    "CellCentres",
    "Window",
    "angle_from",
    "farthest_corner",
    "sector_bounds",
    "window_bounds",
]

FloatArray = NDArray[np.float64]

ANGLE_TOLERANCE: Final = 1e-9
"""Radians: two bearings closer than this are one bearing at a boundary."""
LENGTH_TOLERANCE: Final = 1e-9
"""Metres: two ranges closer than this are one range at a boundary."""

Window = tuple[slice, slice]
"""``(rows, cols)`` slices of the grid: the cells a sensor can reach in this frame."""


def angle_from(bearings: FloatArray, start: float, lead: float = 0.0) -> FloatArray:
    """Bearings measured counter-clockwise from ``start``, in ``[-lead, 2 pi - lead)``.

    ``bearings``: float64 of any shape, in ``[-pi, pi]`` (as ``np.arctan2`` gives them).
    ``lead``: in ``[0, 2 pi)``, how far clockwise of ``start`` a bearing stays
    negative rather than wrapping to near ``2 pi`` (spec section 2 wraps from the
    first beam into ``[-inc/2, 2 pi - inc/2)``). The interval is widened by
    :data:`ANGLE_TOLERANCE` at its start, so that a bearing a hair clockwise of it
    (rounding) stays where it belongs.
    """
    # bearings in [-pi, pi] (atan2), start wrapped into [-pi, pi]: the difference is
    # within two turns, so one turn at most to add or remove (cheaper than
    # np.remainder over every cell).
    low = -lead - ANGLE_TOLERANCE
    turned: FloatArray = bearings - math.remainder(start, math.tau)
    np.add(turned, math.tau, out=turned, where=turned < low)
    np.subtract(turned, math.tau, out=turned, where=turned >= low + math.tau)
    return turned


def sector_bounds(
    x: float, y: float, start: float, span: float, radius: float
) -> tuple[float, float, float, float]:
    """The bounding box ``(xmin, xmax, ymin, ymax)`` of a circular sector.

    The sector has its apex at ``(x, y)``, starts at world bearing ``start`` and
    opens counter-clockwise by ``span`` radians (``>= 2 pi``: the whole disc), out to
    ``radius`` metres. The box holds the apex, both edge ends and every axis-direction
    extreme of the arc that lies inside the sector.
    """
    if span >= math.tau - ANGLE_TOLERANCE:
        return x - radius, x + radius, y - radius, y + radius
    directions = [start, start + span]
    directions += [
        k * math.pi / 2
        for k in range(4)
        if (k * math.pi / 2 - start) % math.tau <= span + ANGLE_TOLERANCE
    ]
    xs = [x] + [x + radius * math.cos(a) for a in directions]
    ys = [y] + [y + radius * math.sin(a) for a in directions]
    return min(xs), max(xs), min(ys), max(ys)


def farthest_corner(geometry: GridGeometry, x: float, y: float) -> float:
    """The distance from ``(x, y)`` to the grid's farthest corner.

    A reach that covers every cell: "the cone runs to the grid's edge".
    """
    x0, y0 = geometry.origin_x, geometry.origin_y
    x1 = x0 + geometry.cols * geometry.resolution
    y1 = y0 + geometry.rows * geometry.resolution
    return max(math.hypot(cx - x, cy - y) for cx in (x0, x1) for cy in (y0, y1))


class CellCentres:
    """The cell centres of one grid, computed once and reused by every frame.

    ``xs``: ``(cols,)`` float64 world ``x`` of each column's centre; ``ys``:
    ``(rows,)`` float64 world ``y`` of each row's centre (``GridGeometry`` convention:
    row = y index, col = x index, centres at ``+0.5`` cell).
    """

    __slots__ = ("geometry", "xs", "ys")

    def __init__(self, geometry: GridGeometry) -> None:
        self.geometry = geometry
        self.xs, self.ys = geometry.cell_centres()

    def window(self, bounds: tuple[float, float, float, float]) -> Window:
        """The cells whose centre may lie in ``bounds = (xmin, xmax, ymin, ymax)``.

        One cell of margin on each side; the sensor models test every cell of the
        window exactly, so the margin only costs a few cells. Empty slices when the
        box misses the grid.
        """
        xmin, xmax, ymin, ymax = bounds
        g = self.geometry
        return (
            _index_span(ymin, ymax, g.origin_y, g.resolution, g.rows),
            _index_span(xmin, xmax, g.origin_x, g.resolution, g.cols),
        )

    def offsets(self, window: Window, x: float, y: float) -> tuple[FloatArray, FloatArray]:
        """The window's centres relative to ``(x, y)``: ``dx`` ``(1, w)``, ``dy`` ``(h, 1)``."""
        rows, cols = window
        dx: FloatArray = (self.xs[cols] - x)[np.newaxis, :]
        dy: FloatArray = (self.ys[rows] - y)[:, np.newaxis]
        return dx, dy


def window_bounds(window: Window) -> Bounds:
    """A window's ``(first row, end row, first col, end col)``."""
    rows, cols = window
    return rows.start, rows.stop, cols.start, cols.stop


def _index_span(low: float, high: float, origin: float, resolution: float, size: int) -> slice:
    # Centre i sits at origin + (i + 0.5) * resolution.
    first = math.floor((low - origin) / resolution - 0.5)
    last = math.ceil((high - origin) / resolution - 0.5)
    start = min(max(first, 0), size)
    stop = min(max(last + 1, start), size)
    return slice(start, stop)
