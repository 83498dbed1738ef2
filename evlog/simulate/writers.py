"""Writing a recording (MCAP, ROS 2 bag folder, ROS 1 bag): the same messages, the same bytes."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO, Protocol

import yaml
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Connection
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.rosbag2.metadata import dump_qos_v9

from evlog.ros.qos import latched_qos
from evlog.ros.typestore import ros1_typestore, ros2_msgdef, ros2_typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = [
    "LIBRARY",
    "RecordingFormat",
    "RecordingWriter",
    "open_writer",
]

LIBRARY = "evlog simulate"
"""The MCAP header's library string: fixed, so that outputs do not change with versions."""


class RecordingFormat(Enum):
    """The output formats of ``evlog simulate``."""

    MCAP = "mcap"
    """One MCAP file, profile ``ros2``, CDR messages, ``ros2msg`` schemas, zstd chunks."""
    ROS2 = "ros2"
    """A ROS 2 bag folder (rosbag2 version 9, sqlite3 storage)."""
    ROS1 = "ros1"
    """A ROS 1 .bag file (version 2.0, lz4 chunks)."""


class RecordingWriter(Protocol):
    """What the simulation needs of a recording writer."""

    @property
    def typestore(self) -> Typestore:
        """The type store whose message objects :meth:`write` takes."""

    def add_topic(self, topic: str, typename: str, *, latched: bool) -> None:
        """Declare a topic before its first message."""

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        """Write one message (built with :attr:`typestore`'s types)."""

    def close(self) -> None:
        """Finish the file."""


class _McapRos2Writer:
    """An MCAP file of the ``ros2`` profile."""

    def __init__(self, path: Path) -> None:
        self.typestore = ros2_typestore()
        self._stream: BinaryIO = path.open("xb")
        self._mcap = McapWriter(self._stream, compression=CompressionType.ZSTD)
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._sequence: dict[str, int] = {}

    def add_topic(self, topic: str, typename: str, *, latched: bool) -> None:
        if typename not in self._schemas:
            self._schemas[typename] = self._mcap.register_schema(
                typename, SchemaEncoding.ROS2, ros2_msgdef(typename).encode()
            )
        metadata = {}
        if latched:
            metadata["offered_qos_profiles"] = yaml.safe_dump(
                dump_qos_v9([latched_qos()]), sort_keys=False
            )
        channel = self._mcap.register_channel(
            topic, MessageEncoding.CDR, self._schemas[typename], metadata
        )
        self._channels[topic] = (channel, typename)
        self._sequence[topic] = 0

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        channel, typename = self._channels[topic]
        data = self.typestore.serialize_cdr(message, typename)
        self._mcap.add_message(
            channel, log_time_ns, bytes(data), log_time_ns, sequence=self._sequence[topic]
        )
        self._sequence[topic] += 1

    def close(self) -> None:
        self._mcap.finish()  # type: ignore[no-untyped-call]
        self._stream.close()


class _Bag2Writer:
    """A ROS 2 bag folder (sqlite3 storage)."""

    def __init__(self, path: Path) -> None:
        self.typestore = ros2_typestore()
        self._bag = Bag2Writer(path, version=9)
        self._bag.open()
        self._connections: dict[str, tuple[Connection, str]] = {}

    def add_topic(self, topic: str, typename: str, *, latched: bool) -> None:
        connection = self._bag.add_connection(
            topic,
            typename,
            typestore=self.typestore,
            offered_qos_profiles=[latched_qos()] if latched else [],
        )
        self._connections[topic] = (connection, typename)

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        connection, typename = self._connections[topic]
        self._bag.write(connection, log_time_ns, self.typestore.serialize_cdr(message, typename))

    def close(self) -> None:
        self._bag.close()


class _Bag1Writer:
    """A ROS 1 bag (lz4-compressed chunks)."""

    def __init__(self, path: Path) -> None:
        self.typestore = ros1_typestore()
        self._bag = Bag1Writer(path)
        self._bag.set_compression(Bag1Writer.CompressionFormat.LZ4)
        self._bag.open()
        self._connections: dict[str, tuple[Connection, str]] = {}

    def add_topic(self, topic: str, typename: str, *, latched: bool) -> None:
        connection = self._bag.add_connection(
            topic,
            typename,
            typestore=self.typestore,
            callerid="/evlog_simulate",
            latching=1 if latched else None,
        )
        self._connections[topic] = (connection, typename)

    def write(self, topic: str, log_time_ns: int, message: object) -> None:
        connection, typename = self._connections[topic]
        self._bag.write(connection, log_time_ns, self.typestore.serialize_ros1(message, typename))

    def close(self) -> None:
        self._bag.close()


def open_writer(fmt: RecordingFormat, path: Path) -> RecordingWriter:
    """A writer of ``fmt`` creating ``path`` (which must not exist).

    Every writer takes the topics first, then the messages in log order, and leaves no
    wall-clock time and no varying library string in the file, so that the same messages
    give the same bytes.
    """
    writers: dict[RecordingFormat, type[_McapRos2Writer | _Bag2Writer | _Bag1Writer]] = {
        RecordingFormat.MCAP: _McapRos2Writer,
        RecordingFormat.ROS2: _Bag2Writer,
        RecordingFormat.ROS1: _Bag1Writer,
    }
    return writers[fmt](path)
