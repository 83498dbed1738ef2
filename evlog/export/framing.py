"""Which part of the world the pictures show: by default, what the run observed.

On a big grid (the corridor: 400 x 400 cells of 5 cm) a person is a few pixels wide
when the whole grid is drawn. The label maps show by default the part the run ever
observed: the bounding box of the depth sensor's positions and of its field of view
at every frame (``/evlog/robot``, ``/evlog/field_of_view``, small messages: no grid
is decoded), with a margin, within the grid. ``--full`` draws the whole grid,
``--crop`` any part.
"""

from __future__ import annotations

import math
from typing import Final

from evlog.runs.run_reader import RunInfo, run_frames

__all__ = ["MARGIN_M", "observed_extent"]

MARGIN_M: Final = 1.0
"""Metres added around what was observed (at least; 5 % of its span on big scenes)."""

_NOT_THE_SCENE: Final = ("perception", "grid", "timeline", "frame_stats")


def observed_extent(info: RunInfo) -> tuple[float, float, float, float] | None:
    """``(x0, y0, x1, y1)`` metres: what the run observed, plus a margin, in the grid.

    Snapped outwards to cell edges. None when the run stores no scene (runs made
    before it did), or when what it observed is the whole grid anyway.
    """
    xs: list[float] = []
    ys: list[float] = []
    for frame in run_frames(info, skip=_NOT_THE_SCENE):
        if frame.field_of_view is not None:
            xs.extend(float(x) for x in frame.field_of_view[:, 0])
            ys.extend(float(y) for y in frame.field_of_view[:, 1])
        if frame.sensor is not None:
            xs.append(frame.sensor.x)
            ys.append(frame.sensor.y)
    points = [(x, y) for x, y in zip(xs, ys, strict=True) if math.isfinite(x + y)]
    if not points:
        return None
    g = info.geometry
    res = g.resolution
    grid = (g.origin_x, g.origin_y, g.origin_x + g.cols * res, g.origin_y + g.rows * res)
    lo_x, hi_x = min(p[0] for p in points), max(p[0] for p in points)
    lo_y, hi_y = min(p[1] for p in points), max(p[1] for p in points)
    margin = max(MARGIN_M, 0.05 * max(hi_x - lo_x, hi_y - lo_y))

    def snap(value: float, origin: float, *, up: bool) -> float:
        cells = (value - origin) / res
        return origin + (math.ceil(cells) if up else math.floor(cells)) * res

    box = (
        max(grid[0], snap(lo_x - margin, g.origin_x, up=False)),
        max(grid[1], snap(lo_y - margin, g.origin_y, up=False)),
        min(grid[2], snap(hi_x + margin, g.origin_x, up=True)),
        min(grid[3], snap(hi_y + margin, g.origin_y, up=True)),
    )
    if box[0] >= box[2] or box[1] >= box[3]:
        return None  # observed nothing inside the grid
    if all(math.isclose(a, b, abs_tol=res / 2) for a, b in zip(box, grid, strict=True)):
        return None
    return box
