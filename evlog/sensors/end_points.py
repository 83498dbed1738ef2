"""Opt-in depth-model variants of mapping practice: a pass over the finished depth grid.

Spec 1.1 stays the default; why, and the table: docs/export_check.md, "Depth-model variants".
"""

from __future__ import annotations

from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from evlog.evidence.focal_sets import OMEGA, F
from evlog.measurements import DepthScan, GridGeometry
from evlog.sensors.geometry import Window
from evlog.sensors.inverse_sensor_model import OCCUPIED, BeamTable

__all__ = ["DEPTH_MODELS", "DepthModel", "end_point_cells", "mark_end_points"]

DepthModel = Literal["spec", "end_points", "end_points_guarded"]
DEPTH_MODELS: Final[tuple[DepthModel, ...]] = ("spec", "end_points", "end_points_guarded")


def end_point_cells(
    scan: DepthScan, table: BeamTable, geometry: GridGeometry
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(rows, cols)`` of the grid cells holding an end point of the scan's hits.

    A hit is a reading the model calls one (``range_min <= z <= range_max``) within
    ``max_range``; its end point is ``z`` along its beam from the sensor. Cells off
    the grid are left out; a cell holding several end points is listed once.
    """
    z = table.z
    hit = np.isfinite(z) & (z <= table.max_range)
    bearing = scan.pose.yaw + np.asarray(scan.angles, dtype=np.float64)[hit]
    x = scan.pose.x + z[hit] * np.cos(bearing)
    y = scan.pose.y + z[hit] * np.sin(bearing)
    col = np.floor((x - geometry.origin_x) / geometry.resolution)
    row = np.floor((y - geometry.origin_y) / geometry.resolution)
    on = (col >= 0) & (col < geometry.cols) & (row >= 0) & (row < geometry.rows)
    flat = np.unique(row[on].astype(np.intp) * geometry.cols + col[on].astype(np.intp))
    return flat // geometry.cols, flat % geometry.cols


def mark_end_points(
    variant: DepthModel,
    scan: DepthScan,
    table: BeamTable,
    geometry: GridGeometry,
    window: Window,
    focal: NDArray[np.uint8],
    mass: NDArray[np.float32],
    in_view: NDArray[np.bool_],
    occupied_mass: float,
) -> None:
    """Apply ``variant`` to the window's depth verdicts ``focal`` / ``mass`` in place.

    ``focal``, ``mass``, ``in_view``: ``(h, w)`` the window's cells as spec 1.1's
    model left them (the nearest beam's verdict). Only cells in view change:

    - ``end_points``: a cell holding any hit's end point is {H,O} with
      ``occupied_mass``, whatever its nearest beam says (occupancy mapping marks
      the end point's cell; spec 1.1 asks the beam nearest the cell's centre);
    - ``end_points_guarded``: that, and no cell within one cell (the 8 neighbours)
      of an end point is free: such an F becomes vacuous (costmap_2d clears along
      the rays, then marks the end points, so the marks win).
    """
    if variant == "spec":
        return
    rows, cols = end_point_cells(scan, table, geometry)
    r0, c0 = window[0].start, window[1].start
    h, w = focal.shape
    rows, cols = rows - r0, cols - c0
    inside = (rows >= 0) & (rows < h) & (cols >= 0) & (cols < w)
    rows, cols = rows[inside], cols[inside]
    if variant == "end_points_guarded":
        near = np.zeros((h + 2, w + 2), dtype=np.bool_)
        for dr in (0, 1, 2):
            for dc in (0, 1, 2):
                near[rows + dr, cols + dc] = True
        guarded = near[1:-1, 1:-1] & (focal == F) & in_view
        focal[guarded] = OMEGA
        mass[guarded] = 0.0
    marked = in_view[rows, cols]
    focal[rows[marked], cols[marked]] = OCCUPIED
    mass[rows[marked], cols[marked]] = np.float32(occupied_mass)
