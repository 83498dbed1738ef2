"""The max-mass label map of one frame, drawn as in the paper's figures 4 and 5.

What it shows: docs/export_check.md#worked-example-the-papers-figure-4f.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np
from matplotlib import patheffects
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle
from numpy.typing import NDArray

from evlog.export.palette import SET_STYLES
from evlog.measurements import GridGeometry, Pose2D

__all__ = ["DPI", "FIGURE_PIXELS", "LabelMapFigure", "wall_outline"]

DPI: Final = 100
FIGURE_PIXELS: Final = (1000, 640)
"""Width and height of a label map picture, whatever the grid's size."""

_MARKER_POINTS: Final = 12.0
"""Size of a chosen cell's ring, in points: readable whatever the cell's size."""
_WALL: Final = "#000000"
_SENSOR: Final = "#000000"


def _colour_table() -> NDArray[np.float32]:
    """``(32, 3)`` float32 RGB of every bitmask; masks no set uses are magenta."""
    table = np.tile(np.array(to_rgb("#FF00FF"), np.float32), (32, 1))
    for style in SET_STYLES:
        table[style.mask] = to_rgb(style.fill)
    return table


def wall_outline(geometry: GridGeometry, occupied: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``(k, 2, 2)`` segments (metres) between wall cells and the rest or the grid's edge.

    ``occupied``: ``(rows, cols)`` True on the static map's walls.
    """
    padded = np.pad(occupied, 1, constant_values=False)
    res, x0, y0 = geometry.resolution, geometry.origin_x, geometry.origin_y
    segments: list[NDArray[np.float64]] = []
    rows, cols = np.nonzero(occupied)
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        # a wall cell's edge is drawn when its neighbour on that side is not a wall
        open_side = ~padded[rows + 1 + dr, cols + 1 + dc]
        r, c = rows[open_side].astype(np.float64), cols[open_side].astype(np.float64)
        if dr:
            y = r + (1.0 if dr > 0 else 0.0)
            ends = np.stack([np.stack([c, y], -1), np.stack([c + 1.0, y], -1)], 1)
        else:
            x = c + (1.0 if dc > 0 else 0.0)
            ends = np.stack([np.stack([x, r], -1), np.stack([x, r + 1.0], -1)], 1)
        segments.append(ends)
    lines = np.concatenate(segments) if segments else np.zeros((0, 2, 2))
    return np.asarray(lines * res + (x0, y0), dtype=np.float64)


def _sensor_triangle(pose: Pose2D, size: float) -> NDArray[np.float64]:
    """``(3, 2)`` corners of a triangle at ``pose`` pointing along its heading."""
    corners = np.array([[size, 0.0], [-0.6 * size, 0.55 * size], [-0.6 * size, -0.55 * size]])
    return pose.to_parent(corners)


class LabelMapFigure:
    """A figure that shows the label map of one frame at a time.

    The artists are updated from frame to frame, not rebuilt, so that an animation's frames
    share their layout exactly; ``crop`` shows a part of the grid only (big grids hide
    people a few cells wide).
    """

    def __init__(
        self,
        geometry: GridGeometry,
        run_name: str,
        walls: NDArray[np.bool_] | None,
        cells: Sequence[tuple[int, int]] = (),
        crop: tuple[float, float, float, float] | None = None,
    ) -> None:
        self.geometry = geometry
        self.run_name = run_name
        self.figure = Figure(figsize=(FIGURE_PIXELS[0] / DPI, FIGURE_PIXELS[1] / DPI), dpi=DPI)
        FigureCanvasAgg(self.figure)
        # fixed margins (not tight_layout): every frame of an animation lines up
        self.figure.subplots_adjust(left=0.07, right=0.6, bottom=0.1, top=0.88)
        axes = self.figure.add_subplot()
        self.axes = axes
        self._colours = _colour_table()
        x1 = geometry.origin_x + geometry.cols * geometry.resolution
        y1 = geometry.origin_y + geometry.rows * geometry.resolution
        extent = (geometry.origin_x, x1, geometry.origin_y, y1)
        blank = np.zeros((*geometry.shape, 3), np.float32)
        self._image = axes.imshow(
            blank, origin="lower", extent=extent, interpolation="nearest", aspect="equal"
        )
        # the part of the world shown: ``crop`` (x0, y0, x1, y1), or the whole grid
        self.limits = crop or (extent[0], extent[2], extent[1], extent[3])
        axes.set_xlim(self.limits[0], self.limits[2])
        axes.set_ylim(self.limits[1], self.limits[3])
        axes.set_xlabel("x (m)")
        axes.set_ylabel("y (m)")
        handles: list[Patch | Line2D] = [
            Patch(facecolor=s.fill, edgecolor="#777777", linewidth=0.5, label=s.legend)
            for s in SET_STYLES
        ]
        if walls is not None and walls.any():
            outline = LineCollection(
                list(wall_outline(geometry, walls)), colors=_WALL, linewidths=1.4, zorder=3
            )
            axes.add_collection(outline)
            handles.append(Line2D([], [], color=_WALL, linewidth=1.4, label="wall (static map)"))
        self._view = Polygon(
            np.zeros((3, 2)), closed=True, fill=False, edgecolor=_SENSOR, linestyle="--",
            linewidth=1.2, zorder=4, visible=False,
        )  # fmt: skip
        axes.add_patch(self._view)
        self._sensor = Polygon(
            np.zeros((3, 2)), closed=True, facecolor="#FFFFFF", edgecolor=_SENSOR,
            linewidth=1.2, zorder=5, visible=False,
        )  # fmt: skip
        axes.add_patch(self._sensor)
        self._has_view = False
        handles.append(
            Line2D([], [], marker=">", color=_SENSOR, markerfacecolor="#FFFFFF", linestyle="",
                   markersize=9, label="robot (depth sensor)")
        )  # fmt: skip
        handles.append(
            Line2D([], [], color=_SENSOR, linestyle="--", linewidth=1.2, label="field of view")
        )
        if cells:
            self._mark_cells(cells)
            handles.append(
                Line2D([], [], marker="s", color="#000000", markerfacecolor="none",
                       markeredgewidth=1.6, linestyle="", markersize=9,
                       label="chosen cell (row, col)")
            )  # fmt: skip
        self.figure.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(0.62, 0.88),
            title="max-mass set of each cell",
            alignment="left",
            fontsize=9,
            title_fontsize=10,
            frameon=False,
        )
        self._title = axes.set_title("", fontsize=11, loc="left")

    def _mark_cells(self, cells: Sequence[tuple[int, int]]) -> None:
        """Mark each chosen cell, readable on any grid.

        Its true outline, a square of fixed size around it (a cell of a big grid is
        a pixel or less), and its label on a white ground.
        """
        res = self.geometry.resolution
        halo = [patheffects.withStroke(linewidth=3.2, foreground="#FFFFFF")]
        for row, col in cells:
            x, y = self.geometry.centre_of(row, col)
            self.axes.add_patch(
                Rectangle((x - res / 2, y - res / 2), res, res, fill=False,
                          edgecolor="#000000", linewidth=1.0, zorder=6)
            )  # fmt: skip
            self.axes.plot(
                [x], [y], marker="s", markersize=_MARKER_POINTS, markerfacecolor="none",
                markeredgecolor="#000000", markeredgewidth=1.6, linestyle="", zorder=7,
                path_effects=halo,
            )  # fmt: skip
            self.axes.annotate(
                f"({row}, {col})", (x, y), xytext=(_MARKER_POINTS / 2 + 3, _MARKER_POINTS / 2),
                textcoords="offset points", fontsize=9, zorder=8,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "#FFFFFF", "edgecolor": "none",
                      "alpha": 0.85},
            )  # fmt: skip

    def show(
        self,
        frame: int,
        time_s: float,
        stamp_ns: int,
        label: NDArray[np.uint8],
        sensor: Pose2D | None,
        field_of_view: NDArray[np.float64] | None,
    ) -> None:
        """Draw frame ``frame`` (the figure's previous frame goes).

        ``label``: ``(rows, cols)`` uint8 bitmasks; ``time_s``: seconds since the run's
        first frame; ``field_of_view``: ``(k, 2)`` corners in metres.
        """
        self._image.set_data(self._colours[label])
        if sensor is not None and all(map(math.isfinite, (sensor.x, sensor.y, sensor.yaw))):
            size = max(2.0 * self.geometry.resolution, 0.025 * self._span())
            self._sensor.set_xy(_sensor_triangle(sensor, size))
            self._sensor.set_visible(True)
        else:
            self._sensor.set_visible(False)
        if field_of_view is not None and len(field_of_view) >= 3:
            self._view.set_xy(field_of_view)
            self._view.set_visible(True)
        else:
            self._view.set_visible(False)
        self._title.set_text(
            f"{self.run_name}: frame {frame}, t = {time_s:.2f} s\n"
            f"stamp {stamp_ns // 10**9}.{stamp_ns % 10**9:09d}"
        )

    def _span(self) -> float:
        x0, y0, x1, y1 = self.limits
        return max(x1 - x0, y1 - y0)
