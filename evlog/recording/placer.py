"""Placing a synchronized frame's readings in the world frame, and choosing that frame.

The Placer holds the TF tree, the cameras' intrinsics and the world frame, and turns
a :class:`~evlog.recording.pairing.Pairing` into placed readings; what it cannot
place is counted. The rules (interpolated poses, 2D detections, the world frame):
docs/recordings.md#frames-and-clocks.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, NamedTuple, NoReturn

import numpy as np
from numpy.typing import NDArray

from evlog.errors import RecordingError
from evlog.measurements import DepthScan, FrameIssues, HumanDetections, Pose2D, SoundSources
from evlog.recording import detections as det
from evlog.recording._common import InvalidMessageError
from evlog.recording.clocks import describe_apart, link_name
from evlog.recording.depth import (
    BeamReading,
    PinholeCamera,
    depth_image_beams,
    laser_scan_beams,
    nan_as_no_return,
)
from evlog.recording.dropouts import DropoutRule
from evlog.recording.point_cloud import CloudPlacement, cloud_scan
from evlog.recording.poses import add_pose, add_tf, frame_name, timed_links
from evlog.recording.roles import LASER_SCAN, POINT_CLOUD
from evlog.recording.scan_poses import SCAN_MATCH
from evlog.recording.stream_checks import MotionChecks
from evlog.recording.transforms import PoseAvailability, Transform, TransformBuffer
from evlog.ros.message_types import RosMessage

if TYPE_CHECKING:
    from collections.abc import Callable

    from evlog.recording.clocks import Clocks
    from evlog.recording.options import RecordingOptions
    from evlog.recording.pairing import Pairing
    from evlog.recording.reading_stats import ReadingStats
    from evlog.recording.roles import RoleAssignment
    from evlog.recording.scan_poses import ScanTrajectory

__all__ = ["BASE_FRAMES", "DEPTH_IMAGE_RANGE_M", "PlacedReadings", "Placer", "world_frame_rule"]

_log = logging.getLogger(__name__)

BASE_FRAMES = ("base_footprint",)
"""Frames on the ground under the robot (REP 120), tried before ``inputs.base_frame``
as the level frame a point cloud is projected in."""

DEPTH_IMAGE_RANGE_M = (0.1, 10.0)
"""``range_min`` / ``range_max`` given to depth-image beams (images carry none)."""


@dataclass(frozen=True, slots=True)
class PlacedReadings:
    """A frame's readings in the world frame, and what was lost placing them."""

    depth: DepthScan
    humans: HumanDetections
    sound: SoundSources | None
    issues: FrameIssues
    """Detections and sources dropped, time gap and pose jump (``skipped_before`` is
    the composer's, :mod:`evlog.recording.frames`)."""


class _OffClockLink(NamedTuple):
    """A TF link on another clock between the depth sensor and the world frame."""

    parent: str
    child: str
    apart: int
    """Its offset from the depth's clock, in nanoseconds (negative: behind)."""
    below: str
    """The frame nearest the world the sensor reaches without crossing the link."""


def _count_bad_ranges(
    stats: ReadingStats, topic: str, beams: BeamReading, *, nan_is_invalid: bool
) -> None:
    ranges = beams.ranges
    nan = int(np.isnan(ranges).sum())
    stats.beams[topic] += ranges.size
    stats.nan_ranges[topic] += nan
    with np.errstate(invalid="ignore"):
        counts = {
            "NaN range": nan if nan_is_invalid else 0,
            "negative range": int((ranges < 0).sum()),
            "range below range_min": int(((ranges >= 0) & (ranges < beams.range_min)).sum()),
        }
    for reason, n in counts.items():
        if n:
            stats.bad(topic, reason, n)


def world_frame_rule(
    sensor_frame: str,
    *,
    named: str | None,
    scan_matched: bool,
    fixed: bool,
    map_frame: tuple[str, str | None] | None,
    holds_map: Callable[[], bool],
    root: Callable[[], str],
    left_out_map: str | None = None,
) -> tuple[str, str]:
    """The world frame and why, before a TF link on another clock moves it below.

    The rule: docs/recordings.md#the-world-frame. ``map_frame``: the map topic's frame
    and topic (None when there is none or it is left out); ``holds_map``: whether TF
    joins ``map`` to ``sensor_frame``; ``root``: the root of the sensor's chain.
    """
    if named:
        return named, "named by inputs.world_frame"
    if scan_matched:
        return SCAN_MATCH, "the depth sensor's frame at its first scan (poses from scan matching)"
    if fixed:
        return sensor_frame, "the depth sensor's own frame (a fixed sensor)"
    if map_frame is not None:
        return map_frame[0], f"the frame of the map topic {map_frame[1]}"
    if holds_map():
        return "map", "the TF tree holds 'map'"
    why = f"(the map topic {left_out_map} is left out)" if left_out_map else "(no map frame)"
    return root(), f"the root of the depth sensor's TF chain {why}"


class Placer:
    """The TF tree, the cameras and the world frame, between two frames."""

    def __init__(
        self,
        options: RecordingOptions,
        roles: RoleAssignment,
        stats: ReadingStats,
        map_frame: str | None,
        clocks: Clocks,
        trajectory: ScanTrajectory | None = None,
    ) -> None:
        self.options = options
        self.trajectory = trajectory
        """The depth sensor's poses estimated from its scans (``roles.scan_match``)."""
        self.roles = roles
        self.stats = stats
        self.map_frame = map_frame
        self.clocks = clocks
        self.buffer = TransformBuffer()
        self.cameras: dict[str, PinholeCamera] = {}
        self.world: str | None = None
        self.checks = MotionChecks(options)
        self.dropouts = DropoutRule(options.inf_is, roles.fixed_sensor, stats.dropouts)
        self._borrowed: set[str] = set()
        """Frames whose camera info is another frame's (logged once each)."""
        self.cloud_depth = False
        """The depth topic is a point cloud (projected from a level frame, by TF)."""
        self._level: dict[str, str] = {}
        """Cloud frame -> the level frame its points are projected in (chosen once)."""

    # -- what placement is built from -------------------------------------------------

    def topics(self) -> list[str]:
        """The topics it takes (the pose sources, then the cameras), in role order."""
        roles = self.roles
        return [t for t in (roles.pose, *roles.tf, *roles.camera_info) if t]

    def add(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> None:
        """Take one message of :meth:`topics`: TF, a pose, a camera's intrinsics.

        Raises:
            InvalidMessageError: the pose is not a rigid transform, or the camera info
                has no focal length.

        """
        roles = self.roles
        if topic in roles.tf:
            static = topic.rstrip("/").endswith("tf_static")
            bad = add_tf(self.buffer, msg, static=static)
            if bad:
                self.stats.bad(topic, "bad transform", bad)
            if not static:
                self._observe_links(msg, typename, log_time)
        elif topic == roles.pose:
            add_pose(self.buffer, msg, typename, self.options.base_frame)
            self._observe_links(msg, typename, log_time)
        elif topic in roles.camera_info:
            camera = PinholeCamera.from_msg(msg)
            self.cameras[frame_name(camera.frame_id)] = camera

    def _observe_links(self, msg: RosMessage, typename: str, log_time: int) -> None:
        """Measure the clock of each timed link of a pose or TF message.

        A link on another clock than the depth's keeps only its newest sample: it
        cannot be interpolated at the frames' stamps, and must not pile up.
        """
        for parent, child, stamp in timed_links(msg, typename, self.options.base_frame):
            name = link_name(parent, child)
            self.clocks.observe(name, stamp, log_time)
            if self.clocks.apart(name) is not None:
                self.buffer.keep_newest(child)

    def forget(self, keep_from: int | None, horizon_ns: int) -> None:
        """Drop the pose samples no frame to come needs: memory stays bounded.

        Those before ``keep_from`` (None: not known yet), and each link's more than
        ``horizon_ns`` older than its newest.
        """
        if keep_from is not None:
            self.buffer.forget_before(keep_from)
        self.buffer.forget_older_than(horizon_ns)

    # -- where things are ---------------------------------------------------------------

    def _world(self, frame: str) -> str:
        if self.world is None:
            self._choose_world(frame_name(frame))
        assert self.world is not None  # _choose_world sets it or raises
        return self.world

    def _choose_world(self, frame: str) -> None:
        """Name the world frame once, with why; ``frame``: the depth sensor's."""
        named = self.options.world_frame
        left_out = self.roles.left_out_map
        world, why = world_frame_rule(
            frame,
            named=named,
            scan_matched=self.trajectory is not None,
            fixed=self.roles.fixed_sensor,
            map_frame=(self.map_frame, self.roles.map) if self.map_frame else None,
            holds_map=lambda: self.buffer.links_between("map", frame) is not None,
            root=lambda: self.buffer.root_of(frame),
            left_out_map=left_out,
        )
        broken = self._other_clock(world, frame)
        if broken is not None:
            if named:
                self._world_frame_error(broken)
            link = self._link_on_other_clock(broken)
            why = f"below {link}; {world!r} would have been the world frame: {why}"
            world = broken.below
        self.world = world
        _log.debug("world frame %r: %s", world, why)
        self.stats.world_frame, self.stats.world_why = world, why
        self.stats.notes.append(f"world frame {world!r}: {why}")
        self.stats.notes += self.clocks.notes(round(self.options.reorder_window_s * 1e9))

    def _link_on_other_clock(self, broken: _OffClockLink) -> str:
        depth = self.roles.depth or "the depth"
        bound = self.clocks.bound_ns * 1e-9
        return (
            f"the TF link {broken.parent} -> {broken.child}, stamped on another clock (its "
            f"stamps {describe_apart(broken.apart, depth)}, more than sync.reorder_window + "
            f"sync.pose_timeout = {bound:g} s apart)"
        )

    def _other_clock(self, world: str, frame: str) -> _OffClockLink | None:
        """The link between ``frame`` and ``world`` on another clock nearest the sensor.

        None when no timed link between them is on another clock than the depth's.
        """
        if self.roles.fixed_sensor or self.trajectory is not None:
            return None
        sides = self.buffer.links_between(world, frame)
        if sides is None:
            return None
        up, down = sides
        # from the sensor up to the common ancestor, then down to the world frame
        for (parent, child, timed), below in [
            *((link, link[1]) for link in up),
            *((link, link[0]) for link in reversed(down)),
        ]:
            apart = self.clocks.apart(link_name(parent, child)) if timed else None
            if apart is not None:
                return _OffClockLink(parent, child, apart, below)
        return None

    def pose_ready(self, frame_id: str, stamp_ns: int) -> bool:
        """Whether the pose of ``frame_id`` at ``stamp_ns`` is decided now (else: wait).

        A fixed sensor's always is, and a pose through a link on another clock is
        decided now (it will not come).
        """
        if self.roles.fixed_sensor or self.trajectory is not None:
            return True
        frame = frame_name(frame_id)
        world = self._world(frame)
        if self.cloud_depth:
            frame = self._deeper(frame, self._level_frame(frame))
        if self._other_clock(world, frame) is not None:
            return True
        return self.buffer.status(world, frame, stamp_ns) is not PoseAvailability.WAIT

    def _level_frame(self, frame: str) -> str:
        """The level frame a cloud in ``frame`` is projected in (chosen once, said once).

        The first of :data:`BASE_FRAMES` and ``inputs.base_frame`` that TF joins to
        ``frame``, else the world frame.
        """
        known = self._level.get(frame)
        if known is not None:
            return known
        world = self._world(frame)
        frames = self.buffer.frames()
        level = next(
            (
                base
                for base in (*BASE_FRAMES, self.options.base_frame)
                if base in frames and self.buffer.links_between(base, frame) is not None
            ),
            world,
        )
        self._level[frame] = level
        if level in self.buffer.ancestors(frame) or level == frame:
            how = f"from the sensor's position, heights above {level!r} (the ground)"
        else:
            how = (
                f"from the origin of the robot frame {level!r}, heights above it: "
                f"a cloud in {frame!r} gives no sensor position"
            )
        note = f"{self.roles.depth}: clouds in {frame!r} are projected in {level!r} {how}"
        _log.debug("%s", note)
        self.stats.notes.append(note)
        return level

    def _deeper(self, frame: str, level: str) -> str:
        """Of a cloud's frame and its level frame, the one further from the world."""
        return frame if level in self.buffer.ancestors(frame) else level

    def _place(self, frame: str, stamp: int) -> Transform | PoseAvailability:
        if self.roles.fixed_sensor:
            self._world(frame)
            return Transform()
        if self.trajectory is not None:
            # every sensor rides with the depth sensor: no TF says otherwise
            self._world(frame)
            pose = self.trajectory.at(stamp)
            if pose is None:
                return (
                    PoseAvailability.BEFORE
                    if stamp < self.trajectory.stamps[0]
                    else PoseAvailability.AFTER
                )
            half = 0.5 * pose.yaw
            return Transform((pose.x, pose.y, 0.0), (0.0, 0.0, math.sin(half), math.cos(half)))
        frame = frame_name(frame)
        return self.buffer.lookup(self._world(frame), frame, stamp)

    def _sensor_pose(self, frame_id: str, stamp: int) -> Transform | PoseAvailability:
        """The depth sensor's pose; ``AFTER`` for one through a link on another clock."""
        if self.roles.fixed_sensor or self.trajectory is not None:
            return self._place(frame_id, stamp)
        frame = frame_name(frame_id)
        if self._other_clock(self._world(frame), frame) is not None:
            return PoseAvailability.AFTER
        return self._place(frame_id, stamp)

    def _refuse(self, pairing: Pairing, frame_id: str, placed: PoseAvailability) -> None:
        """Skip a frame whose sensor pose cannot be had, timing reasons with their ranges."""
        frame, stamp = frame_name(frame_id), pairing.stamp_ns
        world = self._world(frame)
        broken = self._other_clock(world, frame)
        failing = self.buffer.failing_link(world, frame, stamp)
        _log.debug(
            "%s: depth message at %.9f s not placed: pose of %r in %r %s%s",
            pairing.depth_topic, stamp * 1e-9, frame, world, placed.value,
            "" if failing is None
            else f" (link {failing[0]} -> {failing[1]} sampled at "
            f"{failing[2] * 1e-9:.3f}..{failing[3] * 1e-9:.3f} s)",
        )  # fmt: skip
        if broken is not None:
            if self.options.world_frame:
                self._world_frame_error(broken)
            span = (stamp, stamp) if failing is None else (failing[2], failing[3])
            self.stats.refuse(
                f"sensor pose: through {self._link_on_other_clock(broken)}",
                stamp,
                f"link {broken.parent} -> {broken.child} sampled at",
                span,
                f"inputs.world_frame: {broken.below} places them without it",
            )
            return
        if placed not in (PoseAvailability.BEFORE, PoseAvailability.AFTER) or failing is None:
            self.stats.skip(f"sensor pose: {self._why_not(placed, frame_id)}")
            return
        parent, child, first, last = failing
        lowest = self._lowest_timed(world, frame) == child
        if placed is PoseAvailability.AFTER and not pairing.final:
            setting = (
                f"sync.pose_timeout: how long a frame waits for a later pose sample, "
                f"{self.options.pose_timeout_s:g} s"
            )
        elif lowest:
            ends = "starts after" if placed is PoseAvailability.BEFORE else "ends before"
            setting = f"no setting: the recording's pose {ends} these frames"
        else:
            setting = f"inputs.world_frame: {child} places them without this link"
        self.stats.refuse(
            f"sensor pose: {placed.value}",
            stamp,
            f"pose {parent} -> {child} sampled at",
            (first, last),
            setting,
        )

    def _world_frame_error(self, broken: _OffClockLink) -> NoReturn:
        named = self.options.world_frame
        raise RecordingError(
            f"inputs.world_frame {named!r}: {self._link_on_other_clock(broken)}, joins the "
            f"depth sensor to {named!r}, so no frame can be placed in it; set "
            f"inputs.world_frame: {broken.below} "
            "(or leave it unset: evlog then falls back below the link itself)"
        )

    def _lowest_timed(self, world: str, frame: str) -> str | None:
        """The child frame of the timed link nearest to ``frame`` on its way to ``world``."""
        sides = self.buffer.links_between(world, frame)
        timed = [child for _, child, is_timed in (sides[0] if sides else []) if is_timed]
        return timed[0] if timed else None

    def _why_not(self, placed: PoseAvailability, frame: str) -> str:
        """Why a frame id cannot be placed; unconnected frames are named."""
        if placed is PoseAvailability.UNCONNECTED:
            frame = frame_name(frame)
            return f"{placed.value} ({frame!r} to {self._world(frame)!r})"
        return str(placed.value)

    # -- a frame's readings ---------------------------------------------------------------

    def _beams(self, pairing: Pairing) -> BeamReading:
        msg = pairing.depth
        if pairing.depth_type == LASER_SCAN:
            return laser_scan_beams(msg)
        if pairing.depth_type == POINT_CLOUD:  # a fixed sensor's, in its own frame
            beams, bins = cloud_scan(msg, self.options.cloud)
            self.stats.cloud_bins[pairing.depth_topic] += bins
            return beams
        camera = self._camera(msg.header.frame_id)
        if camera is None:
            raise InvalidMessageError("depth image without camera info")
        low, high = DEPTH_IMAGE_RANGE_M
        return depth_image_beams(msg, camera, self.options.depth_image_rows, low, high)

    def _camera(self, frame: str) -> PinholeCamera | None:
        camera = self.cameras.get(frame_name(frame))
        if camera is None and len(self.cameras) == 1:
            camera = next(iter(self.cameras.values()))
            if frame not in self._borrowed:
                self._borrowed.add(frame)
                _log.debug("no camera info of %r: %r's, the only one", frame, camera.frame_id)
        return camera

    def place(self, pairing: Pairing) -> PlacedReadings | None:
        """The readings of ``pairing`` in the world frame; None (counted) when it makes no frame."""
        stats, topic, stamp = self.stats, pairing.depth_topic, pairing.stamp_ns
        if (
            pairing.depth_type == POINT_CLOUD
            and not self.roles.fixed_sensor
            and not self.trajectory
        ):
            placed_cloud = self._cloud(pairing)
            if placed_cloud is None:
                return None
            beams, pose, planar = placed_cloud
        else:
            planar = False
            try:
                beams = self._beams(pairing)
            except InvalidMessageError as err:
                self._unusable(topic, stamp, err)
                return None
            placed = self._sensor_pose(beams.frame_id, stamp)
            if isinstance(placed, PoseAvailability):
                self._refuse(pairing, beams.frame_id, placed)
                return None
            pose = placed.planar(optical=beams.optical)
        nan_is_invalid = self.options.nan_is == "invalid"
        _count_bad_ranges(stats, topic, beams, nan_is_invalid=nan_is_invalid)
        if not nan_is_invalid:
            beams = nan_as_no_return(beams)
        if pairing.depth_type == LASER_SCAN or planar:  # a planar cloud is a scan
            beams = self.dropouts.apply(topic, beams, binned=planar)
        motion = self.checks.motion(stamp, pose)
        if motion.time_gap:
            stats.bad(topic, "time gap before the frame")
        if motion.pose_jump:
            stats.bad(topic, "pose jump")
        depth = DepthScan(
            pose,
            beams.angles,
            beams.ranges,
            beams.range_min,
            beams.range_max,
            beams.angle_min,
            beams.angle_max,
            beams.clear_to,
        )
        issues = FrameIssues(time_gap=motion.time_gap, pose_jump=motion.pose_jump)
        humans, issues = self._humans(pairing, depth, issues)
        sound, issues = self._sound(pairing, issues)
        return PlacedReadings(depth, humans, sound, issues)

    def _unusable(self, topic: str, stamp: int, err: InvalidMessageError) -> None:
        _log.debug("%s: depth message at %.9f s unusable: %s", topic, stamp * 1e-9, err.reason)
        self.stats.bad(topic, err.reason)
        self.stats.skip(f"unusable depth message ({err.reason})")

    def _cloud(self, pairing: Pairing) -> tuple[BeamReading, Pose2D, bool] | None:
        """A cloud's virtual scan, projected in its level frame, the scan's pose, planar.

        None (counted) when the cloud is unusable or its frame cannot be placed.
        """
        msg, topic, stamp = pairing.depth, pairing.depth_topic, pairing.stamp_ns
        frame = frame_name(str(msg.header.frame_id))
        level = self._level_frame(frame)
        placed = self._sensor_pose(level, stamp)
        if isinstance(placed, PoseAvailability):
            self._refuse(pairing, self._deeper(frame, level), placed)
            return None
        to_level = self.buffer.lookup(level, frame, stamp)
        if isinstance(to_level, PoseAvailability):
            self._refuse(pairing, frame, to_level)
            return None
        # a sensor below the level frame is where TF puts it; a cloud in a frame above
        # it (the world's: a projected scan) starts its beams at the robot frame's origin
        below = level in self.buffer.ancestors(frame)
        origin = (to_level.translation[0], to_level.translation[1]) if below else (0.0, 0.0)
        try:
            beams, bins = cloud_scan(
                msg, self.options.cloud, CloudPlacement(level, to_level, origin)
            )
        except InvalidMessageError as err:
            self._unusable(topic, stamp, err)
            return None
        tally = self.stats.cloud_bins[topic]
        tally += bins
        tally.level = level
        return beams, placed.planar().compose(Pose2D(origin[0], origin[1], 0.0)), bins.planar

    def _humans(
        self, pairing: Pairing, depth: DepthScan, issues: FrameIssues
    ) -> tuple[HumanDetections, FrameIssues]:
        near = pairing.humans
        if near is None:
            return HumanDetections(), issues
        found = near.item
        dropped = found.dropped
        placed = self._place(found.frame_id, found.stamp_ns)
        if isinstance(placed, PoseAvailability):
            _log.debug(
                "%s: no pose of %r at the detections' own stamp %.9f s (%s): placed with "
                "the frame's, at %.9f s",
                near.topic, found.frame_id, found.stamp_ns * 1e-9, placed.value,
                pairing.stamp_ns * 1e-9,
            )  # fmt: skip
            placed = self._place(found.frame_id, pairing.stamp_ns)
        if isinstance(placed, PoseAvailability):
            why = self._why_not(placed, found.frame_id)
            self.stats.bad(near.topic, f"detections dropped, pose: {why}")
            lost = len(found.points if isinstance(found, det.SpatialDetections) else found.pixels)
            return HumanDetections(), replace(issues, detections_dropped=dropped + lost)
        if isinstance(found, det.SpatialDetections):
            positions = placed.apply(found.points)[:, :2].copy()
        else:
            positions = self._from_pixels(near.topic, found, placed, depth)
            dropped += len(found.pixels) - len(positions)
        return HumanDetections(positions), replace(issues, detections_dropped=dropped)

    def _from_pixels(
        self, topic: str, found: det.CameraDetections, camera_pose: Transform, depth: DepthScan
    ) -> NDArray[np.float64]:
        camera = self._camera(found.frame_id)
        if camera is None:
            self.stats.bad(topic, "2D detections without camera info", len(found.pixels))
            return np.zeros((0, 2))
        pose = camera_pose.planar(optical=True)
        with np.errstate(invalid="ignore"):
            usable = (depth.ranges >= depth.range_min) & (depth.ranges <= depth.range_max)
        local = (
            np.stack([np.cos(depth.angles), np.sin(depth.angles)], axis=1)
            * np.where(usable, depth.ranges, np.nan)[:, None]
        )
        hits = depth.pose.to_parent(local)
        spacing = float(np.median(np.diff(depth.angles))) if depth.angles.size > 1 else 0.0
        tolerance = max(2.0 * abs(spacing), np.radians(1.0))
        positions = []
        for u in found.pixels[:, 0]:
            bearing = pose.yaw + float(camera.bearing(u))
            distance = det.range_along((pose.x, pose.y), bearing, hits, tolerance)
            if distance is None:
                self.stats.bad(topic, "2D detection without depth")
                continue
            positions.append(
                (pose.x + distance * np.cos(bearing), pose.y + distance * np.sin(bearing))
            )
        return np.asarray(positions, dtype=np.float64).reshape(-1, 2)

    def _sound(
        self, pairing: Pairing, issues: FrameIssues
    ) -> tuple[SoundSources | None, FrameIssues]:
        near = pairing.sound
        if near is None:
            return None, issues
        heard = near.item
        placed = self._place(heard.frame_id, pairing.stamp_ns)
        if isinstance(placed, PoseAvailability):
            why = self._why_not(placed, heard.frame_id)
            self.stats.bad(near.topic, f"sound dropped, pose: {why}")
            dropped = heard.dropped + len(heard.bearings)
            return None, replace(issues, sound_sources_dropped=dropped)
        sources = SoundSources(placed.planar(), heard.bearings, heard.energies)
        return sources, replace(issues, sound_sources_dropped=heard.dropped)
