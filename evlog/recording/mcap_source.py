"""MCAP files read with mcap's own reader: ROS 1 profile, and what rosbags refuses.

mcap's reader recovers messages from files without a summary section, or
truncated ones (a robot that lost power): the data section is then read from the
start, in file order, up to the damage, which :attr:`McapSource.damage` reports. Messages
are handed on undecoded; :mod:`evlog.recording.reader` decodes them with rosbags
so that every format yields the same message classes.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.well_known import MessageEncoding, SchemaEncoding
from rosbags.typesys import get_types_from_msg
from rosbags.typesys.msg import normalize_msgtype

from evlog.errors import RecordingError

if TYPE_CHECKING:
    from collections.abc import Collection, Iterator

    from mcap.reader import McapReader
    from mcap.records import Channel, Schema
    from rosbags.interfaces.typing import Typesdict

__all__ = ["MCAP_ERRORS", "McapSource", "mcap_profile"]

MCAP_ERRORS = (McapError, OSError, ValueError, EOFError, struct.error, KeyError, RuntimeError)
"""What mcap's reader raises on damaged input (RuntimeError: lz4 / zstd frames)."""

_MAGIC = b"\x89MCAP0\r\n"


def mcap_profile(path: Path) -> str:
    """The profile an MCAP file's header declares (``ros2``, ``ros1``, ``""``...).

    Raises:
        RecordingError: the file is not an MCAP file.

    """
    try:
        with path.open("rb") as stream:
            if stream.read(len(_MAGIC)) != _MAGIC:
                raise RecordingError(
                    f"{path}: not an MCAP file (its first bytes are no MCAP magic)"
                )
            stream.seek(0)
            return make_reader(stream).get_header().profile
    except MCAP_ERRORS as err:
        raise RecordingError(f"{path}: not a readable MCAP file: {_describe(err)}") from err


def _describe(err: BaseException) -> str:
    return f"{type(err).__name__}: {err}" if str(err) else type(err).__name__


def _typename(schema: Schema | None) -> str:
    return normalize_msgtype(schema.name) if schema is not None and schema.name else ""


class McapSource:
    """An MCAP file open for reading: channels, definitions and raw messages."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.damage: str | None = None
        """What was wrong where reading stopped, when the file is damaged."""
        self._stream: BinaryIO = path.open("rb")
        self._seeking = True
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._counts: dict[int, int] = {}
        try:
            self._reader: McapReader = make_reader(self._stream)
            summary = self._reader.get_summary()
        except MCAP_ERRORS as err:
            # No usable summary or footer (a truncated file): read from the start.
            self.damage = f"no usable summary section ({_describe(err)})"
            self._seeking = False
            summary = None
        if summary is not None and summary.channels:
            self._schemas = dict(summary.schemas)
            self._channels = dict(summary.channels)
            if summary.statistics is not None:
                self._counts = dict(summary.statistics.channel_message_counts)
        else:
            self._scan()
        if not self._channels and self.damage is not None:
            self.close()
            raise RecordingError(f"{path}: not a readable MCAP file: {self.damage}")
        encodings = {channel.message_encoding for channel in self._channels.values()}
        self.ros1 = MessageEncoding.ROS1 in encodings and MessageEncoding.CDR not in encodings
        """Whether messages are ROS 1 serialized (else CDR)."""
        unknown = encodings - {MessageEncoding.ROS1, MessageEncoding.CDR}
        if unknown:
            self.close()
            raise RecordingError(
                f"{path}: message encodings {sorted(unknown)!r} are not ROS ones "
                "(expected 'cdr' or 'ros1')"
            )

    def _reader_from_start(self) -> McapReader:
        self._stream.seek(0)
        if self._seeking:
            return make_reader(self._stream)
        return NonSeekingReader(self._stream, validate_crcs=False)

    def _scan(self) -> None:
        """Learn channels and counts from the data section (no summary to tell)."""
        try:
            reader = self._reader_from_start()
            for schema, channel, _ in reader.iter_messages(log_time_order=False):
                self._channels.setdefault(channel.id, channel)
                if schema is not None:
                    self._schemas.setdefault(schema.id, schema)
                self._counts[channel.id] = self._counts.get(channel.id, 0) + 1
        except MCAP_ERRORS as err:
            read = sum(self._counts.values())
            self.damage = f"damaged after {read} messages ({_describe(err)})"

    def close(self) -> None:
        """Close the file."""
        self._stream.close()

    def topics(self) -> dict[str, tuple[str, int, bool]]:
        """Topic -> ``(typename, message count, embeds a definition)``."""
        topics: dict[str, tuple[str, int, bool]] = {}
        for channel_id, channel in self._channels.items():
            schema = self._schemas.get(channel.schema_id)
            embedded = schema is not None and bool(schema.data)
            _, count, had = topics.get(channel.topic, ("", 0, False))
            topics[channel.topic] = (
                _typename(schema),
                count + self._counts.get(channel_id, 0),
                embedded or had,
            )
        return topics

    def definitions(self) -> Typesdict:
        """The parse trees of the ``ros1msg`` / ``ros2msg`` schemas the file embeds."""
        types: Typesdict = {}
        for schema in self._schemas.values():
            if schema.data and schema.encoding in {SchemaEncoding.ROS1, SchemaEncoding.ROS2}:
                types.update(get_types_from_msg(schema.data.decode(), _typename(schema)))
        return types

    def messages(
        self, topics: Collection[str]
    ) -> Iterator[tuple[str, str, int, bytes | memoryview]]:
        """``(topic, typename, log_time_ns, raw)`` of ``topics``, in log-time order.

        Raises:
            RecordingError: the file is damaged where the messages are.

        """
        if not topics:
            return
        reader = self._reader_from_start()
        try:
            if self._seeking:
                records = reader.iter_messages(topics=list(topics))
            else:  # file order: the reorder window absorbs what is out of order
                records = reader.iter_messages(topics=list(topics), log_time_order=False)
            for schema, channel, message in records:
                yield channel.topic, _typename(schema), message.log_time, message.data
        except MCAP_ERRORS as err:
            if self._seeking:
                raise RecordingError(f"{self.path}: cannot read on: {err}") from err
            # damage already found (and reported) by the scan: stop where it is
