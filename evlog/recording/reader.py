"""Open any supported recording and stream its decoded messages in log order.

The formats: docs/recordings.md#what-evlog-reads; damage: docs/robustness.md#damaged-recordings.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple, Self

from rosbags.serde import SerdeError
from rosbags.typesys import TypesysError

from evlog.errors import RecordingError
from evlog.recording.sources.bag1 import Bag1Salvage, check_bag_version
from evlog.recording.sources.mcap import McapSource, mcap_profile
from evlog.ros.message_types import RosMessage
from evlog.ros.typestore import ros1_typestore, ros2_typestore, typestore_for

if TYPE_CHECKING:
    from collections import Counter
    from collections.abc import Collection, Iterator
    from types import TracebackType

    from rosbags.typesys.store import Typestore

    from evlog.recording.sources import RawMessage, RawSource

__all__ = [
    "RecordedMessage",
    "Recording",
    "RecordingFormat",
    "TopicInfo",
    "open_recording",
]


class RecordingFormat(enum.Enum):
    """The container of a recording."""

    MCAP_ROS2 = "MCAP (ros2 profile, CDR)"
    MCAP_ROS1 = "MCAP (ros1 profile)"
    ROS2_BAG = "ROS 2 bag folder"
    ROS1_BAG = "ROS 1 bag"


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """One topic of a recording, as its index or summary describes it."""

    name: str
    typename: str
    """Full ROS type name, ``pkg/msg/Name``, for ROS 1 files too."""
    count: int
    """Messages on the topic (0 when the file has no index to say)."""
    embedded_definition: bool
    """Whether the file carries the type's definition."""
    decodable: bool
    """Whether a definition is known (the file's or evlog's), so messages decode."""


class RecordedMessage(NamedTuple):
    """One decoded message."""

    topic: str
    typename: str
    log_time_ns: int
    message: RosMessage
    """A rosbags message object (fields as in the .msg definition)."""


# What rosbags' deserializers raise on bytes that do not fit the type: SerdeError
# where it checks, and otherwise what the bytes provoke in its generated code (a
# length that runs past the buffer, a string that is no UTF-8, an enum value that
# does not exist).
_DECODE_ERRORS = (SerdeError, ValueError, IndexError, KeyError, AssertionError, struct.error)


class Recording:
    """An open recording: its topics, and its messages on demand.

    Use as a context manager, or call :meth:`close`. Not thread-safe.
    """

    def __init__(
        self,
        path: Path,
        fmt: RecordingFormat,
        topics: dict[str, TopicInfo],
        typestore: Typestore,
        source: RawSource,
    ) -> None:
        self.path = path
        self.format = fmt
        self.topics = topics
        """Topic name -> :class:`TopicInfo`, sorted by name."""
        self._typestore = typestore
        self._source = source
        self._ros1 = source.ros1
        self._damage: list[str] = []

    @property
    def damage(self) -> str | None:
        """What is wrong with a damaged file that is still read, up to or around the damage.

        Known once the damaged part has been read; None for an intact file.
        """
        notes = [self._source.damage] if self._source.damage else []
        notes += self._damage
        return "; ".join(notes) if notes else None

    def note_damage(self, note: str) -> None:
        """Add what is wrong with the file to :attr:`damage` (once)."""
        if note not in self._damage:
            self._damage.append(note)

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Close the underlying files."""
        self._source.close()

    def topics_of_type(self, *typenames: str) -> list[str]:
        """The topics whose type is one of ``typenames``, sorted."""
        return [name for name, info in self.topics.items() if info.typename in typenames]

    def _check_topics(self, topics: Collection[str], *, decoding: bool = True) -> None:
        for topic in topics:
            info = self.topics.get(topic)
            if info is None:
                known = ", ".join(self.topics) or "none"
                raise RecordingError(
                    f"{self.path}: no topic {topic!r} in the recording (topics: {known})"
                )
            if decoding and not info.decodable:
                raise RecordingError(
                    f"{self.path}: topic {topic!r} has type {info.typename!r}, which the file "
                    "does not define and evlog does not know: add its .msg under schemas/"
                )

    def _decode(self, topic: str, typename: str, raw: bytes | memoryview) -> RosMessage:
        try:
            if self._ros1:
                return self._typestore.deserialize_ros1(raw, typename)
            return self._typestore.deserialize_cdr(raw, typename)
        except _DECODE_ERRORS as err:
            raise RecordingError(
                f"{self.path}: topic {topic!r}: a message does not decode as {typename!r}: {err}"
            ) from err

    def raw_messages(self, topics: Collection[str] | None = None) -> Iterator[RawMessage]:
        """The messages of ``topics`` (all when None) in log order, undecoded."""
        wanted = list(self.topics) if topics is None else list(topics)
        self._check_topics(wanted, decoding=False)
        yield from self._source.messages(set(wanted))

    def messages(
        self,
        topics: Collection[str] | None = None,
        *,
        undecodable: Counter[str] | None = None,
    ) -> Iterator[RecordedMessage]:
        """The messages of ``topics`` (all when None), decoded, in log-time order.

        ``undecodable``: when given, a message that does not decode is counted there
        (topic -> messages) and skipped; else it is an error. A damaged file skips the
        damage (MCAP, ROS 1 bags) or ends there (ROS 2 bag folders), and
        :attr:`damage` says so.

        Raises:
            RecordingError: a topic is missing or has no known definition; a message
                does not decode (without ``undecodable``).

        """
        self._check_topics(list(self.topics) if topics is None else topics)
        for topic, typename, log_time, raw in self.raw_messages(topics):
            try:
                message = self._decode(topic, typename, raw)
            except RecordingError:
                if undecodable is None:
                    raise
                undecodable[topic] += 1
                continue
            yield RecordedMessage(topic, typename, log_time, message)

    def first_message(self, topic: str) -> RecordedMessage | None:
        """The first message of ``topic``, or None when it has none."""
        return next(iter(self.messages([topic])), None)


# The bag readers import rosbags' (its storage plugins, found through importlib.metadata,
# ruamel.yaml, sqlite3) when a bag is opened: on an MCAP file they were half of the
# start-up of evlog info.


def _open_rosbags(path: Path, fmt: RecordingFormat) -> Recording:
    """A ROS 2 bag folder (or its lone ``.db3``) through rosbags.

    Raises:
        RosbagsRefusedError: rosbags cannot open it.

    """
    from evlog.recording.sources.rosbags import RosbagsSource  # noqa: PLC0415 (a bag)

    source = RosbagsSource(path, fmt.value, ros2_typestore(), ros1=False)
    return _open_source(path, source, fmt)


def _open_mcap(path: Path) -> Recording:
    mcap_profile(path)  # an MCAP file at all?
    try:
        source = McapSource(path)
    except OSError as err:
        raise RecordingError(f"{path}: cannot read the file ({err.strerror})") from err
    fmt = RecordingFormat.MCAP_ROS1 if source.ros1 else RecordingFormat.MCAP_ROS2
    return _open_source(path, source, fmt)


def _open_bag1(path: Path) -> Recording:
    """A ROS 1 bag through its index (rosbags), else read from the start (the salvage)."""
    from evlog.recording.sources.rosbags import (  # noqa: PLC0415 (a bag)
        RosbagsRefusedError,
        RosbagsSource,
    )

    fmt = RecordingFormat.ROS1_BAG
    check_bag_version(path)
    source: RawSource
    try:
        source = RosbagsSource(
            path, fmt.value, ros1_typestore(), ros1=True, read_on=lambda: Bag1Salvage(path, None)
        )
    except RosbagsRefusedError as refused:
        try:
            source = Bag1Salvage(path, refused.reason)
        except (RecordingError, OSError):
            raise refused from None
    return _open_source(path, source, fmt)


def _open_source(path: Path, source: RawSource, fmt: RecordingFormat) -> Recording:
    base = ros1_typestore if source.ros1 else ros2_typestore  # for what the file lacks
    listed = source.topics()
    try:
        typestore = typestore_for((t for t, _, _ in listed.values()), source.definitions(), base)
    except (TypesysError, ValueError) as err:
        source.close()
        raise RecordingError(f"{path}: embedded message definitions do not parse: {err}") from err
    except RecordingError:
        source.close()
        raise
    topics = {
        name: TopicInfo(name, typename, count, embedded, typename in typestore.fielddefs)
        for name, (typename, count, embedded) in sorted(listed.items())
    }
    return Recording(path, fmt, topics, typestore, source)


def _open_bag_folder(path: Path) -> Recording:
    """A ROS 2 bag folder through rosbags, else (noted) its storage file read alone.

    rosbags refuses a folder whose ``metadata.yaml`` is damaged (a NUL byte, bad YAML,
    a version it does not know) though the storage holds everything: then the folder
    is read as if it had none, and the note gives rosbags' reason. Where the storage
    is what fails, the fallback fails too, and rosbags' refusal is the error.

    Raises:
        RecordingError: neither way reads the folder (rosbags' reason).

    """
    from evlog.recording.sources.rosbags import RosbagsRefusedError  # noqa: PLC0415 (a bag)

    try:
        return _open_rosbags(path, RecordingFormat.ROS2_BAG)
    except RosbagsRefusedError as refused:
        try:
            return _open_bag_without_metadata(
                path, f"rosbags refused the folder ({_one_line(refused.reason)})"
            )
        except RecordingError:
            raise refused from None


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _open_bag_without_metadata(path: Path, why: str = "no metadata.yaml") -> Recording:
    """A ROS 2 bag folder without a usable ``metadata.yaml``: its storage file, read alone.

    A ``.db3`` holds its topics and types, an ``.mcap`` its summary, so one storage
    file is readable on its own; the split bags of several files are not. ``why``
    starts the note.

    Raises:
        RecordingError: the folder holds no single ``.db3`` or ``.mcap`` file.

    """
    storage = sorted(p for p in path.iterdir() if p.suffix in {".db3", ".mcap"} and p.is_file())
    if len(storage) != 1:
        found = ", ".join(p.name for p in storage) or "no .db3 or .mcap file"
        raise RecordingError(
            f"{path}: a folder but not a ROS 2 bag: it has no metadata.yaml, and {found} "
            "(evlog reads a bag folder without metadata.yaml only when it holds one storage file)"
        )
    if storage[0].suffix == ".mcap":
        recording = _open_mcap(storage[0])
    else:
        recording = _open_rosbags(storage[0], RecordingFormat.ROS2_BAG)
    recording.path = path
    recording.note_damage(f"{why}: read {storage[0].name} on its own")
    return recording


def open_recording(path: str | Path) -> Recording:
    """Open a recording read-only, whatever its format.

    Raises:
        RecordingError: the path is missing, or is not a recording evlog can read.

    """
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such file or folder")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            return _open_bag_without_metadata(path)
        return _open_bag_folder(path)
    if path.suffix == ".bag":
        return _open_bag1(path)
    if path.suffix == ".mcap":
        return _open_mcap(path)
    if path.suffix == ".db3":
        if (path.parent / "metadata.yaml").is_file():
            raise RecordingError(
                f"{path}: open the bag folder holding this .db3 (with its metadata.yaml)"
            )
        return _open_bag_without_metadata(path.parent)
    raise RecordingError(
        f"{path}: unknown recording format {path.suffix!r}: expected a .mcap file, "
        "a .bag file or a ROS 2 bag folder"
    )
