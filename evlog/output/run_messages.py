"""The ROS 2 messages a run holds, built from arrays with rosbags' type classes.

The topics and cell layouts: docs/outputs.md#the-run-mcap.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import FILTER_SETS, PERCEPTION_SETS, omega_name, theta_name
from evlog.measurements import GridGeometry
from evlog.output.frame_record import FRAME_COUNTS, FrameCounts, FrameRecord
from evlog.ros.message_types import RosMessage
from evlog.ros.typestore import ros2_typestore

__all__ = [
    "COMPACT_GRID_CELL",
    "COMPACT_GRID_FIELDS",
    "FRAME_STATS_TYPE",
    "GRID_CELL",
    "GRID_TYPE",
    "OCCUPANCY_TYPE",
    "PERCEPTION_CELL",
    "TIMELINE_TYPE",
    "frame_counts",
    "frame_stats_message",
    "grid_message",
    "occupancy_message",
    "timeline_message",
]

GRID_TYPE: Final = "foxglove_msgs/msg/Grid"
OCCUPANCY_TYPE: Final = "nav_msgs/msg/OccupancyGrid"
TIMELINE_TYPE: Final = "evlog_msgs/msg/Timeline"
FRAME_STATS_TYPE: Final = "evlog_msgs/msg/FrameStats"

FILTER_SET_NAMES: Final = tuple(theta_name(s) for s in FILTER_SETS)

GRID_CELL: Final = np.dtype(
    [
        ("masses", "<f4", (len(FILTER_SETS),)),
        ("label", "u1"),
        ("decision", "u1"),
        ("occupancy", "i1"),
        ("pad", "u1"),
    ]
)
"""One cell of ``/evlog/grid``: ``m:<set>`` float32 for each of the eight focal sets
the filter can reach, ``label`` (bitmask of the max-mass set), ``decision``
(0 unknown, 1 human, 2 object, 3 free) and ``occupancy`` (-1..100); 36 bytes."""

COMPACT_GRID_CELL: Final = np.dtype(
    [
        ("masses", "<u2", (len(FILTER_SETS),)),
        ("label", "u1"),
        ("decision", "u1"),
        ("occupancy", "i1"),
        ("pad", "u1"),
    ]
)
"""One cell of ``/evlog/grid`` with ``output.grid_masses: uint16`` (lossy, opt-in): the
same fields, each mass a uint16 ``q`` with ``m = q / 65535``, the eight summing to
exactly 65535 (:mod:`evlog.output._quantize`); 20 bytes."""

PERCEPTION_CELL: Final = np.dtype([("masses", "<f4", (len(PERCEPTION_SETS),))])
"""One cell of ``/evlog/perception``: ``m:H``, ``m:H+O``, ``m:F``, ``m:Omega``."""

_FLOAT32, _UINT16, _UINT8, _INT8 = 7, 3, 1, 2  # foxglove_msgs/PackedElementField types


def _grid_fields(size: int = 4, kind: int = _FLOAT32) -> list[tuple[str, int, int]]:
    """The Grid's fields, the scene first: a viewer colours a Grid by its first field.

    ``occupancy`` then shows walls and people against the rest at a glance, where
    ``m:Hs`` (the first in the cell) is 0 over most of a run; the order of the list
    is not the order in the cell, whose masses come first.
    """
    masses = [(f"m:{name}", size * i, kind) for i, name in enumerate(FILTER_SET_NAMES)]
    base = size * len(FILTER_SET_NAMES)
    return [("occupancy", base + 2, _INT8), ("decision", base + 1, _UINT8),
            ("label", base, _UINT8), *masses]  # fmt: skip


def _perception_fields() -> list[tuple[str, int, int]]:
    return [(f"m:{omega_name(s)}", 4 * i, _FLOAT32) for i, s in enumerate(PERCEPTION_SETS)]


GRID_FIELDS: Final = tuple(_grid_fields())
COMPACT_GRID_FIELDS: Final = tuple(_grid_fields(2, _UINT16))
"""``m:<set>`` declared UINT16 (scaled: 65535 is mass 1), then the same layers."""
PERCEPTION_FIELDS: Final = tuple(_perception_fields())


def _time(stamp_ns: int) -> RosMessage:
    types = ros2_typestore().types
    return types["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)


def _origin_pose(geometry: GridGeometry) -> RosMessage:
    types = ros2_typestore().types
    return types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=geometry.origin_x, y=geometry.origin_y, z=0.0),
        orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
    )


def grid_message(
    cells: NDArray[np.void],
    fields: Sequence[tuple[str, int, int]],
    geometry: GridGeometry,
    frame_id: str,
    stamp_ns: int,
) -> RosMessage:
    """A ``foxglove_msgs/msg/Grid`` of ``cells``: ``(rows * cols,)`` packed records."""
    types = ros2_typestore().types
    field_type = types["foxglove_msgs/msg/PackedElementField"]
    stride = cells.dtype.itemsize
    return types[GRID_TYPE](
        timestamp=_time(stamp_ns),
        frame_id=frame_id,
        pose=_origin_pose(geometry),
        column_count=geometry.cols,
        cell_size=types["foxglove_msgs/msg/Vector2"](x=geometry.resolution, y=geometry.resolution),
        row_stride=stride * geometry.cols,
        cell_stride=stride,
        fields=[field_type(name=n, offset=o, type=t) for n, o, t in fields],
        data=cells.view(np.uint8).reshape(-1),
    )


def occupancy_message(
    occupancy: NDArray[np.int8], geometry: GridGeometry, frame_id: str, stamp_ns: int
) -> RosMessage:
    """A ``nav_msgs/msg/OccupancyGrid`` of ``occupancy``: ``(rows, cols)`` int8."""
    types = ros2_typestore().types
    return types[OCCUPANCY_TYPE](
        header=types["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame_id),
        info=types["nav_msgs/msg/MapMetaData"](
            map_load_time=_time(0),
            resolution=geometry.resolution,
            width=geometry.cols,
            height=geometry.rows,
            origin=_origin_pose(geometry),
        ),
        data=np.ascontiguousarray(occupancy, dtype=np.int8).reshape(-1),
    )


def timeline_message(
    frame: int,
    stamp_ns: int,
    frame_id: str,
    cells: Sequence[tuple[int, int]],
    geometry: GridGeometry,
    masses: NDArray[np.float32],
    labels: NDArray[np.uint8],
    counters: NDArray[np.float64],
) -> RosMessage:
    """An ``evlog_msgs/msg/Timeline``: ``masses`` ``(k, 8)``, ``labels``/``counters`` ``(k,)``."""
    types = ros2_typestore().types
    cell_type = types["evlog_msgs/msg/TimelineCell"]
    entries = []
    for i, (row, col) in enumerate(cells):
        x, y = geometry.centre_of(row, col)
        entries.append(
            cell_type(
                row=row,
                col=col,
                x=x,
                y=y,
                masses=np.ascontiguousarray(masses[i], dtype=np.float32),
                label=int(labels[i]),
                staticity_counter=float(counters[i]),
            )
        )
    return types[TIMELINE_TYPE](
        header=types["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame_id),
        frame=frame,
        sets=list(FILTER_SET_NAMES),
        cells=entries,
    )


def frame_stats_message(record: FrameRecord, frame_id: str) -> RosMessage:
    """An ``evlog_msgs/msg/FrameStats``: conflicts of eqs (2), (13), (14) and counts."""
    types = ros2_typestore().types
    return types[FRAME_STATS_TYPE](
        header=types["std_msgs/msg/Header"](stamp=_time(record.stamp_ns), frame_id=frame_id),
        frame=record.index,
        conflict_eq2=record.conflict_eq2,
        conflict_eq13=record.conflict_eq13,
        conflict_eq14=record.conflict_eq14,
        mean_ignorance=record.mean_ignorance,
        **dict(zip(FRAME_COUNTS, record.counts.values(), strict=True)),
    )


def frame_counts(message: RosMessage) -> FrameCounts:
    """The counts of a decoded ``FrameStats`` (the inverse of :func:`frame_stats_message`).

    A run written before a count existed does not hold it: it reads as 0.
    """
    return FrameCounts(*(int(getattr(message, name, 0)) for name in FRAME_COUNTS))
