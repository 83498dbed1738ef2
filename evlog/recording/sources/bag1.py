"""ROS 1 bags read record by record from the start, reading around damage.

How: :class:`Bag1Salvage`; docs/robustness.md#damaged-recordings.
"""

from __future__ import annotations

import os
import re
from typing import TYPE_CHECKING, NamedTuple

from rosbags.typesys import TypesysError

from evlog.errors import RecordingError
from evlog.recording._common import ros2_typename
from evlog.recording.sources import RawMessage
from evlog.recording.sources._bag1_format import (
    BAG_MAGIC,
    TIME,
    U32,
    Buffer,
    FileBytes,
    FileChangedError,
    Op,
    Record,
    decompress,
    header_fields,
    parse_record,
    resync,
)
from evlog.ros.typestore import types_from_definition

if TYPE_CHECKING:
    from collections.abc import Collection, Iterator
    from pathlib import Path

    from rosbags.interfaces.typing import Typesdict

__all__ = ["Bag1Salvage", "check_bag_version"]

_OLD_MAGIC = re.compile(rb"#ROSRECORD V(\d+)\.(\d+)")


def check_bag_version(path: Path) -> None:
    """Refuse a ROS 1 bag of a format before 2.0, by name, and a file that is no bag.

    ``#ROSRECORD V1.2`` names the format; anything but ``#ROSBAG V2.0`` is no bag.

    Raises:
        RecordingError: the file is a bag of format 1.x, or no bag.

    """
    with path.open("rb") as stream:
        head = stream.read(32)
    old = _OLD_MAGIC.match(head)
    if old:
        version = f"{int(old[1])}.{int(old[2])}"
        raise RecordingError(f"{path}: ROS 1 bag format {version} is not supported (only 2.0)")
    if head and not head.startswith(BAG_MAGIC):
        # rosbags would decode the magic as text and say so in its codec's words
        raise RecordingError(
            f"{path}: not a ROS 1 bag: it starts with {head[: len(BAG_MAGIC)]!r}, a ROS 1 bag "
            f"(format 2.0) with {BAG_MAGIC!r}"
        )


class _Connection(NamedTuple):
    topic: str
    typename: str
    definition: str


def _topic_name(name: str) -> str:
    """A topic name as rosbags' reader gives it: no empty parts (``//``, a final ``/``)."""
    return ("/" if name.startswith("/") else "") + "/".join(
        part for part in name.split("/") if part
    )


class Bag1Salvage:
    """A ROS 1 bag read from the start, without its index.

    A ROS 1 bag keeps its index (connections and chunk infos) at its end, written when
    the recording is closed: a robot that lost power leaves a bag whose index is
    missing or points past the end of the file, and rosbags (rightly) refuses it; a bad
    disk block in a chunk stops rosbags where it meets it. :class:`Bag1Salvage` reads
    such a bag itself, like ``rosbag reindex`` would: every record in file order,
    chunks decompressed (bz2, lz4 or none) and their connection and message records
    read in turn. It offers the same interface as
    :class:`~evlog.recording.sources.mcap.McapSource`.

    Damage is read around, and noted in :attr:`Bag1Salvage.damage` with its place and
    size:

    - bytes that are no record (in the file, or in a chunk's content) are skipped up to
      the next record header that parses whole
      (:func:`~evlog.recording.sources._bag1_format.resync`): its fields fit its
      length exactly, its ``op`` is a record kind with the fields the format requires
      (a message's ``conn`` and ``time``, a chunk's ``compression`` and ``size``...),
      and its data fits where it is;
    - a chunk whose compressed data breaks gives the records that decompress before
      the break; the chunk a truncated bag ends in gives the records it still holds;
    - messages of a connection whose record was lost are counted, not decoded.

    The format's records are parsed by :mod:`evlog.recording.sources._bag1_format`.

    ``why``: why the index is not used (noted in :attr:`damage`), or None when the
    salvage reads on past damage that rosbags met while reading through the index.

    Raises:
        RecordingError: not one connection record can be read.
        OSError: the file cannot be read.

    """

    ros1 = True

    def __init__(self, path: Path, why: str | None) -> None:
        self.path = path
        self._notes: dict[str, None] = {}
        if why is not None:
            self._notes[f"no usable index ({why}), read from the start"] = None
        self._skipped: dict[tuple[int, int], tuple[int, str, bool]] = {}
        """``(compressed chunk or -1, offset)`` -> ``(bytes, where, to the end)`` of each
        damaged region skipped."""
        self._copies: dict[int, list[_Connection]] = {}
        """Every copy of each connection record read (a bag 2.0 holds each twice: in
        its chunks, and in the index at its end), in file order."""
        self._connections: dict[int, _Connection] = {}
        self._types: dict[int, Typesdict | TypesysError] = {}
        self._counts: dict[int, int] = {}
        self._file = path.open("rb")
        self._stat = os.fstat(self._file.fileno())
        self._size = self._stat.st_size
        self._buf: Buffer = FileBytes(path, self._file.fileno(), self._size)
        for conn, _, _ in self._messages():
            self._counts[conn] = self._counts.get(conn, 0) + 1
        self._check_unchanged()
        for conn, copies in self._copies.items():
            self._connections[conn], self._types[conn] = self._whole_copy(conn, copies)
        lost = sum(n for conn, n in self._counts.items() if conn not in self._connections)
        if lost:
            self._notes[f"{lost} messages of connections whose record was lost"] = None
        if not self._connections:
            self.close()
            raise RecordingError(f"{path}: not a readable ROS 1 bag: {self.damage}")

    @property
    def damage(self) -> str | None:
        """What was read around, one note per kind of damage, or None."""
        notes = list(self._notes)
        if self._skipped:
            notes.append(self._skipped_note())
        return "; ".join(notes) if notes else None

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def topics(self) -> dict[str, tuple[str, int, bool]]:
        """Topic -> ``(typename, message count, embeds a definition)``."""
        topics: dict[str, tuple[str, int, bool]] = {}
        for conn, connection in self._connections.items():
            _, count, had = topics.get(connection.topic, ("", 0, False))
            topics[connection.topic] = (
                connection.typename,
                count + self._counts.get(conn, 0),
                had or bool(connection.definition.strip()),
            )
        return topics

    def definitions(self) -> Typesdict:
        """The parse trees of the definitions the connection records carry.

        Raises:
            TypesysError: no copy of a connection record holds a definition that parses.

        """
        types: Typesdict = {}
        for conn_types in self._types.values():
            if isinstance(conn_types, TypesysError):
                raise conn_types
            types.update(conn_types)
        return types

    def _whole_copy(
        self, conn: int, copies: list[_Connection]
    ) -> tuple[_Connection, Typesdict | TypesysError]:
        """The first copy of a connection record whose definition parses, and its types.

        A copy whose definition does not parse (damaged) gives way to another, noted;
        when none parses, the first copy and its error (:meth:`definitions` raises it).
        """
        parsed: dict[str, Typesdict | TypesysError] = {}
        for copy in copies:
            if copy.definition not in parsed:
                try:
                    parsed[copy.definition] = types_from_definition(copy.definition, copy.typename)
                except TypesysError as err:
                    parsed[copy.definition] = err
        broken = [c for c in copies if isinstance(parsed[c.definition], TypesysError)]
        whole = [c for c in copies if c not in broken]
        if not whole:
            return copies[0], parsed[copies[0].definition]
        if broken:
            self._notes[
                f"connection {conn} ({whole[0].topic!r}): {len(broken)} of its {len(copies)} "
                "copies hold a definition that does not parse (damaged), the one that "
                "parses is read"
            ] = None
        return whole[0], parsed[whole[0].definition]

    def messages(self, topics: Collection[str]) -> Iterator[RawMessage]:
        """The raw messages of ``topics``, in file order."""
        wanted = set(topics)
        for conn, log_time, data in self._messages():
            connection = self._connections.get(conn)
            if connection is not None and connection.topic in wanted:
                yield RawMessage(connection.topic, connection.typename, log_time, data)
        self._check_unchanged()

    def _check_unchanged(self) -> None:
        """Raise if the file was rewritten since it was opened (its size or time differ).

        Raises:
            FileChangedError: it was.

        """
        now = os.fstat(self._file.fileno())
        if (now.st_size, now.st_mtime_ns) != (self._stat.st_size, self._stat.st_mtime_ns):
            raise FileChangedError(self.path, self._stat.st_size, now.st_size)

    def _messages(self) -> Iterator[tuple[int, int, bytes]]:
        """``(connection id, log time, data)`` of every message record, from the start.

        Connections are learnt on the way.
        """
        if self._buf[: len(BAG_MAGIC)] != BAG_MAGIC:
            self._notes["not a ROS 1 bag of format 2.0"] = None
            return
        for buf, record in self._records(self._buf, len(BAG_MAGIC), self._size, None):
            if record.op == Op.CONNECTION:
                self._connection(buf, record)
            elif record.op == Op.MESSAGE:
                sec, nsec = TIME.unpack(record.fields[b"time"])
                conn = U32.unpack(record.fields[b"conn"])[0]
                yield conn, sec * 10**9 + nsec, buf[record.data : record.end]

    def _records(
        self,
        buf: Buffer,
        start: int,
        end: int,
        chunk: Record | None,
        *,
        whole: bool = True,
        depth: int = 0,
    ) -> Iterator[tuple[Buffer, Record]]:
        """The records that parse whole in ``buf[start:end]``, chunks opened, in order.

        ``chunk``: the chunk whose content ``buf[start:end]`` is, or None for the file
        itself; ``whole``: False when that is only what there is of a chunk's content
        (cut or broken), so that a record cut at its end is no damage to report. Bytes
        that are no record are skipped (noted) up to the next whole record.
        """
        # chunks are opened in the file, and in the file's bytes that an uncompressed
        # chunk holds (a damaged length may make it hold the next chunk): not deeper
        opens = buf is self._buf and depth < 2
        # a chunk may run past the end of the file (a truncated bag), nothing else
        cut = buf is self._buf and end == self._size
        at = start
        while at < end:
            record = parse_record(buf, at, end)
            chunked = record is not None and record.op == Op.CHUNK and opens
            if record is not None and (record.end <= end or (chunked and cut)):
                if chunked:
                    yield from self._chunk(record, depth)
                else:
                    yield buf, record
                at = record.end
                continue
            after = resync(buf, at + 1, end, cut=cut)
            if after is not None:
                self._skip(at, after - at, chunk, to_end=False)
                at = after
                continue
            if not whole:
                return  # the chunk's own note says why its content ends here
            if cut and record is not None:
                self._notes[f"truncated in the record at byte {at}"] = None
            elif chunk is None:
                self._notes[
                    f"the file ends in {end - at} bytes from byte {at} that are no whole "
                    "record (cut or damaged)"
                ] = None
            else:
                self._skip(at, end - at, chunk, to_end=True)
            return

    def _skip(self, at: int, length: int, chunk: Record | None, *, to_end: bool) -> None:
        """Note ``length`` damaged bytes skipped at ``at``.

        ``at`` is a byte of the file, or (``chunk``, compressed) of a chunk's content.
        """
        compressed = chunk is not None and chunk.fields[b"compression"] != b"none"
        where = f"{'from' if to_end else 'at'} byte {at}"
        if chunk is not None and compressed:
            compression = chunk.fields[b"compression"].decode(errors="replace")
            where += f" of the {compression} content of the chunk at byte {chunk.header}"
            where += " to its end" if to_end else ""
        elif chunk is not None and to_end:
            where += f" to the end of the chunk at byte {chunk.header}"
        key = (chunk.header if chunk is not None and compressed else -1, at)
        self._skipped[key] = (length, where, to_end)

    def _skipped_note(self) -> str:
        """The damaged regions skipped, in one note: how many bytes, and where."""
        regions = [region for _, region in sorted(self._skipped.items())]
        total = sum(length for length, _, _ in regions)
        read_on = not all(to_end for _, _, to_end in regions)
        tail = ", read on from the next whole record" if read_on else ""
        if len(regions) == 1:
            return f"skipped {total} damaged bytes {regions[0][1]}{tail}"
        places = [f"{length} {where}" for length, where, _ in regions[:5]]
        if len(regions) > 5:
            places.append(f"{len(regions) - 5} more places")
        return f"skipped {total} damaged bytes ({', '.join(places)}){tail}"

    def _chunk(self, record: Record, depth: int) -> Iterator[tuple[Buffer, Record]]:
        """The records of a chunk: all, or (noted) those before its damage."""
        position = record.header
        compression = record.fields[b"compression"]
        cut = record.end > self._size
        end = min(record.end, self._size)
        broken: str | None = None
        if compression == b"none":
            # the content is the file's own bytes: read, and report, them in place
            ended = True
            records = self._records(
                self._buf, record.data, end, record, whole=not cut, depth=depth + 1
            )
        else:
            plain, ended, broken = decompress(compression, self._buf[record.data : end])
            whole = ended and broken is None and not cut
            records = self._records(plain, 0, len(plain), record, whole=whole, depth=depth + 1)
        count = 0
        for item in records:
            count += 1
            yield item
        if broken is not None:
            kept = f", its first {count} records kept" if count else ", skipped"
            self._notes[f"chunk at byte {position} damaged ({broken}){kept}"] = None
        elif cut:
            self._notes[f"truncated in the chunk at byte {position}"] = None
        elif not ended:
            self._notes[f"chunk at byte {position} damaged (its compressed data ends early)"] = None

    def _connection(self, buf: Buffer, record: Record) -> None:
        """Learn a connection record's topic, type and definition (noted if damaged)."""
        data = header_fields(buf[record.data : record.end]) or {}
        try:
            connection = _Connection(
                _topic_name(record.fields[b"topic"].decode()),
                ros2_typename(data[b"type"].decode()),
                data.get(b"message_definition", b"").decode(),
            )
        except (KeyError, UnicodeDecodeError):  # a missing field, or one that is no UTF-8
            self._notes["connection records that do not parse were skipped"] = None
            return
        copies = self._copies.setdefault(U32.unpack(record.fields[b"conn"])[0], [])
        if connection not in copies:  # a copy in every chunk: once
            copies.append(connection)
