"""A ``nav_msgs/OccupancyGrid`` message as a static map on the grid: a recording's or a run's."""

from __future__ import annotations

import math
from typing import Final

import numpy as np

from evlog.errors import RecordingError
from evlog.measurements import GridGeometry, StaticMap
from evlog.ros.message_types import Quaternion, RosMessage

__all__ = ["OCCUPIED_VALUE", "occupancy_grid_map"]

OCCUPIED_VALUE: Final = 65
"""OccupancyGrid values at or above this are obstacles."""


def _yaw(q: Quaternion) -> float:
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def occupancy_grid_map(msg: RosMessage, where: str) -> StaticMap:
    """The static map of an OccupancyGrid message; ``where`` names it in errors.

    ``msg``: a decoded ``nav_msgs/msg/OccupancyGrid``. A cell is occupied when its value
    is at least 65 (map_server's default ``occupied_thresh`` of 0.65); -1 (unknown) is
    not occupied. The grid must be axis-aligned with its frame.

    Raises:
        RecordingError: a rotated origin, a bad resolution or a data size mismatch.

    """
    info = msg.info
    rows, cols, resolution = int(info.height), int(info.width), float(info.resolution)
    yaw = _yaw(info.origin.orientation)
    if abs(yaw) > 1e-6:
        raise RecordingError(f"{where}: map origin is rotated by {yaw!r} rad; evlog needs 0")
    if not (math.isfinite(resolution) and resolution > 0) or rows <= 0 or cols <= 0:
        raise RecordingError(
            f"{where}: map of {rows}x{cols} cells at resolution {resolution!r} is empty"
        )
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != rows * cols:
        raise RecordingError(f"{where}: map data holds {data.size} cells, not {rows}x{cols}")
    geometry = GridGeometry(
        rows, cols, resolution, float(info.origin.position.x), float(info.origin.position.y)
    )
    return StaticMap(geometry, data.reshape(rows, cols) >= OCCUPIED_VALUE)
