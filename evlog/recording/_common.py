"""Helpers shared by the readers and the message adapters: stamps, type names, errors."""

from __future__ import annotations

from pathlib import PurePosixPath

from evlog.errors import RecordingError
from evlog.ros.message_types import Time

__all__ = ["InvalidMessageError", "describe_error", "ros2_typename", "stamp_ns"]


class InvalidMessageError(RecordingError):
    """A message that cannot be used; the synchronizer or placer counts it by ``reason``.

    ``reason`` is a short, stable phrase (it is a key of the reading statistics);
    the message text says more.
    """

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason


def stamp_ns(time: Time) -> int:
    """A ``builtin_interfaces/Time`` (or ROS 1 ``time``) in integer nanoseconds."""
    return int(time.sec) * 1_000_000_000 + int(time.nanosec)


def ros2_typename(name: str) -> str:
    """A type name in ROS 2 form: ``pkg/Name`` (ROS 1, MCAP schemas) -> ``pkg/msg/Name``.

    The naming rosbags gives every type it reads (its ``normalize_msgtype``, which
    it does not export), so that a type read by evlog's own readers has the name
    AnyReader gives it.
    """
    path = PurePosixPath(name)
    if path.parent.name in {"msg", "action"}:
        return str(path)
    return str(path.parent / "msg" / path.name)


def describe_error(err: BaseException) -> str:
    """``"Kind: message"`` of an error a library raised (``"Kind"`` when it says nothing)."""
    return f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
