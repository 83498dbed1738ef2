"""The storages a recording is read from, each one :class:`RawSource`.

A leaf: the sources import it, and :mod:`evlog.recording.reader` composes them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Protocol

if TYPE_CHECKING:
    from collections.abc import Collection, Iterator

    from rosbags.interfaces.typing import Typesdict

__all__ = ["RawMessage", "RawSource"]


class RawMessage(NamedTuple):
    """One message as a storage holds it, not decoded yet."""

    topic: str
    typename: str
    """Full ROS type name, ``pkg/msg/Name``, for ROS 1 files too."""
    log_time_ns: int
    raw: bytes | memoryview
    """The serialized message: CDR, or ROS 1 serialization (:attr:`RawSource.ros1`)."""


class RawSource(Protocol):
    """One storage read into raw messages: MCAP, a bag through rosbags, a ROS 1 salvage.

    A new storage is one implementation of this protocol;
    :class:`~evlog.recording.reader.Recording` decodes what any of them hands over.
    """

    ros1: bool
    """Whether messages are ROS 1 serialized (else CDR)."""

    @property
    def damage(self) -> str | None:
        """What was read around, or None."""

    def topics(self) -> dict[str, tuple[str, int, bool]]:
        """Topic -> ``(typename, message count, embeds a definition)``."""

    def definitions(self) -> Typesdict:
        """The parse trees of the definitions the file embeds."""

    def messages(self, topics: Collection[str]) -> Iterator[RawMessage]:
        """The raw messages of ``topics``."""

    def close(self) -> None:
        """Close the file."""
