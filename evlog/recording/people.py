"""Human detections of the ROS ``people`` stack: ``people_msgs`` to positions."""

from __future__ import annotations

import numpy as np

from evlog.recording._common import stamp_ns
from evlog.recording.detections import SpatialDetections
from evlog.ros.message_types import RosMessage

__all__ = ["PEOPLE", "POSITION_MEASUREMENTS", "people", "position_measurements"]

PEOPLE = "people_msgs/msg/People"
POSITION_MEASUREMENTS = "people_msgs/msg/PositionMeasurementArray"


def _detections(
    frame_id: str, stamp: int, points: list[tuple[float, float, float]]
) -> SpatialDetections:
    array = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    finite = np.isfinite(array).all(axis=1)
    return SpatialDetections(frame_id, stamp, array[finite], int((~finite).sum()))


def people(msg: RosMessage) -> SpatialDetections:
    """The people of a ``people_msgs/People`` (non-finite positions are dropped)."""
    points = [(p.position.x, p.position.y, p.position.z) for p in msg.people]
    return _detections(str(msg.header.frame_id), stamp_ns(msg.header.stamp), points)


def position_measurements(msg: RosMessage) -> SpatialDetections:
    """The people of a ``people_msgs/PositionMeasurementArray``.

    A measurement carries its own header: its position is in the array header's frame, or in
    its own when the array names none. ROS 1 and ROS 2 layouts differ only by ROS 2's
    ``Person.position_measurement``, which evlog does not read.
    """
    frame_id = str(msg.header.frame_id)
    if not frame_id and msg.people:
        frame_id = str(msg.people[0].header.frame_id)
    points = [(m.pos.x, m.pos.y, m.pos.z) for m in msg.people]
    return _detections(frame_id, stamp_ns(msg.header.stamp), points)
