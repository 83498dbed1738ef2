"""What mcap's reader cannot do with a damaged MCAP file: bounded chunks, cuts, resyncing.

Chunks are inflated in a stream, never past the size they declare; a chunk cut by
the end of the file gives the records before the cut; bytes that hold no record are
skipped at memory speed; a summary without a CRC is checked against the data
section's copies. See docs/robustness.md ("Damaged recordings").
"""

from __future__ import annotations

import contextlib
import errno
import os
import struct
from typing import TYPE_CHECKING

import lz4.frame
import numpy as np
import zstandard
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Schema
from mcap.well_known import SchemaEncoding
from rosbags.typesys import TypesysError

from evlog.recording._common import ros2_typename
from evlog.ros.typestore import types_from_definition

if TYPE_CHECKING:
    from collections.abc import Iterator, Mapping

    from mcap.summary import Summary
    from rosbags.interfaces.typing import Typesdict

__all__ = [
    "CHUNK_LIMIT",
    "UNWRITTEN",
    "ChunkError",
    "inflate",
    "plausible_header",
    "read_cut_chunk",
    "record_starts",
    "schema_types",
    "summary_disagreement",
    "whole_records",
]

CHUNK_LIMIT = 1 << 30
"""The most a chunk may declare it holds uncompressed (1 GiB). A chunk holds at least
one whole message, and grids and depth images compress a thousandfold and more (a
16 MB map of unknown cells is 2 KB of zstd), so no ratio to the compressed size can
tell damage from a real chunk; its declared size bounds what it may inflate to."""

UNWRITTEN = 512
"""Zero bytes at the end of a chunk's data that read as blocks never written (a disk
sector): the chunk is then read as cut where the zeros start."""

_PIECE = 1 << 20
"""Bytes inflated (and compressed bytes fed) at a time."""
_WINDOW = 1 << 22
"""Bytes scanned at a time when resynchronising."""
_HEADER = struct.Struct("<BQ")
_CHUNK_FIELDS = struct.Struct("<QQQII")
"""A chunk's start and end time, uncompressed size and CRC, its compression's length."""

_MINIMUM: dict[int, int] = {
    Opcode.HEADER: 8,
    Opcode.FOOTER: 20,
    Opcode.SCHEMA: 14,
    Opcode.CHANNEL: 16,
    Opcode.MESSAGE: 22,
    Opcode.CHUNK: 40,
    Opcode.MESSAGE_INDEX: 6,
    Opcode.CHUNK_INDEX: 56,
    Opcode.ATTACHMENT: 36,
    Opcode.ATTACHMENT_INDEX: 44,
    Opcode.STATISTICS: 46,
    Opcode.METADATA: 8,
    Opcode.METADATA_INDEX: 16,
    Opcode.SUMMARY_OFFSET: 17,
    Opcode.DATA_END: 4,
}
"""The shortest content of each record kind (its fixed fields and empty strings, maps
and arrays). Opcode 0 and 0x10-0x7F are no record at all; 0x80-0xFF are
applications' own, read past (as mcap does) when met in order, never resynced to."""

_IS_RECORD = np.zeros(256, dtype=bool)
_SHORTEST = np.zeros(256, dtype=np.uint64)
for _opcode, _length in _MINIMUM.items():
    _IS_RECORD[_opcode] = True
    _SHORTEST[_opcode] = _length


class ChunkError(McapError):
    """A chunk whose sizes, compression or content do not fit together."""


def plausible_header(opcode: int, length: int, room: int) -> bool:
    """Whether a record of ``opcode`` and ``length`` fits where ``room`` bytes follow.

    A chunk may run past the end of the file (a cut), up to :data:`CHUNK_LIMIT`.
    """
    if opcode in _MINIMUM:
        fits = length <= room or (opcode == Opcode.CHUNK and length <= CHUNK_LIMIT)
        return length >= _MINIMUM[opcode] and fits
    return opcode >= 0x80 and length <= room


def record_starts(path: str | os.PathLike[str], start: int, size: int) -> Iterator[int]:
    """The places at or after ``start`` where a known record's header fits, in order.

    Scanned a window at a time with numpy: an opcode byte of a known record kind, then
    a length that the record kind allows and the file has room for. Runs of zeros go at
    the speed of memory, and holes of a sparse file are jumped over (``SEEK_DATA``): a
    zero byte is no opcode. A random byte passes with a chance of 2^-30 or so, so the
    caller checks each place further (the record parses and the next one fits).
    """
    fd = os.open(path, os.O_RDONLY)
    try:
        at = start
        while at + _HEADER.size <= size:
            try:
                at = os.lseek(fd, at, os.SEEK_DATA)
            except OSError as err:
                if err.errno == errno.ENXIO:
                    return  # only a hole is left
                # a file system without SEEK_DATA: scan every byte
            window = os.pread(fd, min(_WINDOW, size - at), at)
            zeros = len(window) - len(window.lstrip(b"\0"))
            if zeros or len(window) < _HEADER.size:
                at += max(zeros, 1)
                continue
            yield from _window_starts(window, at, size)
            at += len(window) - (_HEADER.size - 1)
    finally:
        os.close(fd)


def _window_starts(window: bytes, at: int, size: int) -> Iterator[int]:
    """:func:`record_starts` within ``window``, the file's bytes from ``at``."""
    data = np.frombuffer(window, dtype=np.uint8)
    count = len(data) - (_HEADER.size - 1)  # places whose length field is in the window
    places = np.flatnonzero(_IS_RECORD[data[:count]])
    if not places.size:
        return
    lengths = np.zeros(places.size, dtype=np.uint64)
    for byte in range(8):
        lengths |= data[places + 1 + byte].astype(np.uint64) << np.uint64(8 * byte)
    opcodes = data[places]
    room = np.uint64(size - at - _HEADER.size) - places.astype(np.uint64)
    cut = (opcodes == Opcode.CHUNK) & (lengths <= CHUNK_LIMIT)
    fits = (lengths >= _SHORTEST[opcodes]) & ((lengths <= room) | cut)
    for place in places[fits]:
        yield at + int(place)


def whole_records(content: bytes | bytearray) -> int:
    """How many bytes of a chunk's ``content`` are whole records (the rest is cut)."""
    at = 0
    while at + _HEADER.size <= len(content):
        _, length = _HEADER.unpack_from(content, at)
        if at + _HEADER.size + length > len(content):
            break
        at += _HEADER.size + length
    return at


def inflate(chunk: Chunk, *, cut: bool = False) -> bytes:
    """A chunk's records, uncompressed: all of them, or (``cut``) what precedes the cut.

    Sizes are checked before inflating (the declared one against :data:`CHUNK_LIMIT`
    and the compression frame's), and inflating is bounded: one call that stops past
    the declared size, or a stream of pieces where the frame does not say its size or
    the chunk is cut. Memory stays within twice the declared size. A whole chunk must
    inflate to exactly its declared size; a cut one gives what decodes before the
    break, which is exact where the bytes are as written (zstd and lz4 hand out a
    block only when they have all of it).

    Raises:
        ChunkError: a whole chunk whose sizes disagree or whose compression breaks;
            an unknown compression.

    """
    declared = chunk.uncompressed_size
    if chunk.compression and declared > CHUNK_LIMIT and not cut:
        raise ChunkError(
            f"it declares {declared} bytes uncompressed, more than a chunk may hold ({CHUNK_LIMIT})"
        )
    if not chunk.compression:
        return chunk.data
    limit = min(declared, CHUNK_LIMIT)
    framed = _frame_size(chunk)
    if framed is not None and framed > limit and not cut:
        raise ChunkError(f"its {chunk.compression} frame says {framed} bytes, the chunk {declared}")
    if cut:
        return _inflated_before_break(chunk, limit)
    try:
        if framed is None and chunk.compression == "zstd":
            # a piece at a time: a frame that does not say its size stops one byte past
            # the declared one
            content = b"".join(_inflated(chunk, limit + 1))
        elif chunk.compression == "zstd":
            # one call, bounded: the frame says its size, and it is no more than declared
            content = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=limit)
        else:
            decompressor = lz4.frame.LZ4FrameDecompressor()
            content = decompressor.decompress(chunk.data, max_length=limit + 1)
    except (zstandard.ZstdError, RuntimeError) as err:  # lz4 raises RuntimeError
        raise ChunkError(f"its {chunk.compression} data does not decompress: {err}") from err
    if len(content) != declared:
        more = "more" if len(content) > declared else "less"
        raise ChunkError(f"it inflates to {more} than the {declared} bytes it declares")
    return content


def _inflated_before_break(chunk: Chunk, limit: int) -> bytes:
    """What a cut chunk's compressed data inflates to before it breaks (``limit`` at most)."""
    pieces: list[bytes] = []
    # the break ends the stream: the pieces before it are kept (extend appends each
    # piece as it comes)
    with contextlib.suppress(zstandard.ZstdError, RuntimeError):
        pieces.extend(_inflated(chunk, limit))
    return b"".join(pieces)


def _frame_size(chunk: Chunk) -> int | None:
    """The uncompressed size a chunk's first frame header gives, if it gives one."""
    try:
        if chunk.compression == "zstd":
            size = zstandard.frame_content_size(chunk.data)
            return size if size >= 0 else None
        if chunk.compression == "lz4":
            size = int(lz4.frame.get_frame_info(chunk.data)["content_size"])
            return size or None
    except (zstandard.ZstdError, RuntimeError, ValueError):
        return None  # a damaged frame header: inflating says what is wrong
    raise ChunkError(f"unknown compression {chunk.compression!r}")


def _inflated(chunk: Chunk, most: int) -> Iterator[bytes]:
    """A chunk's content a piece at a time, stopping once ``most`` bytes came out."""
    total = 0
    if chunk.compression == "zstd":
        reader = zstandard.ZstdDecompressor().stream_reader(chunk.data, read_across_frames=True)
        while total < most and (piece := reader.read(min(_PIECE, most - total))):
            total += len(piece)
            yield piece
        return
    decompressor = lz4.frame.LZ4FrameDecompressor()
    fed = 0
    while total < most and not decompressor.eof:
        if decompressor.needs_input:
            if fed >= len(chunk.data):
                return
            data = chunk.data[fed : fed + _PIECE]
            fed += len(data)
        else:
            data = b""
        piece = decompressor.decompress(data, max_length=min(_PIECE, most - total))
        total += len(piece)
        yield piece


def read_cut_chunk(fd: int, at: int, size: int) -> Chunk:
    """The chunk record at byte ``at`` of the file, which runs past its end (a cut).

    Its data is what the file holds of it.

    Raises:
        ChunkError: the fields do not make a chunk (or one of a compression evlog
            cannot read).

    """
    head = os.pread(fd, _HEADER.size + _CHUNK_FIELDS.size + 64, at)
    if len(head) < _HEADER.size + _CHUNK_FIELDS.size:
        raise ChunkError("the file ends in its header")
    start, end, declared, crc, length = _CHUNK_FIELDS.unpack_from(head, _HEADER.size)
    compression = head[_HEADER.size + _CHUNK_FIELDS.size :][:length]
    if len(compression) != length or compression not in {b"", b"zstd", b"lz4"}:
        raise ChunkError(f"unknown compression {compression[:16]!r}")
    data_start = at + _HEADER.size + _CHUNK_FIELDS.size + length + 8
    data = os.pread(fd, max(size - data_start, 0), data_start)
    return Chunk(
        compression=compression.decode(),
        data=data,
        message_end_time=end,
        message_start_time=start,
        uncompressed_crc=crc,
        uncompressed_size=declared,
    )


def schema_types(schema: Schema) -> Typesdict:
    """The parse trees of a ``ros1msg`` / ``ros2msg`` / ``ros2idl`` schema (none: other).

    Raises:
        TypesysError: its text does not parse.
        UnicodeDecodeError: its text is no UTF-8.

    """
    if not schema.data or schema.encoding not in {
        SchemaEncoding.ROS1,
        SchemaEncoding.ROS2,
        SchemaEncoding.ROS2IDL,
    }:
        return {}
    typename = ros2_typename(schema.name) if schema.name else ""
    idl = schema.encoding == SchemaEncoding.ROS2IDL
    return types_from_definition(schema.data.decode(), typename, idl=idl)


def _parses(schema: Schema) -> bool:
    try:
        schema_types(schema)
    except (TypesysError, UnicodeDecodeError, ValueError):
        return False
    return True


def summary_disagreement(
    summary: Summary, schemas: Mapping[int, Schema], channels: Mapping[int, Channel]
) -> str | None:
    """Where a summary's copies differ from the data section's ``schemas`` and ``channels``.

    The data section's copy is the one to read: the messages were written after it,
    and in a chunk it is guarded by the chunk's compression or CRC. Where it is the
    copy that is damaged (its definition does not parse, the summary's does), the
    summary's stands. A record of the data section missing from a summary that holds
    records of its kind counts too (a damaged id); None when every copy agrees.
    """
    for key, schema in sorted(schemas.items()):
        copy = summary.schemas.get(key)
        if copy is None and summary.schemas:
            return f"it holds no copy of the data section's schema {key}"
        if copy is not None and copy != schema and not (_parses(copy) and not _parses(schema)):
            return f"its copy of schema {key} ({schema.name!r}) differs from the data section's"
    for key, channel in sorted(channels.items()):
        copy_of_channel = summary.channels.get(key)
        if copy_of_channel is None and summary.channels:
            return f"it holds no copy of the data section's channel {key}"
        if copy_of_channel is not None and copy_of_channel != channel:
            return f"its copy of channel {key} ({channel.topic!r}) differs from the data section's"
    return None
