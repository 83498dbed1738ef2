"""MCAP files read with mcap's own reader, recovering what a damaged file still holds.

How: :class:`McapSource`; docs/robustness.md#damaged-recordings.
"""

from __future__ import annotations

import heapq
import io
import os
import struct
import zlib
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, McapRecord, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.well_known import MessageEncoding

from evlog.errors import RecordingError
from evlog.recording._common import describe_error, ros2_typename
from evlog.recording.sources import RawMessage
from evlog.recording.sources._mcap_salvage import (
    UNWRITTEN,
    ChunkError,
    inflate,
    plausible_header,
    read_cut_chunk,
    record_starts,
    schema_types,
    summary_disagreement,
    whole_records,
)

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

_MAGIC = b"\x89MCAP0\r\n"
_HEADER = struct.Struct("<BQ")
"""A record's opcode and length."""
_FOOTER = struct.Struct("<BQQQI8s")
"""The footer record (opcode, length, summary start, summary offsets' start, summary
CRC) and the closing magic."""
_DATA_RECORDS = frozenset(
    {
        Opcode.SCHEMA,
        Opcode.CHANNEL,
        Opcode.MESSAGE,
        Opcode.CHUNK,
        Opcode.MESSAGE_INDEX,
        Opcode.ATTACHMENT,
        Opcode.METADATA,
        Opcode.DATA_END,
    }
)
"""The records a data section holds: what resynchronising looks for."""
_RESYNC_PARSE = 1 << 24
"""Records up to this length are parsed whole when resynchronising (longer ones: their
header and the next record's)."""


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
                if stream.size == 0:
                    raise RecordingError(f"{path}: the file is empty (0 bytes)") from err
                raise RecordingError(
                    f"{path}: not an MCAP file (its first bytes are no MCAP magic)"
                ) from err
            try:
                return reader.get_header().profile
            except (EndOfFile, struct.error) as err:
                raise RecordingError(
                    f"{path}: not a readable MCAP file: it ends at byte {stream.size}, inside "
                    "its header record (cut)"
                ) from err
    except MCAP_ERRORS as err:
        raise RecordingError(f"{path}: not a readable MCAP file: {describe_error(err)}") from err


class _BoundedReader(io.BufferedReader):
    """A file whose reads never ask for more bytes than are left in it.

    A damaged length field can ask for exabytes; clamped, the read is short and the
    record reader reports the damage instead of running out of memory. A read that
    comes back shorter than the file had bytes for means the file was cut while it
    was read: that is said, not taken for damage.
    """

    def __init__(self, path: Path) -> None:
        super().__init__(io.FileIO(path, "r"))
        self.path = path
        self.size = os.fstat(self.fileno()).st_size

    def read(self, size: int | None = -1, /) -> bytes:
        if size is None or size < 0:
            return super().read(size)
        size = min(size, max(self.size - self.tell(), 0))
        if size == 0:
            return b""
        data = super().read(size)
        if len(data) < size:
            now = os.fstat(self.fileno()).st_size
            raise RecordingError(
                f"{self.path}: the file changed while it was read (it had {self.size} "
                f"bytes, it has {now}): read it again once it is written"
            )
        return data


def _typename(schema: Schema | None) -> str:
    return ros2_typename(schema.name) if schema is not None and schema.name else ""


class McapSource:
    """An MCAP file open for reading: channels, definitions and raw messages.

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
      skipped, bytes that hold no record are skipped to the next record that fits, and
      the chunk a cut file ends in gives the records before the cut
      (:mod:`~evlog.recording.sources._mcap_salvage`, which also bounds what a chunk
      may inflate to).

    Chunk CRCs are checked, so that a flipped bit cannot turn into plausible values; so
    is the summary's, and a summary written without one is checked against the data
    section's schemas and channels.

    Raises:
        RecordingError: nothing of the file is readable (no channel could be found
            in a damaged file), or its messages are not ROS messages.

    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._damage: dict[str, None] = {}
        self._stream: BinaryIO = _BoundedReader(path)
        self._stat = os.fstat(self._stream.fileno())
        self._size = self._stat.st_size
        self._regions: list[tuple[int, int, str, str]] = []
        """``(offset, length, why, what then)`` of each run of bytes skipped."""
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
        notes = list(self._damage)
        if self._regions:
            notes.append(self._regions_note())
        return "; ".join(notes) if notes else None

    def _regions_note(self) -> str:
        """The runs of bytes that held no record, in one note: how many, where, why."""
        total = sum(length for _, length, _, _ in self._regions)
        if len(self._regions) == 1:
            ((at, length, why, then),) = self._regions
            return f"skipped {length} bytes from byte {at} that hold no record ({why}), {then}"
        places = [f"{length} from byte {at}" for at, length, _, _ in self._regions[:5]]
        if len(self._regions) > 5:
            places.append(f"{len(self._regions) - 5} more places")
        return (
            f"skipped {total} bytes that hold no record ({', '.join(places)}), "
            f"{self._regions[-1][3]}"
        )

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
        crc = self._summary_crc_matches()
        if crc is False:
            self._note(
                "the summary section is damaged (its CRC does not match), read from the "
                "data section"
            )
            return None
        if crc is None and (disagreement := self._disagreement(summary)):
            self._note(
                f"the summary section is damaged ({disagreement}; the summary has no CRC), "
                "read from the data section"
            )
            return None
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

    def _summary_crc_matches(self) -> bool | None:
        """Whether the summary section's bytes match the CRC its footer holds.

        None when there is no CRC to check (0: the file was written without). The
        footer's CRC covers the summary section and the footer's first two fields; a
        summary's copy of a schema or channel that one flipped byte changed would
        otherwise shadow the data section's intact one.
        """
        footer = os.pread(self._stream.fileno(), _FOOTER.size, self._size - _FOOTER.size)
        opcode, _, start, _, crc, _ = _FOOTER.unpack_from(footer)
        end = self._size - len(_MAGIC) - 4  # up to the footer's CRC field
        if opcode != Opcode.FOOTER or not 0 < start < end:
            return True
        if crc == 0:
            return None
        computed = 0
        for at in range(start, end, 1 << 20):
            piece = os.pread(self._stream.fileno(), min(1 << 20, end - at), at)
            computed = zlib.crc32(piece, computed)
        return bool(computed == crc)

    def _disagreement(self, summary: Summary) -> str | None:
        """How a summary without a CRC disagrees with the data section, or None.

        The summary repeats the data section's schemas and channels; without a CRC, a
        damaged copy is found by reading the data section's own copies, from the
        start until it has defined every one the summary holds (usually its first
        chunk; the whole file when the summary holds an id the data section does not
        define). The data section's copies are the ones the messages were written
        after, so they are read (:func:`~evlog.recording.sources._mcap_salvage.\
summary_disagreement` says where the summary's copy is the damaged one).
        """
        wanted = summary.schemas.keys(), summary.channels.keys()
        defined = 0
        for _ in self._linear_messages():
            if len(self._schemas) + len(self._channels) == defined:
                continue
            defined = len(self._schemas) + len(self._channels)
            if wanted[0] <= self._schemas.keys() and wanted[1] <= self._channels.keys():
                break
        found = summary_disagreement(summary, self._schemas, self._channels)
        self._schemas, self._channels = {}, {}
        return found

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
            types.update(schema_types(schema))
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
            return self._unpack(Chunk.read(record), offset)
        except MCAP_ERRORS as err:
            self._note(f"chunk at byte {offset} unreadable ({describe_error(err)}), skipped")
            return []

    def _unpack(self, chunk: Chunk, position: int) -> list[Message]:
        """A chunk's messages (its schemas and channels are learnt on the way).

        A chunk whose data ends in zeros (blocks never written: a power cut) gives the
        messages before them, noted.

        Raises:
            McapError: the chunk is damaged (its sizes, CRC, compression, records).

        """
        try:
            content = inflate(chunk)
        except ChunkError:
            zeros = len(chunk.data) - len(chunk.data.rstrip(b"\0"))
            if zeros < UNWRITTEN:
                raise
            cut = replace(chunk, data=chunk.data[: len(chunk.data) - zeros])
            return self._cut_chunk(cut, position, f"ends in {zeros} zero bytes")
        plain = replace(chunk, compression="", data=content, uncompressed_size=len(content))
        return self._chunk_content(plain, validate_crc=True)

    def _chunk_content(self, plain: Chunk, *, validate_crc: bool) -> list[Message]:
        """The messages of an uncompressed chunk; schemas and channels learnt on the way."""
        messages = []
        # breakup_chunk is what mcap's own readers split a chunk with (it is not in
        # mcap.stream_reader.__all__): the one way to read, and CRC-check, one chunk
        # apart from the records around it
        for record in breakup_chunk(plain, validate_crc=validate_crc):
            if isinstance(record, Message):
                messages.append(record)
            elif isinstance(record, Schema):
                self._schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                self._channels.setdefault(record.id, record)
        return messages

    def _cut_chunk(self, chunk: Chunk, position: int, how: str) -> list[Message]:
        """The messages before the cut of a chunk whose data stops short (noted)."""
        content = inflate(chunk, cut=True)
        whole = content[: whole_records(content)]
        # no CRC to check: the bytes before a cut are as written, and zstd and lz4 give
        # out a block only once they have all of it
        messages = self._chunk_content(
            replace(chunk, compression="", data=whole, uncompressed_crc=0), validate_crc=False
        )
        kept = f"its first {len(messages)} messages read" if messages else "no whole message"
        self._note(f"chunk at byte {position} {how} ({kept})")
        return messages

    def _linear(self, topics: set[str] | None) -> Iterator[Record]:
        """Messages in file order, from the start, skipping damaged chunks."""
        lost = 0
        for message in self._linear_messages():
            channel = self._channels.get(message.channel_id)
            if channel is None:
                lost += 1
                continue
            if topics is None or channel.topic in topics:
                yield self._schemas.get(channel.schema_id), channel, message
        if lost:
            self._note(f"{lost} messages on channels whose definition was lost were skipped")

    def _linear_messages(self) -> Iterator[Message]:
        """The data section's messages, at the top level or in chunks.

        Schemas and channels are learnt on the way. A damaged chunk is skipped; bytes
        that hold no record are skipped to the next record that fits (noted); a chunk
        cut by the end of the file gives what it holds before the cut.
        """
        at = len(_MAGIC)
        while at < self._size:
            head = os.pread(self._stream.fileno(), _HEADER.size, at)
            if len(head) < _HEADER.size:
                self._changed_or(f"the file ends in a record header at byte {at}")
                return
            opcode, length = _HEADER.unpack(head)
            if not plausible_header(opcode, length, self._size - at - _HEADER.size):
                at = self._resync(at, "no record starts there")
                continue
            if opcode == Opcode.CHUNK and at + _HEADER.size + length > self._size:
                yield from self._last_chunk(at)
                return
            try:
                self._stream.seek(at)
                # mcap reads the record (one StreamReader a record: its iterator ends at
                # the first error, and evlog reads on)
                reader = StreamReader(
                    self._stream, skip_magic=True, emit_chunks=True, record_size_limit=None
                )
                record = next(iter(reader.records), None)
            except MCAP_ERRORS as err:
                at = self._resync(at, describe_error(err))
                continue
            if isinstance(record, DataEnd | Footer):
                return  # the summary section follows: nothing more to read
            yield from self._learn(record, at)
            at += _HEADER.size + length
        self._note(f"the file ends at byte {at} with no data end record (cut there)")

    def _learn(self, record: McapRecord | None, at: int) -> Iterator[Message]:
        """The messages of a record of the data section; its schema or channel learnt."""
        if isinstance(record, Schema):
            self._schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self._channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            yield record
        elif isinstance(record, Chunk):
            try:
                yield from self._unpack(record, at)
            except MCAP_ERRORS as err:
                self._note(f"chunk at byte {at} unreadable ({describe_error(err)}), skipped")

    def _last_chunk(self, at: int) -> list[Message]:
        """The messages of the chunk at ``at``, cut by the end of the file."""
        try:
            chunk = read_cut_chunk(self._stream.fileno(), at, self._size)
            return self._cut_chunk(chunk, at, f"cut at byte {self._size}")
        except MCAP_ERRORS as err:
            self._note(f"chunk at byte {at} cut and unreadable ({describe_error(err)})")
            return []

    def _resync(self, at: int, why: str) -> int:
        """Where reading goes on after damage at byte ``at``: the next record that fits.

        The places a record header fits are found at memory speed
        (:func:`~evlog.recording._mcap_salvage.record_starts`); the first whose record
        parses and is followed by another header that fits (or the end) is taken.
        Noted: how many bytes were skipped, from where.
        """
        for place in record_starts(self.path, at + 1, self._size):
            if self._fits(place):
                self._skipped(at, place - at, why, to_end=False)
                return place
        self._skipped(at, self._size - at, why, to_end=True)
        return self._size

    def _fits(self, at: int) -> bool:
        """Whether a record of the data section starts at ``at`` (resynchronising).

        Its header fits, mcap parses it, and the next record's header fits too (or the
        file ends there); a chunk cut by the end of the file has a chunk's fields.
        """
        fd = self._stream.fileno()
        opcode, length = _HEADER.unpack(os.pread(fd, _HEADER.size, at))
        end = at + _HEADER.size + length
        cut = opcode == Opcode.CHUNK and end > self._size
        if opcode not in _DATA_RECORDS or (
            not cut and end < self._size and not self._header_fits(end)
        ):
            return False
        try:
            if cut:
                read_cut_chunk(fd, at, self._size)
            elif length <= _RESYNC_PARSE:
                record = io.BytesIO(os.pread(fd, _HEADER.size + length, at))
                next(iter(StreamReader(record, skip_magic=True, emit_chunks=True).records))
        except (*MCAP_ERRORS, StopIteration):
            return False
        return True

    def _header_fits(self, at: int) -> bool:
        """Whether the bytes at ``at`` make a record header that fits in the file."""
        head = os.pread(self._stream.fileno(), _HEADER.size, at)
        if len(head) < _HEADER.size:
            return False
        opcode, length = _HEADER.unpack(head)
        return plausible_header(opcode, length, self._size - at - _HEADER.size)

    def _skipped(self, at: int, length: int, why: str, *, to_end: bool) -> None:
        """Note ``length`` bytes skipped from byte ``at``, where ``why`` no record was read."""
        self._changed_or("")
        tail = "to the end of the file" if to_end else "read on from the next record"
        if (at, length, why, tail) not in self._regions:  # once, however often it is read
            self._regions.append((at, length, why, tail))

    def _changed_or(self, note: str) -> None:
        """Raise if the file changed while it was read, else note ``note`` (if any).

        Raises:
            RecordingError: the file's size or modification time changed since it was
                opened (rewritten while read).

        """
        now = os.fstat(self._stream.fileno())
        if (now.st_size, now.st_mtime_ns) != (self._stat.st_size, self._stat.st_mtime_ns):
            raise RecordingError(
                f"{self.path}: the file changed while it was read (it had "
                f"{self._stat.st_size} bytes, it has {now.st_size}): read it again once it "
                "is written"
            )
        if note:
            self._note(note)
