"""The scene of a run: where the depth sensor stood, what it saw, and the walls.

Its topics: docs/outputs.md#the-run-mcap.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import DepthScan, Pose2D, StaticMap
from evlog.output.run_messages import occupancy_message
from evlog.ros.message_types import RosMessage
from evlog.ros.occupancy_grid import occupancy_grid_map
from evlog.ros.typestore import ros2_typestore
from evlog.sensors.inverse_sensor_model import field_of_view as view_of

__all__ = [
    "POLYGON_TYPE",
    "POSE_TYPE",
    "field_of_view",
    "field_of_view_message",
    "map_message",
    "polygon_points",
    "pose_message",
    "sensor_pose",
    "static_map_of",
]

POSE_TYPE: Final = "geometry_msgs/msg/PoseStamped"
POLYGON_TYPE: Final = "geometry_msgs/msg/PolygonStamped"
_ARC_STEP: Final = math.radians(2.0)


def _header(stamp_ns: int, frame_id: str) -> RosMessage:
    types = ros2_typestore().types
    stamp = types["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
    return types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def field_of_view(scan: DepthScan, max_range: float) -> NDArray[np.float64]:
    """``(k, 2)`` world corners of the scan's field of view out to ``max_range``.

    The sensor's position, then the arc from half an increment before the first
    beam to half one past the last (spec 1.1, the video model's view:
    :func:`evlog.sensors.inverse_sensor_model.field_of_view`), every 2 degrees at
    most; a full turn is the circle alone.
    """
    pose = scan.pose
    start, span = view_of(scan)
    full = span >= math.tau - 1e-9
    steps = max(2, math.ceil(span / _ARC_STEP) + 1)
    angles = start + np.linspace(0.0, span, steps)
    arc = max_range * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    corners = arc if full else np.vstack([[0.0, 0.0], arc])
    return pose.to_parent(corners)


def pose_message(pose: Pose2D, frame_id: str, stamp_ns: int) -> RosMessage:
    """A ``geometry_msgs/PoseStamped`` of a planar pose (z = 0, yaw about z)."""
    types = ros2_typestore().types
    return types[POSE_TYPE](
        header=_header(stamp_ns, frame_id),
        pose=types["geometry_msgs/msg/Pose"](
            position=types["geometry_msgs/msg/Point"](x=pose.x, y=pose.y, z=0.0),
            orientation=types["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(pose.yaw / 2), w=math.cos(pose.yaw / 2)
            ),
        ),
    )


def field_of_view_message(corners: NDArray[np.float64], frame_id: str, stamp_ns: int) -> RosMessage:
    """A ``geometry_msgs/PolygonStamped`` of ``corners`` ``(k, 2)`` (z = 0)."""
    types = ros2_typestore().types
    point = types["geometry_msgs/msg/Point32"]
    return types[POLYGON_TYPE](
        header=_header(stamp_ns, frame_id),
        polygon=types["geometry_msgs/msg/Polygon"](
            points=[point(x=float(x), y=float(y), z=0.0) for x, y in corners]
        ),
    )


def map_message(static_map: StaticMap, frame_id: str, stamp_ns: int) -> RosMessage:
    """A ``nav_msgs/OccupancyGrid`` of the static map: 100 on walls, 0 elsewhere."""
    values = np.where(static_map.occupied, 100, 0).astype(np.int8)
    return occupancy_message(values, static_map.geometry, frame_id, stamp_ns)


def sensor_pose(message: RosMessage) -> Pose2D:
    """The planar pose of a decoded ``PoseStamped``."""
    p, q = message.pose.position, message.pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    return Pose2D(float(p.x), float(p.y), yaw)


def polygon_points(message: RosMessage) -> NDArray[np.float64]:
    """``(k, 2)`` float64 corners of a decoded ``PolygonStamped``."""
    return np.array([(p.x, p.y) for p in message.polygon.points], np.float64).reshape(-1, 2)


def static_map_of(message: RosMessage, where: str) -> StaticMap:
    """The static map of a decoded ``/evlog/map`` message."""
    return occupancy_grid_map(message, where)
