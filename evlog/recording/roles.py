"""Which topic plays which role: depth, humans, sound, pose, map.

The rules: docs/recordings.md#what-evlog-reads.
"""

from __future__ import annotations

import enum
import itertools
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Final

import numpy as np

from evlog.errors import InputChoiceError, RecordingError
from evlog.recording.scan_poses import SCAN_MATCH, matchable, sensor_motion

if TYPE_CHECKING:
    from evlog.recording.options import RecordingOptions
    from evlog.recording.reader import Recording, TopicInfo
    from evlog.ros.message_types import RosMessage

__all__ = [
    "DEPTH_ENCODINGS",
    "PEOPLE",
    "POINT_CLOUD",
    "ROLE_TYPES",
    "Role",
    "RoleAssignment",
    "assign_roles",
    "detect_roles",
    "fixed_or_moving",
]


class Role(enum.Enum):
    """An input role; the value is its config key under ``inputs``."""

    DEPTH = "depth"
    HUMANS = "humans"
    SOUND = "sound"
    POSE = "pose"
    MAP = "map"


LASER_SCAN = "sensor_msgs/msg/LaserScan"
IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
DETECTIONS_3D = "vision_msgs/msg/Detection3DArray"
DETECTIONS_2D = "vision_msgs/msg/Detection2DArray"
ODAS_SSL = ("odas_ros_msgs/msg/OdasSslArrayStamped", "odas_ros/msg/OdasSslArrayStamped")
ODAS_SST = ("odas_ros_msgs/msg/OdasSstArrayStamped", "odas_ros/msg/OdasSstArrayStamped")
HARK = "hark_msgs/msg/HarkSource"
TF = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
POSE_TOPICS = ("nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped")
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
# point clouds and the ROS people stack (adapters: point_cloud.py, people.py)
POINT_CLOUD = "sensor_msgs/msg/PointCloud2"
PEOPLE = ("people_msgs/msg/People", "people_msgs/msg/PositionMeasurementArray")

ROLE_TYPES: dict[Role, tuple[str, ...]] = {
    Role.DEPTH: (LASER_SCAN, IMAGE, POINT_CLOUD),
    Role.HUMANS: (DETECTIONS_3D, DETECTIONS_2D, *PEOPLE),
    Role.SOUND: (*ODAS_SSL, *ODAS_SST, HARK),
    Role.POSE: (*TF, *POSE_TOPICS),
    Role.MAP: (OCCUPANCY_GRID,),
}
"""The message types that can play each role."""

DEPTH_ENCODINGS = frozenset({"16UC1", "32FC1", "mono16"})
"""Image encodings that hold depth (16UC1 / mono16 in millimetres, 32FC1 in metres)."""

_OPTIONAL = {Role.HUMANS, Role.SOUND, Role.MAP}


@dataclass(frozen=True, slots=True)
class RoleAssignment:
    """The topics a recording's roles use, how they were chosen, and what is ignored."""

    depth: str | None
    humans: str | None
    sound: str | None
    pose: str | None
    """The odometry / stamped-pose topic that is the robot's pose, or None (TF only)."""
    tf: tuple[str, ...]
    """Every TFMessage topic (static when named ``.../tf_static``)."""
    map: str | None
    camera_info: tuple[str, ...]
    fixed_sensor: bool = False
    """No pose source (``inputs.pose: ""``, or no TF, odometry or pose topic at all,
    and scans that agree with a fixed sensor): the sensors' frames are the world frame."""
    scan_match: bool = False
    """The depth sensor's poses are estimated from its scans (``inputs.pose:
    scan_match``, or no pose source and scans that do not agree with a fixed sensor)."""
    chosen: dict[str, str] = field(default_factory=dict)
    """Role -> how its topic was found (for logs and ``evlog info``)."""
    ignored: dict[str, str] = field(default_factory=dict)
    """Topic -> why evlog does not use it."""
    problems: dict[str, str] = field(default_factory=dict)
    """Role -> what is wrong (ambiguous or missing); empty when usable."""
    needs_setting: frozenset[str] = frozenset()
    """The roles of :attr:`problems` that a setting solves: several topics can play
    the role, or ``inputs.ROLE`` names a topic that is absent or of another type."""
    left_out_map: str | None = None
    """The map topic left out because its frame is not the grid's (:meth:`without_map`)."""

    def without_map(self, why: str) -> RoleAssignment:
        """These roles with the map topic left out, ``why`` said in :attr:`chosen`."""
        if self.map is None:
            return self
        chosen = self.chosen | {"map": f"none: {self.map} is left out: {why}"}
        ignored = self.ignored | {self.map: f"left out: {why}"}
        return replace(self, map=None, chosen=chosen, ignored=ignored, left_out_map=self.map)

    def role_of(self, topic: str) -> str | None:
        """The role ``topic`` plays, or None."""
        for role in ("depth", "humans", "sound", "pose", "map"):
            if getattr(self, role) == topic:
                return role
        if topic in self.tf:
            return "pose (TF)"
        if topic in self.camera_info:
            return "camera info"
        return None


def _image_is_depth(recording: Recording, topic: str) -> bool:
    first = recording.first_message(topic)
    return first is not None and str(first.message.encoding) in DEPTH_ENCODINGS


def _candidates(recording: Recording, role: Role) -> list[str]:
    topics = [
        name
        for name, info in recording.topics.items()
        if info.typename in ROLE_TYPES[role] and info.decodable
    ]
    if role is Role.POSE:
        topics = [t for t in topics if recording.topics[t].typename in POSE_TOPICS]
    if role is Role.DEPTH:
        topics = [
            t
            for t in topics
            if recording.topics[t].typename in (LASER_SCAN, POINT_CLOUD)
            or _image_is_depth(recording, t)
        ]
    return topics


DERIVED_NAMES: Final = ("filter", "stable", "project", "throttle", "relay", "downsampl", "merge")
"""Parts of topic names that hint at a derived topic: weak evidence, used only where the
messages themselves do not tell (:func:`_rank_depth`)."""
TF_FRAMES_READ: Final = 500
"""TF messages read, at most, for the frames at the root of the pose tree."""
_KIND_RANK: Final = {LASER_SCAN: 0, IMAGE: 1, POINT_CLOUD: 2}
_KIND_NAME: Final = {LASER_SCAN: "LaserScan", IMAGE: "depth image", POINT_CLOUD: "cloud"}


def _has_messages(recording: Recording, topic: str) -> bool:
    """Whether ``topic`` holds a message (its index's count, else its first message)."""
    return recording.topics[topic].count > 0 or recording.first_message(topic) is not None


def _frame(msg: RosMessage) -> str:
    return str(msg.header.frame_id).strip("/")


def _root_frames(recording: Recording) -> set[str]:
    """Frames the pose sources place others in but never place.

    The roots of the TF tree, and the frames of odometry and stamped poses (``odom``,
    ``map``), from the first :data:`TF_FRAMES_READ` TF messages.
    """
    parents: set[str] = set()
    children: set[str] = set()
    tf_topics = recording.topics_of_type(*TF)
    read = itertools.islice(recording.messages(tf_topics, undecodable=Counter()), TF_FRAMES_READ)
    for recorded in read:
        for link in recorded.message.transforms:
            parents.add(_frame(link))
            children.add(str(link.child_frame_id).strip("/"))
    for topic in recording.topics_of_type(*POSE_TOPICS):
        first = recording.first_message(topic)
        if first is not None:
            parents.add(_frame(first.message))
    return parents - children


def _same_readings(a: RosMessage, b: RosMessage, typename: str) -> bool:
    """Whether two depth messages hold the same readings in the same frame."""
    if _frame(a) != _frame(b):
        return False
    if typename == LASER_SCAN:
        ra, rb = np.asarray(a.ranges), np.asarray(b.ranges)
        return ra.shape == rb.shape and bool(np.array_equal(ra, rb, equal_nan=True))
    return bytes(a.data) == bytes(b.data)


def _derived(recording: Recording, found: list[str]) -> dict[str, str]:
    """Topic -> why it is derived, told from its first message.

    A topic in a root frame of the pose tree, such as ``odom``, is projected; a topic
    whose first message repeats another's readings in the same frame, published after
    it, is a copy.
    """
    roots = _root_frames(recording)
    first = {t: m for t in found if (m := recording.first_message(t)) is not None}
    derived: dict[str, str] = {}
    for topic, mine in first.items():
        frame = _frame(mine.message)
        if frame in roots:
            derived[topic] = f"in {frame!r}, a root frame of the pose tree: projected"
            continue
        kind = recording.topics[topic].typename
        for other, theirs in first.items():
            earlier = theirs.log_time_ns < mine.log_time_ns
            same_kind = recording.topics[other].typename == kind
            if earlier and same_kind and _same_readings(mine.message, theirs.message, kind):
                derived[topic] = f"repeats {other}'s readings, published after it"
                break
    return derived


def _rank_depth(recording: Recording, found: list[str]) -> tuple[list[str], list[str]]:
    """The depth candidates best first, and why each other one ranks below the first.

    The rule: a LaserScan over a depth image over a cloud; then the raw topic over a
    derived one, told from the messages (:func:`_derived`) and, where they do not
    tell, from the name (:data:`DERIVED_NAMES`); then the most messages; then the name.
    """
    derived = _derived(recording, found)
    named = {t for t in found if any(part in t.lower() for part in DERIVED_NAMES)}
    topics = recording.topics

    def key(topic: str) -> tuple[int, bool, bool, int, str]:
        info = topics[topic]
        return (_KIND_RANK[info.typename], topic in derived, topic in named, -info.count, topic)

    ranked = sorted(found, key=key)
    best = topics[ranked[0]]
    why = []
    for topic in ranked[1:]:
        info = topics[topic]
        if info.typename != best.typename:
            reason = f"a {_KIND_NAME[info.typename]}"
            reason += f", {derived[topic]}" if topic in derived else ""
        elif topic in derived:
            reason = derived[topic]
        elif topic in named:
            reason = "derived, by its name"
        elif info.count < best.count:
            reason = f"fewer messages ({info.count})"
        else:
            reason = "after it by name"
        why.append(f"{topic}: {reason}")
    return ranked, why


def _explicit(recording: Recording, role: Role, topic: str) -> str | None:
    """The problem with a configured topic, or None."""
    info = recording.topics.get(topic)
    if info is None:
        return f"inputs.{role.value} names topic {topic!r}, which the recording does not hold"
    allowed = ROLE_TYPES[role]
    if info.typename not in allowed:
        return (
            f"inputs.{role.value} names topic {topic!r} of type {info.typename!r}; "
            f"the {role.value} role takes {', '.join(allowed)}"
        )
    if not info.decodable:
        return f"topic {topic!r} has type {info.typename!r}, with no definition known"
    return None


def _choose(
    recording: Recording, role: Role, options: RecordingOptions, out: dict[str, dict[str, str]]
) -> str | None:
    configured = options.topic_for(role.value)
    if configured == "" and (role in _OPTIONAL or role is Role.POSE):
        out["chosen"][role.value] = "disabled by inputs." + role.value
        return None
    if configured is not None:
        problem = _explicit(recording, role, configured)
        if problem:
            out["problems"][role.value] = problem
            info = recording.topics.get(configured)
            if info is None or info.decodable:  # absent, or of a type the role does not take
                out["needs_setting"][role.value] = problem
            return None
        out["chosen"][role.value] = f"{configured} (inputs.{role.value})"
        return configured
    every = _candidates(recording, role)
    found = [topic for topic in every if _has_messages(recording, topic)]
    empty = [topic for topic in every if topic not in found]
    if len(found) == 1:
        kind = recording.topics[found[0]].typename
        others = f"; {', '.join(empty)}: no messages" if empty else ""
        out["chosen"][role.value] = f"{found[0]} (the only {kind} topic for {role.value}{others})"
        return found[0]
    if len(found) > 1 and role is Role.DEPTH:
        ranked, why = _rank_depth(recording, found)
        why += [f"{topic}: no messages" for topic in empty]
        out["chosen"][role.value] = (
            f"{ranked[0]} (of {len(every)} depth topics, by the rule: a LaserScan over a depth "
            "image over a cloud, the raw topic over a derived one, then the most messages; "
            f"{'; '.join(why)}; name another with --set inputs.depth={ranked[1]})"
        )
        return ranked[0]
    if len(found) > 1:
        listed = ", ".join(found)
        out["problems"][role.value] = out["needs_setting"][role.value] = (
            f"several topics can be the {role.value} input: {listed}; name one with the "
            f"config key inputs.{role.value} (e.g. --set inputs.{role.value}={found[0]})"
        )
    elif empty and role is Role.DEPTH:
        out["problems"][role.value] = (
            f"no depth topic with messages: {', '.join(empty)} hold none; name one with "
            "inputs.depth"
        )
    elif role not in _OPTIONAL and role is not Role.POSE:
        kinds = (
            "sensor_msgs/msg/LaserScan, sensor_msgs/msg/PointCloud2 or a depth "
            "sensor_msgs/msg/Image (16UC1, 32FC1)"
        )
        out["problems"][role.value] = (
            f"no {role.value} topic: expected {kinds}; name one with inputs.{role.value}"
        )
    return None


def _moving(tf: tuple[str, ...]) -> tuple[str, ...]:
    """The TF topics that carry timed links (all but ``.../tf_static``)."""
    return tuple(topic for topic in tf if not topic.rstrip("/").endswith("tf_static"))


def _ignore_reason(info: TopicInfo, *, have_tf: bool) -> str:
    roles = [role.value for role, types in ROLE_TYPES.items() if info.typename in types]
    if not info.decodable:
        return f"type {info.typename!r} has no definition (file and evlog lack one)"
    if info.typename.startswith("evlog_msgs/"):
        return "evlog's own message (ground truth or results), not a sensor input"
    if roles == ["pose"] and have_tf:
        return "TF gives the poses (name this topic in inputs.pose to use it instead)"
    if info.typename == IMAGE:
        return "not the depth input (no depth encoding, or another topic is chosen)"
    if roles:
        return f"another topic plays the {roles[0]} role, or none is picked"
    return f"type {info.typename!r} plays no role in evlog"


def _still(tf: tuple[str, ...]) -> str:
    """How the pose was chosen for a recording with no pose source that moves."""
    if tf:
        return (
            f"static TF only ({', '.join(tf)}): the sensors stand still, placed by their "
            "static links"
        )
    return (
        "none: no TF, odometry or pose topic, so a fixed sensor; the grid is in the depth "
        "sensor's own frame (name a pose topic with inputs.pose if the sensor moves, or "
        "scan_match to estimate its poses from its scans)"
    )


def detect_roles(recording: Recording, options: RecordingOptions) -> RoleAssignment:
    """The role of every topic; problems are reported in the result, never raised."""
    out: dict[str, dict[str, str]] = {"chosen": {}, "problems": {}, "needs_setting": {}}
    depth = _choose(recording, Role.DEPTH, options, out)
    humans = _choose(recording, Role.HUMANS, options, out)
    sound = _choose(recording, Role.SOUND, options, out)
    map_topic = _choose(recording, Role.MAP, options, out)
    tf = tuple(recording.topics_of_type(*TF))
    fixed = options.topic_for(Role.POSE.value) == ""
    matched = options.topic_for(Role.POSE.value) == SCAN_MATCH
    if fixed or matched:
        pose: str | None = None
        tf = ()
        out["chosen"]["pose"] = (
            "scan matching of the depth scans (named by inputs.pose)"
            if matched
            else "none: a fixed sensor (inputs.pose is empty)"
        )
    elif options.topic_for(Role.POSE.value) is not None or not _moving(tf):
        pose = _choose(recording, Role.POSE, options, out)
        if pose in tf:
            pose = None
        if pose is None and not _moving(tf) and "pose" not in out["problems"]:
            fixed = not tf
            out["chosen"]["pose"] = _still(tf)
    else:
        pose = None
        out["chosen"]["pose"] = f"TF ({', '.join(tf)})"
    if tf and pose is not None:
        out["chosen"]["pose"] += f", with TF ({', '.join(tf)}) for the sensors' frames"
    assignment = RoleAssignment(
        depth,
        humans,
        sound,
        pose,
        tf,
        map_topic,
        tuple(recording.topics_of_type(CAMERA_INFO)),
        fixed,
        matched,
        out["chosen"],
        {},
        out["problems"],
        needs_setting=frozenset(out["needs_setting"]),
    )
    for topic, info in recording.topics.items():
        if assignment.role_of(topic) is None:
            assignment.ignored[topic] = _ignore_reason(info, have_tf=bool(_moving(tf)))
    return assignment


def assign_roles(recording: Recording, options: RecordingOptions) -> RoleAssignment:
    """The roles, usable for frames.

    Raises:
        InputChoiceError: every problem is one a setting solves (several topics can
            play a role, or ``inputs.ROLE`` names an absent topic or one of another
            type): a usage error, exit 2.
        RecordingError: a role has no topic, or its topic's type has no definition;
            the message names the file, the topics and the config key.

    """
    assignment = detect_roles(recording, options)
    if assignment.problems:
        details = "; ".join(assignment.problems.values())
        if assignment.needs_setting == assignment.problems.keys():  # a usage error
            raise InputChoiceError(f"{recording.path}: {details}")
        raise RecordingError(f"{recording.path}: {details}")
    return fixed_or_moving(recording, assignment, options)


def fixed_or_moving(
    recording: Recording, roles: RoleAssignment, options: RecordingOptions
) -> RoleAssignment:
    """The roles, with a sensor fixed for want of a pose source decided by its scans.

    It stays fixed when its scans agree with a fixed sensor, and is scan-matched when
    they do not (:mod:`evlog.recording.scan_poses`).
    """
    assert roles.depth is not None  # assign_roles guarantees a depth topic
    typename = recording.topics[roles.depth].typename
    if roles.scan_match and not matchable(typename):
        raise RecordingError(
            f"{recording.path}: inputs.pose: {SCAN_MATCH} needs planar scans on the depth "
            f"topic (LaserScan or PointCloud2), and {roles.depth!r} has {typename!r}"
        )
    if not roles.fixed_sensor or options.topic_for(Role.POSE.value) == "":
        return roles
    if not matchable(typename):
        return roles
    chosen = dict(roles.chosen)
    motion = sensor_motion(recording, roles.depth, options)
    if not motion.moves:
        chosen["pose"] += f"; fixed: {motion.line()}"
        return replace(roles, chosen=chosen)
    chosen["pose"] = (
        f"scan matching of {roles.depth}: no TF, odometry or pose topic, and the sensor "
        f"moves: {motion.line()} (inputs.pose: '' keeps it fixed)"
    )
    return replace(roles, fixed_sensor=False, scan_match=True, chosen=chosen)
