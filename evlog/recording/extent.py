"""Where the depth sensor goes over a whole recording: a cheap first pass over its poses.

What the grid is chosen from: docs/recordings.md#grids-nan-and-inf-returns-and-clocks.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Final

import numpy as np

from evlog.errors import RecordingError
from evlog.recording._common import InvalidMessageError, stamp_ns
from evlog.recording.placer import BASE_FRAMES, DEPTH_IMAGE_RANGE_M, world_frame_rule
from evlog.recording.point_cloud import point_cloud_beams
from evlog.recording.poses import add_pose, add_tf, frame_name
from evlog.recording.reach import REACH_STEP_NS, ReachHistogram
from evlog.recording.roles import LASER_SCAN, POINT_CLOUD, RoleAssignment, assign_roles
from evlog.recording.scan_poses import SCAN_MATCH, ScanTrajectory, scan_trajectory
from evlog.recording.transforms import PoseAvailability, TransformBuffer

if TYPE_CHECKING:
    from collections.abc import Mapping

    from evlog.recording.options import RecordingOptions
    from evlog.recording.reader import RecordedMessage, Recording
    from evlog.ros.message_types import RosMessage

__all__ = ["STEP_NS", "Bounds", "SensorExtent", "sensor_extent"]

STEP_NS: Final = 20_000_000
"""Nanoseconds: a link's samples closer than this to the last one placed are not placed."""
FIRST_DEPTH_MESSAGES: Final = 5
"""Depth messages read, at most, for the sensor's frame and ``range_max``."""
_EVALUATE_EVERY: Final = 64
"""Pose messages between two attempts to place the pending stamps."""


@dataclass(frozen=True, slots=True)
class Bounds:
    """An axis-aligned box of the plane, in metres: ``[x_min, x_max] x [y_min, y_max]``."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @classmethod
    def at(cls, x: float, y: float) -> Bounds:
        """The box of one point."""
        return cls(x, x, y, y)

    def including(self, x: float, y: float) -> Bounds:
        """The smallest box holding this one and ``(x, y)``."""
        return Bounds(
            min(self.x_min, x), max(self.x_max, x), min(self.y_min, y), max(self.y_max, y)
        )

    def grown(self, margin: float) -> Bounds:
        """The box widened by ``margin`` metres on every side."""
        return Bounds(
            self.x_min - margin, self.x_max + margin, self.y_min - margin, self.y_max + margin
        )


@dataclass(frozen=True, slots=True)
class SensorExtent:
    """Where the depth sensor was over a recording, from its pose sources alone."""

    sensor_frame: str
    """The depth messages' frame id (without a leading ``/``)."""
    range_max: float
    """The sensor's reach: the largest ``range_max`` of its first messages (depth
    images: evlog's 10 m; point clouds: ``inputs.cloud.range_max``); ``inf`` when they
    give none."""
    fixed: bool
    """A fixed sensor: no pose source, its own frame is the world."""
    positions: Mapping[str, Bounds]
    """Frame -> the box of the sensor's positions in it, for every frame above the
    sensor where it could be placed (its own frame for a fixed sensor)."""
    poses: Mapping[str, int] = field(default_factory=dict)
    """Frame -> how many positions :attr:`positions` holds in it."""
    tree: frozenset[str] = frozenset()
    """Every frame the pose sources named."""
    root: str | None = None
    """The root of the sensor's chain of frames at the end of the recording."""
    chain: tuple[str, ...] = ()
    """The frames above the sensor at the end of the recording, nearest first."""
    scan_matched: bool = False
    """The poses are estimated from the scans: the world frame is ``scan_match`` (or
    the one named), whatever map the recording holds."""
    observed_reach: float | None = None
    """How far the returns reach: :data:`~evlog.recording.reach.REACH_PERCENTILE` % of
    the finite returns of the depth messages read lie within it (metres); None when
    none was read (depth images, or no finite return)."""
    returns: int = 0
    """The finite returns :attr:`observed_reach` was measured on."""

    def world_frame(self, named: str | None, map_frame: str | None) -> str:
        """The world frame by the placer's rule (:func:`~evlog.recording.placer.world_frame_rule`).

        ``map_frame``: the map topic's (None when it is left out).
        """
        world, _ = world_frame_rule(
            self.sensor_frame,
            named=named,
            scan_matched=self.scan_matched,
            fixed=self.fixed,
            map_frame=(map_frame, "") if map_frame else None,
            holds_map=lambda: "map" in self.positions,
            root=lambda: self.root or self.sensor_frame,
        )
        return world

    def map_out_of_reach(self, map_frame: str, named: str | None) -> str | None:
        """Why a static map in ``map_frame`` cannot lie under the grid; None when it can.

        It can when the grid's frame is the map's: ``inputs.world_frame`` when named,
        else the map's frame when the sensor is placed in it. A fixed sensor keeps its
        map (its frame is the world, with no TF to say otherwise).
        """
        if self.fixed or not map_frame:
            return None
        if named:
            if named == map_frame:
                return None
            return f"it is in {map_frame!r}, and the grid in {named!r} (inputs.world_frame)"
        if map_frame in self.positions:
            return None
        if map_frame in self.tree:
            return (
                f"the depth sensor's frame {self.sensor_frame!r} is never placed in the map's "
                f"frame {map_frame!r} by TF"
            )
        root = self.root or self.sensor_frame
        return (
            f"its frame {map_frame!r} is not in the depth sensor's TF tree (no link joins "
            f"it to {self.sensor_frame!r}); the grid is in {root!r}, the root of the "
            "sensor's tree"
        )


class _Trajectory:
    """The state of the pass: the frame tree, the stamps to place, the boxes so far."""

    def __init__(self, sensor: str, timeout_ns: int) -> None:
        self.buffer = TransformBuffer()
        self.sensor = sensor
        self.timeout = timeout_ns
        self.chain: frozenset[str] = frozenset({sensor})
        self.parents: dict[str, str] = {}
        self.last_noted: dict[str, int] = {}
        self.pending: list[tuple[int, int]] = []
        """``(stamp, log time when noted)``, sorted by stamp."""
        self.boxes: dict[str, Bounds] = {}
        self.poses: Counter[str] = Counter()
        self.placed_up_to = -1
        """The latest stamp placed: older samples serve no pending stamp."""

    def link(self, parent: str, child: str, stamp: int, log_time: int, *, static: bool) -> None:
        """Note a link the buffer was given: the chain may change, its stamp is to place."""
        if self.parents.get(child) != parent:
            self.parents[child] = parent
            self.chain = frozenset([self.sensor, *self.buffer.ancestors(self.sensor)])
        if static or child not in self.chain:
            return
        last = self.last_noted.get(child)
        if last is not None and abs(stamp - last) < STEP_NS:
            return
        self.last_noted[child] = stamp
        bisect.insort(self.pending, (stamp, log_time))

    def place(self, log_time: int | None) -> None:
        """Place the sensor at the pending stamps that can be (all: ``log_time`` None)."""
        above = self.buffer.ancestors(self.sensor)
        done = 0
        for stamp, noted in self.pending:
            timed_out = log_time is None or log_time - noted >= self.timeout
            statuses = [self.buffer.status(frame, self.sensor, stamp) for frame in above]
            if PoseAvailability.WAIT in statuses and not timed_out:
                break
            done += 1
            for frame in above:
                placed = self.buffer.lookup(frame, self.sensor, stamp)
                if isinstance(placed, PoseAvailability):
                    continue
                x, y = placed.translation[0], placed.translation[1]
                box = self.boxes.get(frame)
                self.boxes[frame] = Bounds.at(x, y) if box is None else box.including(x, y)
                self.poses[frame] += 1
        if done:
            self.placed_up_to = self.pending[done - 1][0]
        del self.pending[:done]
        self.buffer.forget_before(self.pending[0][0] if self.pending else self.placed_up_to)


def _add(
    trajectory: _Trajectory, roles: RoleAssignment, message: RecordedMessage, base_frame: str
) -> None:
    topic, typename, log_time, msg = message
    buffer = trajectory.buffer
    if topic in roles.tf:
        static = topic.rstrip("/").endswith("tf_static")
        add_tf(buffer, msg, static=static)
        for stamped in msg.transforms:
            parent, child = frame_name(stamped.header.frame_id), frame_name(stamped.child_frame_id)
            trajectory.link(parent, child, stamp_ns(stamped.header.stamp), log_time, static=static)
        return
    try:
        add_pose(buffer, msg, typename, base_frame)
    except InvalidMessageError:
        return  # the frame assembler counts it
    child = frame_name(msg.child_frame_id) if typename.endswith("/Odometry") else ""
    parent = frame_name(msg.header.frame_id)
    trajectory.link(parent, child or base_frame, stamp_ns(msg.header.stamp), log_time, static=False)


def _depth_sensor(
    recording: Recording, roles: RoleAssignment, options: RecordingOptions
) -> tuple[str, float]:
    """The depth sensor's frame and reach, from the depth topic's first messages."""
    assert roles.depth is not None  # assign_roles guarantees a depth topic
    typename = recording.topics[roles.depth].typename
    laser = typename == LASER_SCAN
    # what the placer gives the beams of images and clouds, which carry no range_max
    other = options.cloud.range_max if typename == POINT_CLOUD else DEPTH_IMAGE_RANGE_M[1]
    frame, reach = "", 0.0
    first = recording.messages([roles.depth], undecodable=Counter())
    read = 0
    for recorded in itertools.islice(first, FIRST_DEPTH_MESSAGES):
        read += 1
        msg = recorded.message
        frame = frame or frame_name(msg.header.frame_id)
        limit = float(msg.range_max) if laser else other
        reach = max(reach, limit)  # a NaN limit is no reach: max keeps the first
        if frame and reach > 0.0:
            break
    if not frame and not laser:
        for topic in roles.camera_info:  # images without a frame id take their camera's
            info = recording.first_message(topic)
            if info is not None and info.message.header.frame_id:
                frame = frame_name(info.message.header.frame_id)
                break
    if not frame and not read and recording.damage:
        raise RecordingError(
            f"{recording.path}: the depth topic {roles.depth!r} has no message that can be "
            f"read: the file is damaged ({recording.damage})"
        )
    if not frame:
        raise RecordingError(
            f"{recording.path}: the depth topic {roles.depth!r} has no message with a frame "
            "id, so there is no sensor to choose the grid around; set grid.size and "
            "grid.origin, or grid.map_yaml"
        )
    return frame, reach if reach > 0.0 else math.inf


def _trajectory_of(
    sensor: str,
    recording: Recording,
    roles: RoleAssignment,
    options: RecordingOptions,
    returns: _Returns | None = None,
) -> _Trajectory:
    """``sensor``'s positions, placed by one pass over the pose topics.

    ``returns``: counts the depth topic's returns in the same pass (LaserScans, clouds).
    """
    measured = returns is not None and returns.typename in (LASER_SCAN, POINT_CLOUD)
    topics = [t for t in (*roles.tf, roles.pose, roles.depth if measured else None) if t]
    trajectory = _Trajectory(sensor, round(options.pose_timeout_s * 1e9))
    log_time = 0
    for count, message in enumerate(recording.messages(topics, undecodable=Counter()), 1):
        log_time = message.log_time_ns
        if message.topic == roles.depth and returns is not None:
            returns.add(log_time, message.message)
            continue
        _add(trajectory, roles, message, options.base_frame)
        if count % _EVALUATE_EVERY == 0:
            trajectory.place(log_time)
    trajectory.place(None)
    return trajectory


def _robot_below(buffer: TransformBuffer, sensor: str, options: RecordingOptions) -> str | None:
    """The robot frame a depth frame at the root of the tree stands for, or None.

    A point cloud already in the world frame (a projected scan, in ``odom``) has its
    beams start at the robot's base frame (:data:`~evlog.recording.placer.BASE_FRAMES`,
    then ``inputs.base_frame``), as the placer projects it.
    """
    if buffer.ancestors(sensor):
        return None
    frames = buffer.frames()
    return next(
        (
            base
            for base in (*BASE_FRAMES, options.base_frame)
            if base in frames and sensor in buffer.ancestors(base)
        ),
        None,
    )


def _scan_matched(
    sensor: str, reach: float, trajectory: ScanTrajectory, options: RecordingOptions
) -> SensorExtent:
    """The extent of a scan-matched trajectory, in its world frame."""
    world = options.world_frame or SCAN_MATCH
    xy = trajectory.poses[:, :2]
    bounds = (
        Bounds(float(xy[:, 0].min()), float(xy[:, 0].max()), float(xy[:, 1].min()),
               float(xy[:, 1].max()))
        if xy.size
        else Bounds.at(0.0, 0.0)
    )  # fmt: skip
    return SensorExtent(
        sensor,
        reach,
        fixed=False,
        positions={world: bounds},
        poses={world: max(len(xy), 1)},
        tree=frozenset({world}),
        root=world,
        chain=(world,),
        scan_matched=True,
    )


class _Returns:
    """The histogram of the depth topic's returns, read at most every REACH_STEP_NS."""

    def __init__(self, typename: str, options: RecordingOptions) -> None:
        self.typename = typename
        self.options = options
        self.histogram = ReachHistogram()
        self.last: int | None = None

    def add(self, log_time: int, msg: RosMessage) -> None:
        if self.last is not None and log_time - self.last < REACH_STEP_NS:
            return
        self.last = log_time
        try:
            if self.typename == LASER_SCAN:
                ranges = np.asarray(msg.ranges, dtype=np.float64)
                self.histogram.add(ranges, float(msg.range_min), float(msg.range_max))
            elif self.typename == POINT_CLOUD:
                beams = point_cloud_beams(msg, self.options.cloud)
                self.histogram.add(beams.ranges, beams.range_min, beams.range_max)
        except InvalidMessageError:
            return  # the frame assembler counts it

    def measured(self, extent: SensorExtent) -> SensorExtent:
        """``extent`` with the reach measured."""
        histogram = self.histogram
        return replace(extent, observed_reach=histogram.reach(), returns=histogram.returns)


def _depth_returns(recording: Recording, roles: RoleAssignment, returns: _Returns) -> None:
    """Read the depth topic alone into ``returns`` (a sensor with no pose pass)."""
    assert roles.depth is not None  # assign_roles guarantees a depth topic
    if returns.typename not in (LASER_SCAN, POINT_CLOUD):
        return
    for message in recording.messages([roles.depth], undecodable=Counter()):
        returns.add(message.log_time_ns, message.message)


def sensor_extent(
    recording: Recording,
    options: RecordingOptions,
    roles: RoleAssignment | None = None,
) -> SensorExtent:
    """The extent of the depth sensor's positions over ``recording``, in every frame above it.

    Reads the depth topic's first messages and the pose topics (:attr:`RoleAssignment.tf`
    and the pose topic), nothing else, into a
    :class:`~evlog.recording.transforms.TransformBuffer` as the placer does. The sensor's
    frame is placed at the stamps of its chain's timed links (each at most every
    :data:`STEP_NS`: a robot at 2 m/s moves 4 cm in that time), once every link has a
    sample at or after the stamp or ``sync.pose_timeout`` of log time has passed; its
    position is kept in every frame above it, so that the world frame is chosen at the
    end (:meth:`SensorExtent.world_frame`). A fixed sensor is at the origin of its own
    frame; a scan-matched one where its estimated trajectory puts it. Samples older than
    the oldest stamp still to place are forgotten. Messages that do not decode are
    skipped (the frame assembler counts them); a damaged recording gives the extent of
    what is read.

    Raises:
        RecordingError: the roles cannot be assigned (:func:`assign_roles`), or no depth
            message names its frame.

    """
    roles = roles if roles is not None else assign_roles(recording, options)
    sensor, reach = _depth_sensor(recording, roles, options)
    assert roles.depth is not None  # assign_roles guarantees a depth topic
    returns = _Returns(recording.topics[roles.depth].typename, options)
    if roles.fixed_sensor or roles.scan_match:
        _depth_returns(recording, roles, returns)
    if roles.fixed_sensor:
        extent = SensorExtent(
            sensor,
            reach,
            fixed=True,
            positions={sensor: Bounds.at(0.0, 0.0)},
            poses={sensor: 1},
            tree=frozenset({sensor}),
        )
        return returns.measured(extent)
    if roles.scan_match:
        estimated = scan_trajectory(recording, roles.depth, options)
        return returns.measured(_scan_matched(sensor, reach, estimated, options))
    trajectory = _trajectory_of(sensor, recording, roles, options, returns)
    robot = _robot_below(trajectory.buffer, sensor, options)
    if robot is not None:  # a cloud in the world frame: its beams start at the robot
        sensor, trajectory = robot, _trajectory_of(robot, recording, roles, options)
        returns = _Returns(LASER_SCAN, options)  # its ranges are from the world's origin
    extent = SensorExtent(
        sensor,
        reach,
        fixed=False,
        positions=dict(trajectory.boxes),
        poses=dict(trajectory.poses),
        tree=frozenset(trajectory.buffer.frames()),
        root=trajectory.buffer.root_of(sensor),
        chain=tuple(trajectory.buffer.ancestors(sensor)),
    )
    return returns.measured(extent)
