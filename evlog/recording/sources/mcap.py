"""MCAP files read with mcap's own reader, recovering what a damaged file still holds.

Every MCAP file (``ros2`` and ``ros1`` profiles) is read here; messages are handed
on undecoded and :mod:`evlog.recording.reader` decodes them with rosbags, so that
every format yields the same message classes.

Damage is read around, never through, and each thing read around is noted in
:attr:`McapSource.damage`:

- a file with a summary section is read chunk by chunk through the chunk index, in
  log-time order; a chunk that cannot be read (truncated, bad CRC, a compression
  frame that does not decompress) is skipped and the next one read;
- a file without a usable summary (a robot that lost power: truncated, no footer)
  is read from the start, record by record, in file order: a damaged chunk is
  skipped; damage outside a chunk (a truncated record) ends the reading there.

Chunk CRCs are checked, so that a flipped bit cannot turn into plausible values.
"""

from __future__ import annotations

import heapq
import io
import struct
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.well_known import MessageEncoding, SchemaEncoding

from evlog.errors import RecordingError
from evlog.recording._common import describe_error, ros2_typename
from evlog.recording.sources import RawMessage
from evlog.ros.typestore import types_from_definition

if TYPE_CHECKING:
    from collections.abc import Collection, Iterator

    from mcap.records import ChunkIndex
    from mcap.summary import Summary
    from rosbags.interfaces.typing import Typesdict

__all__ = ["MCAP_ERRORS", "McapSource", "mcap_profile"]

MCAP_ERRORS = (
    McapError,
    OSError,
    ValueError,
    EOFError,
    struct.error,
    KeyError,
    RuntimeError,
    MemoryError,
    zstandard.ZstdError,
)
"""What mcap's reader raises on damaged input (RuntimeError: lz4 frames; MemoryError:
a damaged length that asks for more memory than there is)."""

Record = tuple["Schema | None", Channel, Message]


def mcap_profile(path: Path) -> str:
    """The profile an MCAP file's header declares (``ros2``, ``ros1``, ``""``...).

    Raises:
        RecordingError: the file is not an MCAP file.

    """
    try:
        with _BoundedReader(path) as stream:
            try:
                reader = make_reader(stream)  # checks the magic
            except (InvalidMagic, EndOfFile, struct.error) as err:
                raise RecordingError(
                    f"{path}: not an MCAP file (its first bytes are no MCAP magic)"
                ) from err
            return reader.get_header().profile
    except MCAP_ERRORS as err:
        raise RecordingError(f"{path}: not a readable MCAP file: {describe_error(err)}") from err


class _BoundedReader(io.BufferedReader):
    """A file whose reads never ask for more bytes than are left in it.

    A damaged length field can ask for exabytes; clamped, the read is short and the
    record reader reports the damage instead of running out of memory.
    """

    def __init__(self, path: Path) -> None:
        super().__init__(io.FileIO(path, "r"))
        self.size = path.stat().st_size

    def read(self, size: int | None = -1, /) -> bytes:
        if size is not None and size > 0:
            size = min(size, max(self.size - self.tell(), 0))
            if size == 0:
                return b""
        return super().read(size)


def _typename(schema: Schema | None) -> str:
    return ros2_typename(schema.name) if schema is not None and schema.name else ""


class McapSource:
    """An MCAP file open for reading: channels, definitions and raw messages.

    Raises:
        RecordingError: nothing of the file is readable (no channel could be found
            in a damaged file), or its messages are not ROS messages.

    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._damage: dict[str, None] = {}
        self._stream: BinaryIO = _BoundedReader(path)
        self._size = path.stat().st_size
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._counts: dict[int, int] = {}
        self._chunks: list[ChunkIndex] = []
        summary = self._summary()
        if summary is not None:
            self._schemas = dict(summary.schemas)
            self._channels = dict(summary.channels)
            self._chunks = sorted(
                summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset)
            )
            if summary.statistics is not None:
                self._counts = dict(summary.statistics.channel_message_counts)
        if not self._channels:
            self._scan()
        if not self._channels and self._damage:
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

    @property
    def damage(self) -> str | None:
        """What was read around, one note per damage, or None for an intact file."""
        return "; ".join(self._damage) if self._damage else None

    def _note(self, text: str) -> None:
        self._damage[text] = None

    def _summary(self) -> Summary | None:
        """The summary section, or None (then noted as damage if it is unusable)."""
        try:
            self._stream.seek(0)
            summary = make_reader(self._stream).get_summary()
        except MCAP_ERRORS as err:
            # a truncated file: what stands where the footer should is garbage
            kind = type(err).__name__
            self._note(f"no usable summary section or footer ({kind}), read from the start")
            return None
        if summary is None:
            return None  # a valid file may have no summary: read from the start
        known = set(summary.channels)
        if any(
            not set(chunk.message_index_offsets) <= known
            or not 0 < chunk.chunk_start_offset < self._size
            for chunk in summary.chunk_indexes
        ):
            self._note(
                "the summary section's chunk index does not fit the file, read from the start"
            )
            return None
        return summary

    def _scan(self) -> None:
        """Learn channels and counts from the data section (no summary to tell)."""
        for _, channel, _ in self._linear(None):
            self._channels.setdefault(channel.id, channel)
            self._counts[channel.id] = self._counts.get(channel.id, 0) + 1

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
        """The parse trees of the ``ros1msg`` / ``ros2msg`` / ``ros2idl`` schemas embedded."""
        types: Typesdict = {}
        for schema in self._schemas.values():
            if not schema.data:
                continue
            if schema.encoding in {SchemaEncoding.ROS1, SchemaEncoding.ROS2}:
                types.update(types_from_definition(schema.data.decode(), _typename(schema)))
            elif schema.encoding == SchemaEncoding.ROS2IDL:
                types.update(
                    types_from_definition(schema.data.decode(), _typename(schema), idl=True)
                )
        return types

    def messages(self, topics: Collection[str]) -> Iterator[RawMessage]:
        """The raw messages of ``topics``.

        In log-time order when the file has a chunk index, else in file order (the
        frame assembler's reorder window absorbs what is out of order). Damage is read
        around and noted in :attr:`damage`.
        """
        if not topics:
            return
        wanted = set(topics)
        records = self._indexed(wanted) if self._chunks else self._linear(wanted)
        for schema, channel, message in records:
            yield RawMessage(channel.topic, _typename(schema), message.log_time, message.data)

    def _indexed(self, topics: set[str]) -> Iterator[Record]:
        """The messages of ``topics`` chunk by chunk, merged into log-time order."""
        ids = {i for i, channel in self._channels.items() if channel.topic in topics}
        chunks = [
            c
            for c in self._chunks
            if not c.message_index_offsets or ids & set(c.message_index_offsets)
        ]
        # mcap's SeekingReader.iter_messages merges chunks into log-time order the
        # same way, but its first unreadable chunk ends the iteration, and its queue
        # (mcap._message_queue) is private: evlog merges itself so as to step over a
        # chunk. Chunks in order of their first message; a message is yielded once no
        # chunk left to read can hold an earlier one: (log time, chunk offset, index)
        # order, as mcap's.
        queue: list[tuple[int, int, int, Message]] = []
        for chunk in chunks:
            while queue and queue[0][0] < chunk.message_start_time:
                yield self._record(heapq.heappop(queue)[3])
            for index, message in enumerate(self._chunk_messages(chunk)):
                if message.channel_id in ids:
                    heapq.heappush(
                        queue, (message.log_time, chunk.chunk_start_offset, index, message)
                    )
        while queue:
            yield self._record(heapq.heappop(queue)[3])

    def _record(self, message: Message) -> Record:
        channel = self._channels[message.channel_id]
        return self._schemas.get(channel.schema_id), channel, message

    def _chunk_messages(self, index: ChunkIndex) -> list[Message]:
        """The messages of one indexed chunk; none (noted) when it cannot be read."""
        offset = index.chunk_start_offset
        try:
            # the chunk record read by hand (its opcode and length checked against the
            # file before mcap's Chunk.read), because the summary that points here may
            # be what is damaged
            self._stream.seek(offset)
            record = ReadDataStream(self._stream)
            try:
                opcode, length = record.read1(), record.read8()
            except (EndOfFile, struct.error):
                opcode, length = None, 0
            if opcode != Opcode.CHUNK:
                raise McapError("no chunk record there")
            if length > self._size - offset:
                raise McapError("its length runs past the end of the file")
            return self._unpack(Chunk.read(record))
        except MCAP_ERRORS as err:
            self._note(f"chunk at byte {offset} unreadable ({describe_error(err)}), skipped")
            return []

    def _unpack(self, chunk: Chunk) -> list[Message]:
        """A chunk's messages (its schemas and channels are learnt on the way).

        Raises:
            McapError: the chunk is damaged (its CRC, its compression, its records).

        """
        # A damaged size field must not make the decompressor allocate without bound,
        # but grids and depth images compress a thousandfold: allow that, up to 1 GiB.
        limit = max(1024 * len(chunk.data), 1 << 30) if chunk.compression else len(chunk.data)
        if chunk.uncompressed_size > limit or len(chunk.data) > self._size:
            raise McapError(f"implausible sizes: {chunk.uncompressed_size} uncompressed bytes")
        messages = []
        # breakup_chunk is what mcap's own readers split a chunk with (it is not in
        # mcap.stream_reader.__all__): the one way to read, and CRC-check, one chunk
        # apart from the records around it
        for record in breakup_chunk(chunk, validate_crc=True):
            if isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Schema):
                self._schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                self._channels.setdefault(record.id, record)
        return messages

    def _linear(self, topics: set[str] | None) -> Iterator[Record]:
        """Messages in file order, from the start, skipping damaged chunks."""
        read = 0
        lost = 0
        for message in self._linear_messages():
            channel = self._channels.get(message.channel_id)
            if channel is None:
                lost += 1
                continue
            read += 1
            if topics is None or channel.topic in topics:
                yield self._schemas.get(channel.schema_id), channel, message
        if lost:
            self._note(f"{lost} messages on channels whose definition was lost were skipped")

    def _linear_messages(self) -> Iterator[Message]:
        """The data section's messages, at the top level or in chunks.

        Schemas and channels are learnt on the way; damage is noted where the reading
        stops (outside a chunk) or skips (a chunk).
        """
        self._stream.seek(0)
        # chunks are emitted whole and split here, so that a damaged one is skipped
        # instead of ending the reading (as StreamReader's own splitting would)
        reader = StreamReader(self._stream, emit_chunks=True, record_size_limit=max(self._size, 1))
        records = reader.records
        while True:
            position = self._stream.tell()
            try:
                record = next(records)
            except StopIteration:
                return
            except MCAP_ERRORS as err:
                self._note(
                    f"damaged at byte {position} ({describe_error(err)}): the rest of the file "
                    "is unreadable"
                )
                return
            if isinstance(record, DataEnd):
                return  # the summary section follows: nothing more to read
            if isinstance(record, Schema):
                self._schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                self._channels.setdefault(record.id, record)
            elif isinstance(record, Message):
                yield record
            elif isinstance(record, Chunk):
                try:
                    yield from self._unpack(record)
                except MCAP_ERRORS as err:
                    what = describe_error(err)
                    self._note(f"chunk at byte {position} unreadable ({what}), skipped")
