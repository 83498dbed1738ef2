"""ROS 2 bag folders and indexed ROS 1 bags, read through rosbags' AnyReader.

How: :class:`RosbagsSource`; docs/robustness.md#damaged-recordings.
"""

from __future__ import annotations

import struct
from collections import Counter
from typing import TYPE_CHECKING

import apsw
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag1 import Reader as Rosbag1Reader
from rosbags.rosbag1 import ReaderError as Rosbag1Error
from rosbags.rosbag2 import ReaderError as Rosbag2Error
from rosbags.typesys import TypesysError

from evlog.errors import RecordingError
from evlog.recording._common import describe_error
from evlog.recording.sources import RawMessage
from evlog.recording.sources._bag1_format import FileChangedError
from evlog.ros.typestore import types_from_definition

if TYPE_CHECKING:
    from collections.abc import Callable, Collection, Iterator
    from pathlib import Path

    from rosbags.interfaces.typing import Typesdict
    from rosbags.typesys.store import Typestore

    from evlog.recording.sources import RawSource

__all__ = ["RosbagsRefusedError", "RosbagsSource"]

# rosbags checks its own input with asserts and lets the errors of what it calls
# through, so a damaged bag can raise any of these: AnyReaderError and the readers'
# ReaderError for what rosbags recognises; apsw.Error for a damaged .db3 (SQLite);
# RuntimeError for a ROS 1 chunk whose lz4 data does not decompress, OSError and
# EOFError for bz2; AssertionError for its index checks (a chunk's records that
# disagree with the index); KeyError, IndexError, ValueError and struct.error for
# fields and offsets that point nowhere. This adapter is the one place that catches
# them all: what leaves it is a RecordingError or a note in `damage`.
_ROSBAGS_ERRORS = (
    AnyReaderError,
    Rosbag1Error,
    Rosbag2Error,
    TypesysError,
    OSError,
    EOFError,
    struct.error,
    apsw.Error,
    KeyError,
    ValueError,
    IndexError,
    RuntimeError,
    AssertionError,
)


class RosbagsRefusedError(RecordingError):
    """rosbags cannot open the file; ``reason`` says why, in rosbags' words."""

    def __init__(self, path: Path, kind: str, reason: str) -> None:
        super().__init__(f"{path}: not a readable {kind}: {reason}")
        self.reason = reason


def _reason(err: BaseException) -> str:
    """Why rosbags refused: its message, or the kind of check that failed.

    A bare assert in rosbags' index reader (its records disagree with the index)
    says nothing itself; a definition that does not parse is said in one line.
    """
    if isinstance(err, TypesysError) or str(err).startswith("Could not parse"):
        # rosbags (its AnyReaderError, or the TypesysError it wraps) quotes the whole
        # definition, over many lines
        return "a message definition of its connection records does not parse"
    return str(err) or f"rosbags' index check failed: {type(err).__name__}"


class RosbagsSource:
    """A ROS 2 bag folder (or its lone storage file) or an indexed ROS 1 bag.

    It is one :class:`~evlog.recording.sources.RawSource`, beside
    :class:`~evlog.recording.sources.mcap.McapSource` and
    :class:`~evlog.recording.sources.bag1.Bag1Salvage`: rosbags reads the storage
    (SQLite, MCAP, a ROS 1 bag through its index) and hands over raw messages, which
    :mod:`evlog.recording.reader` decodes like every other format's.

    rosbags cannot step over damage met while it reads. What it read before the damage
    is kept; a ROS 1 bag is then read on by the salvage, from the records after the
    damage (``read_on``); other formats end there. Either way :attr:`RosbagsSource.damage`
    says so.

    ``kind`` names the format in messages (``"ROS 1 bag"``); ``read_on``, for a ROS 1
    bag, opens the source that reads on past damage rosbags cannot step over.

    Raises:
        RosbagsRefusedError: rosbags cannot open the file.

    """

    def __init__(
        self,
        path: Path,
        kind: str,
        typestore: Typestore,
        *,
        ros1: bool,
        read_on: Callable[[], RawSource] | None = None,
    ) -> None:
        self.path = path
        self.ros1 = ros1
        """Whether messages are ROS 1 serialized (else CDR)."""
        self._notes: dict[str, None] = {}
        self._read_on = read_on
        self._rest: RawSource | None = None
        self._files = _files_as_opened(path)
        self._reader = AnyReader([path], default_typestore=typestore)
        try:
            self._reader.open()
        except _ROSBAGS_ERRORS as err:
            raise RosbagsRefusedError(path, kind, _reason(err)) from err
        if ros1 and (disagreement := self._index_disagreement()):
            self._reader.close()
            raise RosbagsRefusedError(path, kind, disagreement)

    def _index_disagreement(self) -> str | None:
        """How a ROS 1 bag's index disagrees with itself, or None.

        A ROS 1 bag's index lists each chunk's messages (the index records after it)
        and counts them (its chunk infos, at the end). rosbags reads the messages the
        lists give: a damaged list would silently lose messages that the bag still
        holds, so such a bag is read from the start instead.
        """
        for bag in self._reader.readers:
            if not isinstance(bag, Rosbag1Reader):
                continue
            # a damaged copy of a connection record in the index (its conn id): the
            # chunk infos count messages of a connection that the index lost
            defined = {connection.id for connection in bag.connections}
            for chunk in bag.chunk_infos:
                if lost := sorted(set(chunk.connection_counts) - defined):
                    return (
                        f"its chunk infos count messages of connection {lost[0]}, which its "
                        "connection records do not define"
                    )
        listed = Counter[str]()
        for connection in self._reader.connections:
            listed[connection.topic] += connection.msgcount
        for topic, info in self._reader.topics.items():
            if listed[topic] != info.msgcount:
                return (
                    f"its index lists {listed[topic]} messages on {topic!r}, "
                    f"its chunk infos count {info.msgcount}"
                )
        return None

    @property
    def damage(self) -> str | None:
        """What was read around, or None."""
        notes = list(self._notes)
        if self._rest is not None and self._rest.damage:
            notes.append(self._rest.damage)
        return "; ".join(notes) if notes else None

    def close(self) -> None:
        """Close the file."""
        if self._reader.stack is not None:
            self._reader.close()
        if self._rest is not None:
            self._rest.close()

    def topics(self) -> dict[str, tuple[str, int, bool]]:
        """Topic -> ``(typename, message count, embeds a definition)``."""
        topics: dict[str, tuple[str, int, bool]] = {}
        for connection in sorted(self._reader.connections, key=lambda c: c.topic):
            _, count, had = topics.get(connection.topic, ("", 0, False))
            embedded = connection.msgdef.format != MessageDefinitionFormat.NONE and bool(
                connection.msgdef.data.strip()
            )
            topics[connection.topic] = (
                connection.msgtype,
                count + connection.msgcount,
                embedded or had,
            )
        return topics

    def definitions(self) -> Typesdict:
        """The parse trees of every definition the file embeds."""
        types: Typesdict = {}
        for connection in self._reader.connections:
            fmt = connection.msgdef.format
            if fmt in {MessageDefinitionFormat.MSG, MessageDefinitionFormat.IDL}:
                idl = fmt == MessageDefinitionFormat.IDL
                types.update(
                    types_from_definition(connection.msgdef.data, connection.msgtype, idl=idl)
                )
        return types

    def messages(self, topics: Collection[str]) -> Iterator[RawMessage]:
        """The raw messages of ``topics``, in log-time order.

        Past damage that rosbags cannot step over, a ROS 1 bag is read on by the
        salvage (in file order), from the messages rosbags had not given yet.
        """
        connections = [c for c in self._reader.connections if c.topic in topics]
        if not connections:
            return
        read = 0
        last = -1
        at_last: Counter[str] = Counter()
        """Messages given at the log time ``last``, per topic."""
        try:
            for connection, log_time, raw in self._reader.messages(connections=connections):
                read += 1
                if log_time != last:
                    last, at_last = log_time, Counter()
                at_last[connection.topic] += 1
                yield RawMessage(connection.topic, connection.msgtype, log_time, raw)
        except _ROSBAGS_ERRORS as err:
            self._check_unchanged()
            what = f"damaged after {read} messages ({describe_error(err)})"
            rest = self._open_rest()
            if rest is None:
                self._notes[f"{what}: the rest is unreadable"] = None
                return
            self._notes[f"{what}: read on from the records after the damage"] = None
            yield from _after(rest.messages(topics), last, at_last)

    def _check_unchanged(self) -> None:
        """Raise if a file of the recording was cut or rewritten since it was opened.

        What rosbags meets then is no damage of the recording (it reads a bag through
        its index, and finds the records the index points to missing).

        Raises:
            FileChangedError: a file's size or modification time changed.

        """
        for file, (size, mtime) in self._files.items():
            try:
                now = file.stat()
            except OSError:
                raise FileChangedError(file, size, 0) from None
            if (now.st_size, now.st_mtime_ns) != (size, mtime):
                raise FileChangedError(file, size, now.st_size)

    def _open_rest(self) -> RawSource | None:
        """The source that reads on past the damage (opened once), or None."""
        if self._rest is None and self._read_on is not None:
            try:
                self._rest = self._read_on()
            except (RecordingError, OSError):
                self._read_on = None
        return self._rest


def _files_as_opened(path: Path) -> dict[Path, tuple[int, int]]:
    """Size and modification time (ns) of the recording's file, or its folder's files."""
    files = sorted(p for p in path.iterdir() if p.is_file()) if path.is_dir() else [path]
    return {file: (file.stat().st_size, file.stat().st_mtime_ns) for file in files}


def _after(
    messages: Iterator[RawMessage],
    last: int,
    at_last: Counter[str],
) -> Iterator[RawMessage]:
    """The ``messages`` that rosbags has not given yet.

    rosbags reads in log-time order: it gave every message before the log time
    ``last``, and ``at_last`` (per topic) of those at ``last``.
    """
    for message in messages:
        if message.log_time_ns < last:
            continue
        if message.log_time_ns == last and at_last[message.topic] > 0:
            at_last[message.topic] -= 1
            continue
        yield message
