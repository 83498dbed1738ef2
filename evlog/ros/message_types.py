"""The types of the ROS messages evlog reads and writes.

rosbags builds each message class at run time, from the definition in a recording's
schema or in a type store (its deserializers return ``object``, and its stores hold
``type[MsgType]``, a protocol with no fields). evlog reads and sets the fields of
these messages by name, so a whole message is :data:`RosMessage`, and the value of a
field as evlog's simulator fills it from a definition is :data:`RosField`: the two
``Any`` that stand for them all. The few small parts evlog reads in many places (a
stamp, a vector, a quaternion) have protocols here, which name the fields they use.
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
