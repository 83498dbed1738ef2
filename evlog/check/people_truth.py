"""Annotated people as ground truth: a people topic or a CSV, placed in the run's frame by TF.

docs/export_check.md#checks-against-annotated-people.
"""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.check.stamped import nearest
from evlog.errors import RecordingError
from evlog.recording import open_recording
from evlog.recording._common import InvalidMessageError
from evlog.recording.depth import laser_scan_beams
from evlog.recording.poses import add_pose, add_tf, frame_name
from evlog.recording.reader import Recording
from evlog.recording.transforms import PoseAvailability, TransformBuffer
from evlog.ros.message_types import RosMessage

__all__ = [
    "PEOPLE_TYPES",
    "AnnotatedInstant",
    "AnnotatedPeople",
    "PeopleSource",
    "load_people",
]

PERSON: Final = "leg_tracker/msg/Person"
PEOPLE_TYPES: Final = (
    PERSON,
    "leg_tracker/msg/PersonArray",
    "people_msgs/msg/People",
    "people_msgs/msg/PositionMeasurementArray",
)
"""The message types of annotated people positions ``evlog check`` reads."""
_TF_TYPES: Final = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
_LASER_SCAN: Final = "sensor_msgs/msg/LaserScan"
_DEPTH_TYPES: Final = (_LASER_SCAN, "sensor_msgs/msg/PointCloud2")


@dataclass(frozen=True, slots=True)
class PeopleSource:
    """Where an expectation file's ``people`` key takes annotated people from."""

    topic: str | None = None
    """A topic of the run's recording (None: its only topic of a :data:`PEOPLE_TYPES`)."""
    csv: Path | None = None
    """A CSV file of ``t,x,y[,frame]`` rows instead of a topic."""
    frame: str | None = None
    """The frame of positions that name none (CSV rows without one, leg_tracker
    ``Person``); None: the CSV's are in the run's frame, a ``Person``'s in the
    depth sensor's (annotation tools click on the scan)."""
    radius: float = 0.3
    """Metres: a person's cells are those whose centre is within this of the position."""
    control_offset: float = 3.0
    """Metres: the control places are the positions moved this far along +-x and +-y."""
    clearance: float = 1.0
    """Metres: static structure is farther than this from every annotated position."""


@dataclass(frozen=True, slots=True)
class AnnotatedInstant:
    """The people annotated at one stamp, in the run's frame."""

    stamp_ns: int
    positions: NDArray[np.float64]
    """``(k, 2)`` x, y in metres."""


@dataclass(frozen=True, slots=True)
class AnnotatedPeople:
    """A recording's annotated people, placed in the run's frame, in time order."""

    source: str
    """``path topic`` or the CSV's path, for reports."""
    instants: Sequence[AnnotatedInstant]
    positions: int
    """Positions read."""
    unplaced: dict[str, int]
    """Why positions could not be placed in the run's frame -> how many."""
    returns: dict[int, NDArray[np.float64]] | None = None
    """Header stamp -> ``(k, 2)`` bearing and range of each return of the depth scan
    with that stamp, in the sensor's frame (None: the depth topic is no LaserScan)."""

    def near(self, stamp_ns: int, tolerance_s: float) -> AnnotatedInstant | None:
        """The instant nearest ``stamp_ns`` within ``tolerance_s``, or None."""
        return nearest(self.instants, stamp_ns, tolerance_s)

    def all_positions(self) -> NDArray[np.float64]:
        """``(n, 2)`` every placed position of every instant."""
        return np.concatenate([a.positions for a in self.instants] or [np.zeros((0, 2))])


@dataclass(frozen=True, slots=True)
class _Raw:
    """One annotated position as recorded: its frame, stamp and point."""

    frame: str
    stamp_ns: int
    point: tuple[float, float, float]


def _stamp(header: RosMessage) -> int:
    return int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)


def _from_message(msg: RosMessage, typename: str, log_ns: int, frame: str) -> list[_Raw]:
    """The positions of one people message (``frame``: that of a headerless Person)."""
    if typename == PERSON:
        p = msg.pose.position
        return [_Raw(frame, log_ns, (float(p.x), float(p.y), float(p.z)))]
    header_frame = frame_name(str(msg.header.frame_id))
    stamp = _stamp(msg.header) or log_ns
    raws = []
    for person in msg.people:
        if typename.endswith("/PositionMeasurementArray"):
            p, own = person.pos, frame_name(str(person.header.frame_id))
        elif typename.endswith("/PersonArray"):
            p, own = person.pose.position, ""
        else:
            p, own = person.position, ""
        raws.append(_Raw(header_frame or own, stamp, (float(p.x), float(p.y), float(p.z))))
    return raws


def _people_topic(recording: Recording, source: PeopleSource) -> tuple[str, str]:
    topics = recording.topics
    if source.topic is not None:
        if source.topic not in topics:
            raise RecordingError(
                f"{recording.path}: people.topic {source.topic!r} is not in the recording "
                f"(topics: {', '.join(sorted(topics))})"
            )
        typename = topics[source.topic].typename
        if typename not in PEOPLE_TYPES:
            raise RecordingError(
                f"{recording.path}: people.topic {source.topic!r} is {typename}, not one of "
                f"{', '.join(PEOPLE_TYPES)}"
            )
        return source.topic, typename
    found = recording.topics_of_type(*PEOPLE_TYPES)
    if len(found) != 1:
        raise RecordingError(
            f"{recording.path}: the people check needs one topic of annotated people "
            f"({', '.join(PEOPLE_TYPES)}), the recording has {found or 'none'}; name one "
            "in the expectation file's people.topic, or give people.csv"
        )
    return found[0], topics[found[0]].typename


def _depth_frame(recording: Recording, depth_topic: object) -> str | None:
    """The depth sensor's frame: its first message's (the run's depth topic, or the only one)."""
    topics = (
        [depth_topic] if isinstance(depth_topic, str) else recording.topics_of_type(*_DEPTH_TYPES)
    )
    if len(topics) != 1 or topics[0] not in recording.topics:
        return None
    first = recording.first_message(topics[0])
    return None if first is None else frame_name(str(first.message.header.frame_id))


def _returns(recording: Recording, depth_topic: object) -> dict[int, NDArray[np.float64]] | None:
    """The returns of every scan of the run's LaserScan depth topic, by header stamp."""
    topics = (
        [depth_topic] if isinstance(depth_topic, str) else recording.topics_of_type(_LASER_SCAN)
    )
    if len(topics) != 1 or recording.topics.get(topics[0]) is None:
        return None
    if recording.topics[topics[0]].typename != _LASER_SCAN:
        return None
    returns = {}
    for record in recording.messages(topics):
        try:
            beams = laser_scan_beams(record.message)
        except InvalidMessageError:
            continue
        with np.errstate(invalid="ignore"):
            hit = (beams.ranges >= beams.range_min) & (beams.ranges <= beams.range_max)
        returns[beams.stamp_ns] = np.stack((beams.angles[hit], beams.ranges[hit]), axis=1)
    return returns


def _read_csv(path: Path, frame: str) -> list[_Raw]:
    """Rows ``t,x,y[,frame]``: seconds on the recording's clock, metres; a header row is skipped."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise RecordingError(f"{path}: cannot read the people CSV: {err.strerror}") from err
    raws = []
    for number, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip():
            continue
        if number == 1 and row[0].strip().lower() in {"t", "time", "stamp"}:
            continue
        if len(row) not in (3, 4):
            raise RecordingError(
                f"{path}: line {number}: a row is t,x,y or t,x,y,frame, got {len(row)} fields"
            )
        try:
            t, x, y = (float(v) for v in row[:3])
        except ValueError as err:
            raise RecordingError(
                f"{path}: line {number}: t, x and y must be numbers: {row!r}"
            ) from err
        if not all(math.isfinite(v) for v in (t, x, y)):
            raise RecordingError(f"{path}: line {number}: t, x and y must be finite: {row!r}")
        own = frame_name(row[3].strip()) if len(row) == 4 else ""
        raws.append(_Raw(own or frame, round(t * 1e9), (x, y, 0.0)))
    if not raws:
        raise RecordingError(f"{path}: the people CSV holds no row")
    return raws


def _buffer(recording: Recording, pose_topic: object, base_frame: object) -> TransformBuffer:
    """The recording's TF tree over its whole span, and the run's pose topic if it named one."""
    buffer = TransformBuffer()
    tf = recording.topics_of_type(*_TF_TYPES)
    topics = [*tf, pose_topic] if isinstance(pose_topic, str) and pose_topic else tf
    topics = [t for t in topics if t in recording.topics]
    if not topics:
        return buffer
    base = str(base_frame) if isinstance(base_frame, str) else "base_link"
    for record in recording.messages(topics):
        if record.topic in tf:
            add_tf(buffer, record.message, static=record.topic.rstrip("/").endswith("tf_static"))
        else:
            add_pose(buffer, record.message, record.typename, base)
    return buffer


def _place(
    raws: Iterable[_Raw], buffer: TransformBuffer, world: str
) -> tuple[list[AnnotatedInstant], int, dict[str, int]]:
    by_stamp: dict[int, list[tuple[float, float]]] = defaultdict(list)
    unplaced: dict[str, int] = defaultdict(int)
    count = 0
    for raw in raws:
        count += 1
        if not all(math.isfinite(v) for v in raw.point):
            unplaced["not finite"] += 1
            continue
        if raw.frame == world:
            by_stamp[raw.stamp_ns].append(raw.point[:2])
            continue
        found = buffer.lookup(world, raw.frame, raw.stamp_ns)
        if isinstance(found, PoseAvailability):
            unplaced[f"{raw.frame} -> {world}: {found.value}"] += 1
            continue
        moved = found.apply(np.array([raw.point]))[0]
        by_stamp[raw.stamp_ns].append((float(moved[0]), float(moved[1])))
    instants = [
        AnnotatedInstant(stamp, np.array(points, dtype=np.float64).reshape(-1, 2))
        for stamp, points in sorted(by_stamp.items())
    ]
    return instants, count, dict(unplaced)


def load_people(
    recording_path: Path, source: PeopleSource, world: str, run_inputs: dict[str, object]
) -> AnnotatedPeople:
    """The annotated people of ``source``, placed in the frame ``world`` by the recording's TF.

    ``run_inputs``: the run's ``inputs`` config (its ``depth``, ``pose`` and
    ``base_frame``). A position is placed at its own stamp (a message's header
    stamp, else its log time; a CSV row's ``t``), interpolated, never extrapolated.

    Raises:
        RecordingError: no (or several) people topics, an unreadable CSV, or no
            position that can be placed in ``world``.

    """
    with open_recording(recording_path) as recording:
        if source.csv is not None:
            raws = _read_csv(source.csv, source.frame or world)
            described = str(source.csv)
            returns = _returns(recording, run_inputs.get("depth"))
        else:
            topic, typename = _people_topic(recording, source)
            frame = source.frame
            if frame is None and typename == PERSON:
                frame = _depth_frame(recording, run_inputs.get("depth"))
                if frame is None:
                    raise RecordingError(
                        f"{recording_path}: {topic} ({PERSON}) names no frame and the "
                        "recording has no one depth topic whose frame it would be; set "
                        "people.frame in the expectation file"
                    )
            raws = [
                raw
                for record in recording.messages([topic])
                for raw in _from_message(
                    record.message, record.typename, record.log_time_ns, frame or world
                )
            ]
            described = f"{recording_path} {topic}"
        returns = _returns(recording, run_inputs.get("depth"))
        buffer = _buffer(recording, run_inputs.get("pose"), run_inputs.get("base_frame"))
    instants, count, unplaced = _place(raws, buffer, world)
    if not instants:
        reasons = "; ".join(f"{n} {why}" for why, n in unplaced.items()) or "no position"
        raise RecordingError(
            f"{described}: no annotated position can be placed in the run's frame "
            f"{world!r} ({reasons})"
        )
    return AnnotatedPeople(described, instants, count, unplaced, returns)
