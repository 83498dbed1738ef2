"""The types of the ROS messages evlog reads and writes: rosbags builds them at run time.

:data:`RosMessage` and :data:`RosField` are the two ``Any`` that stand for them all, and
the small parts read everywhere have protocols: docs/architecture.md#types-records-and-dependencies.
"""

from __future__ import annotations

from typing import Any, Protocol, TypeAlias

__all__ = ["Quaternion", "RosField", "RosMessage", "Time", "Vector3"]

RosMessage: TypeAlias = Any  # rosbags builds message classes at run time (fields unknown)
"""A decoded or built ROS message (``pkg/msg/Name``), fields read and set by name."""

RosField: TypeAlias = Any  # its type is known at run time only, from rosbags' definition
"""The value of a message's field: a number, a string, a numpy array, a list, a message
(or, to build one, a mapping of its fields)."""


class Time(Protocol):
    """A ``builtin_interfaces/Time`` (rosbags reads ROS 1's ``time`` as one too)."""

    sec: int
    nanosec: int


class Vector3(Protocol):
    """A ``geometry_msgs`` ``Vector3`` or ``Point``."""

    x: float
    y: float
    z: float


class Quaternion(Protocol):
    """A ``geometry_msgs/Quaternion``, ``(x, y, z, w)``."""

    x: float
    y: float
    z: float
    w: float
