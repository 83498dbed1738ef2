"""Which topic plays which role: depth, humans, sound, pose, map.

A role's topic is the one the options name (config ``inputs.<role>``), else the
only topic of the recording whose type can play it. Several candidates are an
error that names them and the config key; none is an error for ``depth`` and
``pose``, and leaves the optional roles (``humans``, ``sound``, ``map``) empty.

Poses: TF (``/tf`` and ``/tf_static``, all TFMessage topics) always builds the
frame tree. An odometry or stamped-pose topic is the robot's pose when the
options name it, or when the recording has no TF and exactly one such topic.
``inputs.pose: ""`` means a fixed sensor: the sensors' frames are the world. A
recording with no TF, odometry or pose topic at all is a fixed sensor too (said in
:attr:`RoleAssignment.chosen`, not an error) when its scans agree with one; when they
do not, or with ``inputs.pose: scan_match``, the depth sensor's poses are estimated
from its scans (:mod:`evlog.recording.scan_poses`). One with only static TF is placed
by its static links.

An image topic is a depth candidate when its first message has a depth encoding
(``16UC1``, ``32FC1``); a ``PointCloud2`` topic always is (its adapter,
:mod:`evlog.recording.point_cloud`, projects it to a virtual scan). ``people_msgs``
``People`` and ``PositionMeasurementArray`` topics are humans candidates
(:mod:`evlog.recording.people`). ``CameraInfo`` topics need no role: each image and 2D
detection uses the camera info with its own frame id (or the only one).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from evlog.errors import RecordingError
from evlog.recording.scan_poses import SCAN_MATCH, matchable, sensor_motion

if TYPE_CHECKING:
    from evlog.recording.options import RecordingOptions
    from evlog.recording.reader import Recording, TopicInfo

__all__ = [
    "DEPTH_ENCODINGS",
    "PEOPLE",
    "POINT_CLOUD",
    "ROLE_TYPES",
    "Role",
    "RoleAssignment",
    "assign_roles",
    "detect_roles",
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
            return None
        out["chosen"][role.value] = f"{configured} (inputs.{role.value})"
        return configured
    found = _candidates(recording, role)
    if len(found) == 1:
        kind = recording.topics[found[0]].typename
        out["chosen"][role.value] = f"{found[0]} (the only {kind} topic for {role.value})"
        return found[0]
    if len(found) > 1:
        listed = ", ".join(found)
        out["problems"][role.value] = (
            f"several topics can be the {role.value} input: {listed}; name one with the "
            f"config key inputs.{role.value} (e.g. --set inputs.{role.value}={found[0]})"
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
    out: dict[str, dict[str, str]] = {"chosen": {}, "problems": {}}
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
    )
    for topic, info in recording.topics.items():
        if assignment.role_of(topic) is None:
            assignment.ignored[topic] = _ignore_reason(info, have_tf=bool(_moving(tf)))
    return assignment


def assign_roles(recording: Recording, options: RecordingOptions) -> RoleAssignment:
    """The roles, usable for frames.

    Raises:
        RecordingError: a role is ambiguous, missing, or misconfigured; the message
            names the file, the topics and the config key.

    """
    assignment = detect_roles(recording, options)
    if assignment.problems:
        details = "; ".join(assignment.problems.values())
        raise RecordingError(f"{recording.path}: {details}")
    return _fixed_or_moving(recording, assignment, options)


def _fixed_or_moving(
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
