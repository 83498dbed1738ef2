"""The records of a ROS 1 bag (format 2.0), parsed from its bytes, damage or not.

rosbags reads a bag only through its index and keeps its record parser internal, so
:mod:`~evlog.recording.sources.bag1` reads an unindexed bag with these parsers:
bounds-checked, None where the bytes are no record. Layout: wiki.ros.org/Bags/Format/2.0.
"""

from __future__ import annotations

import bz2
import os
import struct
from enum import IntEnum
from typing import NamedTuple

import lz4.frame

from evlog.errors import RecordingError
from evlog.recording._common import describe_error

__all__ = [
    "BAG_MAGIC",
    "TIME",
    "U32",
    "Buffer",
    "FileBytes",
    "Op",
    "Record",
    "decompress",
    "header_fields",
    "parse_record",
    "resync",
]


class Op(IntEnum):
    """The record kinds (``op``) of the bag format 2.0."""

    MESSAGE = 2
    BAG_HEADER = 3
    INDEX = 4
    CHUNK = 5
    CHUNK_INFO = 6
    CONNECTION = 7


_FIELDS: dict[int, dict[bytes, int]] = {
    Op.MESSAGE: {b"conn": 4, b"time": 8},
    Op.BAG_HEADER: {b"index_pos": 8, b"conn_count": 4, b"chunk_count": 4},
    Op.INDEX: {b"ver": 4, b"conn": 4, b"count": 4},
    Op.CHUNK: {b"compression": 0, b"size": 4},
    Op.CHUNK_INFO: {b"ver": 4, b"chunk_pos": 8, b"start_time": 8, b"end_time": 8, b"count": 4},
    Op.CONNECTION: {b"conn": 4, b"topic": 0},
}
"""The fields the format requires of each record kind, with their size (0: a string)."""

_USED: dict[int, tuple[bytes, ...]] = {
    Op.MESSAGE: (b"conn", b"time"),
    Op.CHUNK: (b"compression",),
    Op.CONNECTION: (b"conn", b"topic"),
}
"""The fields evlog reads: an intact record needs only these."""

_OP_FIELD = b"\x04\x00\x00\x00op="
"""How every record header's ``op`` field starts: its length (4) and ``op=``."""

_MAX_HEADER = 4096
"""The longest header :func:`resync` considers (real ones are < 300 bytes: the longest
is a connection record's, with its topic name)."""

_COMPRESSIONS = (b"none", b"bz2", b"lz4")
_PIECE = 1 << 16
_WINDOW = 1 << 20
"""Bytes of the file :class:`FileBytes` reads at a time."""
"""Compressed bytes fed to a decompressor at a time, so that a break keeps what came
before it."""

U32 = struct.Struct("<I")
TIME = struct.Struct("<II")
BAG_MAGIC = b"#ROSBAG V2.0\n"


class FileBytes:
    """A file's bytes, read on demand (``pread``) and never mapped into memory.

    A mapped file that is cut or rewritten while it is read kills the process with
    SIGBUS where a page is gone, and no handler can recover from that inside numpy or
    struct; a read instead comes back short, and that is said. Reads go through a
    window of :data:`_WINDOW` bytes, so that parsing record after record costs a
    slice of memory, not a system call.
    """

    def __init__(self, path: os.PathLike[str], fd: int, size: int) -> None:
        self.path = path
        self._fd = fd
        self._size = size
        self._start = 0
        self._window = b""

    def __len__(self) -> int:
        return self._size

    def __getitem__(self, key: slice) -> bytes:
        start, stop, _ = key.indices(self._size)
        if stop <= start:
            return b""
        if self._start <= start and stop <= self._start + len(self._window):
            return self._window[start - self._start : stop - self._start]
        if stop - start > _WINDOW:
            return self._read(start, stop - start)
        self._start, self._window = start, self._read(start, min(_WINDOW, self._size - start))
        return self._window[: stop - start]

    def _read(self, start: int, length: int) -> bytes:
        data = os.pread(self._fd, length, start)
        if len(data) < length:
            now = os.fstat(self._fd).st_size
            raise FileChangedError(self.path, self._size, now)
        return data

    def find(self, sub: bytes, start: int, end: int) -> int:
        """Where ``sub`` first occurs in ``[start, end)``, or -1 (like ``bytes.find``)."""
        at = start
        while at < end:
            stop = min(end, at + _WINDOW)
            found = self._read(at, stop - at).find(sub)
            if found != -1 and at + found + len(sub) <= end:
                return at + found
            if stop == end:
                return -1
            at = stop - len(sub) + 1
        return -1


class FileChangedError(RecordingError):
    """The file changed (was cut or rewritten) while it was read."""

    def __init__(self, path: os.PathLike[str], size: int, now: int) -> None:
        super().__init__(
            f"{path}: the file changed while it was read (it had {size} bytes, it has "
            f"{now}): read it again once it is written"
        )


Buffer = bytes | FileBytes


class Record(NamedTuple):
    """A record whose header parsed whole; its data may run past what is there."""

    op: int
    fields: dict[bytes, bytes]
    header: int
    """Where the record starts (its ``header_len``)."""
    data: int
    """Where its data starts."""
    size: int
    """Its ``data_len``."""

    @property
    def end(self) -> int:
        """Where its data ends."""
        return self.data + self.size


def header_fields(data: bytes) -> dict[bytes, bytes] | None:
    """The ``name=value`` fields filling ``data`` exactly, or None."""
    fields: dict[bytes, bytes] = {}
    at = 0
    stop = len(data)
    while at < stop:
        if stop - at < 4:
            return None
        (length,) = U32.unpack_from(data, at)
        at += 4
        if length > stop - at:
            return None
        name, sep, value = data[at : at + length].partition(b"=")
        if not sep:
            return None
        fields[name] = value
        at += length
    return fields


def parse_record(buf: Buffer, at: int, end: int, *, strict: bool = False) -> Record | None:
    """The record at ``at`` when its header parses whole before ``end``, else None.

    ``strict`` (resynchronising): the header must be no longer than :data:`_MAX_HEADER`
    and pass :func:`_plausible`.
    """
    if end - at < 8:
        return None
    (length,) = U32.unpack(buf[at : at + 4])
    stop = at + 4 + length
    if length <= len(_OP_FIELD) or stop + 4 > end or (strict and length > _MAX_HEADER):
        return None
    head = buf[at + 4 : stop + 4]  # the fields and the data length: one read
    fields = header_fields(head[:length])
    op = fields.get(b"op", b"") if fields is not None else b""
    if fields is None or len(op) != 1 or not _plausible(op[0], fields, strict=strict):
        return None
    (size,) = U32.unpack_from(head, length)
    return Record(op[0], fields, at, stop + 4, size)


def _plausible(op: int, fields: dict[bytes, bytes], *, strict: bool) -> bool:
    """Whether ``fields`` make a record of kind ``op``.

    Always: the fields evlog reads, with their sizes. ``strict``: every field the
    format requires; a message's time with nanoseconds below 1e9; a known compression.
    """
    if op not in _FIELDS:
        return False
    required = _FIELDS[op] if strict else {name: _FIELDS[op][name] for name in _USED.get(op, ())}
    if any(
        name not in fields or (size and len(fields[name]) != size)
        for name, size in required.items()
    ):
        return False
    if strict and op == Op.MESSAGE:
        return int.from_bytes(fields[b"time"][4:], "little") < 10**9
    if strict and op == Op.CHUNK:
        return fields[b"compression"] in _COMPRESSIONS
    return True


def resync(buf: Buffer, start: int, end: int, *, cut: bool = False) -> int | None:
    """Where the first record at or after ``start`` that parses whole starts, or None.

    Every header holds an ``op`` field: each one found is tried as part of a header
    starting up to :data:`_MAX_HEADER` bytes before it. The record's data must fit
    before ``end``, except (``cut``) a chunk's that runs past the end of the file.
    """
    found = buf.find(_OP_FIELD, start + 4, end)
    while found != -1:
        for at in range(max(start, found - 4 - _MAX_HEADER), found - 3):
            record = parse_record(buf, at, end, strict=True)
            if (
                record is not None
                and found + len(_OP_FIELD) < record.data - 4
                and (record.end <= end or (cut and record.op == Op.CHUNK))
            ):
                return at
        found = buf.find(_OP_FIELD, found + 1, end)
    return None


def decompress(compression: bytes, data: bytes) -> tuple[bytes, bool, str | None]:
    """A chunk's content from its compressed ``data``.

    Returns the content, or what decompresses before a break; whether the compressed
    stream ended; and what broke it (None when nothing did).
    """
    if compression == b"none":
        return data, True, None
    decompressor: bz2.BZ2Decompressor | lz4.frame.LZ4FrameDecompressor
    if compression == b"bz2":
        decompressor = bz2.BZ2Decompressor()
    elif compression == b"lz4":
        decompressor = lz4.frame.LZ4FrameDecompressor()
    else:
        return b"", False, f"unknown compression {compression.decode(errors='replace')!r}"
    # A damaged stream must not make the decompressor allocate without bound, but
    # grids and depth images compress a thousandfold: allow that, up to 1 GiB.
    limit = max(1024 * len(data), 1 << 30)
    pieces: list[bytes] = []
    total = 0
    try:
        for at in range(0, len(data), _PIECE):
            piece = decompressor.decompress(data[at : at + _PIECE])
            pieces.append(piece)
            total += len(piece)
            if total > limit:
                return b"".join(pieces), False, f"it decompresses to more than {limit} bytes"
            if decompressor.eof:
                break
    except (OSError, ValueError, EOFError, RuntimeError) as err:
        # bz2 raises OSError or ValueError on damaged data, lz4 RuntimeError
        return b"".join(pieces), False, describe_error(err)
    return b"".join(pieces), decompressor.eof, None
