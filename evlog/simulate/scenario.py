"""A simulation scenario as typed, immutable records, checked when read (:mod:`.scenario_file`).

Units are :mod:`evlog.measurements`'; scenario times are seconds from frame 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from evlog.measurements import GridGeometry

__all__ = [
    "AgentSpec",
    "DepthCameraSpec",
    "DepthSpec",
    "DetectorSpec",
    "GroundTruthSpec",
    "Interval",
    "LaserSpec",
    "MapSpec",
    "Mount",
    "PointCloudSpec",
    "Pose2DKey",
    "Rect",
    "RobotSpec",
    "Scenario",
    "SoundSpec",
    "TimingSpec",
    "Waypoint",
]


@dataclass(frozen=True, slots=True)
class Interval:
    """A closed range ``[low, high]`` (seconds, or a unitless draw range)."""

    low: float
    high: float


@dataclass(frozen=True, slots=True)
class TimingSpec:
    """When the frames are: frame ``k`` is taken at ``start_ns + k / rate`` seconds."""

    rate: float
    """Frames per second."""
    frames: int
    start_ns: int
    """The true time of frame 0, nanoseconds since the epoch (fixed: no wall clock)."""
    stamp_jitter: float
    """Standard deviation (s) of a header stamp around its frame's true time; draws
    are clipped to three deviations."""

    def frame_time(self, index: int) -> float:
        """Seconds from frame 0 to frame ``index``."""
        return index / self.rate

    def frame_stamp_ns(self, index: int) -> int:
        """The true time of frame ``index`` in nanoseconds since the epoch."""
        return self.start_ns + round(index * 1e9 / self.rate)

    @property
    def duration(self) -> float:
        """Seconds from frame 0 to the last frame."""
        return self.frame_time(self.frames - 1)


@dataclass(frozen=True, slots=True)
class Rect:
    """An axis-aligned rectangle of obstacle in the world frame (metres).

    It is both the geometry the depth sensors see (its faces stop the beams) and the
    footprint on the grid (the cells whose centre lies inside it, edges included).
    """

    x_min: float
    y_min: float
    x_max: float
    y_max: float


@dataclass(frozen=True, slots=True)
class MapSpec:
    """The static map: the grid and the purely static structure on it."""

    geometry: GridGeometry
    frame_id: str
    topic: str
    obstacles: tuple[Rect, ...]


@dataclass(frozen=True, slots=True)
class Pose2DKey:
    """A key pose of the robot's trajectory: at time ``t`` (s) it is at ``(x, y, yaw)``."""

    t: float
    x: float
    y: float
    yaw: float


@dataclass(frozen=True, slots=True)
class RobotSpec:
    """The robot: its trajectory (linear between key poses, held before and after)."""

    frame_id: str
    """Its body frame, e.g. ``base_link``."""
    odom_frame_id: str | None
    """None: ``/tf`` holds ``map -> base_link``; else ``map -> odom -> base_link``
    with a fixed ``map -> odom`` (the localization's correction) at ``odom_offset``."""
    odom_offset: Pose2DKey
    """The ``map -> odom`` transform (its ``t`` unused)."""
    poses: tuple[Pose2DKey, ...]
    tf_rate: float
    """Rate (Hz) of ``/tf``; it starts one period before frame 0 and ends one after
    the last frame, so every jittered stamp can be interpolated."""


@dataclass(frozen=True, slots=True)
class Waypoint:
    """Where an agent is at time ``t`` (s): it walks straight between waypoints."""

    t: float
    x: float
    y: float


@dataclass(frozen=True, slots=True)
class AgentSpec:
    """A person or a moving object: a vertical cylinder following its waypoints.

    Before its first waypoint an agent stands at it (it has been there all along),
    after the last one it stays at the last.
    """

    name: str
    kind: Literal["human", "object"]
    radius: float
    """Radius (m) of the disc the depth sensors see; on the grid the agent takes
    the cells whose centre lies in the disc, and always the cell of its centre."""
    height: float
    path: tuple[Waypoint, ...]
    talking: tuple[Interval, ...]
    """Half-open intervals ``[low, high)`` (s) during which a person talks."""

    def talks_at(self, t: float) -> bool:
        """Whether the agent is talking at time ``t``."""
        return any(span.low <= t < span.high for span in self.talking)


@dataclass(frozen=True, slots=True)
class Mount:
    """A sensor's pose on the robot, in the robot's body frame."""

    x: float
    y: float
    z: float
    yaw: float


@dataclass(frozen=True, slots=True)
class LaserSpec:
    """A planar laser scanner publishing ``sensor_msgs/msg/LaserScan``.

    Beams are evenly spread over ``[-fov/2, +fov/2]`` around the sensor's x axis.
    """

    topic: str
    frame_id: str
    mount: Mount
    fov: float
    beams: int
    range_min: float
    range_max: float
    range_noise: float
    """Standard deviation (m) of Gaussian range noise on every return."""
    dropout: float
    """Probability that a beam returns nothing (+inf) whatever is in front of it."""
    latency: Interval
    """Log time minus header stamp (s), drawn uniformly per message."""
    kind: Literal["laser_scan"] = "laser_scan"

    @property
    def angle_increment(self) -> float:
        """Angle between neighbouring beams."""
        return self.fov / (self.beams - 1)


@dataclass(frozen=True, slots=True)
class DepthCameraSpec:
    """A depth camera publishing ``sensor_msgs/msg/Image`` and ``CameraInfo``.

    A pinhole camera without distortion, looking along the mount's x axis, whose
    images are stamped in an optical frame (z forward, x right, y down) that is the
    child of ``frame_id`` on ``/tf_static``. The world is planar and its walls and
    people are taller than the image: every row of a column holds the same depth.
    """

    topic: str
    info_topic: str
    frame_id: str
    optical_frame_id: str
    mount: Mount
    fov: float
    """Horizontal opening."""
    width: int
    height: int
    encoding: Literal["16UC1", "32FC1"]
    range_min: float
    range_max: float
    """Beyond it (or with no return) a pixel holds 0 (16UC1) or NaN (32FC1)."""
    range_noise: float
    dropout: float
    latency: Interval
    kind: Literal["depth_image"] = "depth_image"

    @property
    def focal_length(self) -> float:
        """``fx = fy`` in pixels: ``width / 2 / tan(fov / 2)``."""
        return self.width / 2.0 / math.tan(self.fov / 2.0)


@dataclass(frozen=True, slots=True)
class PointCloudSpec:
    """A multi-layer lidar publishing ``sensor_msgs/msg/PointCloud2``.

    ``beams`` bearings evenly spread over the field of view, each at the centre of
    its share of it (``-fov/2 + (k + 1/2) fov / beams``), so that the beams of a
    45 degree, 180 beam lidar fall in the middle of evlog's 0.25 degree bins. Each
    beam's hit is a point at every height of ``layers`` (metres in the sensor's
    frame: the world is planar, its walls and people taller than the layers), plus,
    with ``floor``, a point on the floor (at ``-mount.z``) 1.5 m out, where the hit
    lies farther. The cloud is organized (a row per layer, the floor last),
    FLOAT32 ``x, y, z`` and an ``intensity``; no return or a dropout is a NaN point.
    """

    topic: str
    frame_id: str
    mount: Mount
    fov: float
    beams: int
    range_min: float
    range_max: float
    range_noise: float
    dropout: float
    latency: Interval
    layers: tuple[float, ...]
    floor: bool
    kind: Literal["point_cloud"] = "point_cloud"

    @property
    def bearings(self) -> tuple[float, ...]:
        """The beams' bearings in the sensor frame."""
        share = self.fov / self.beams
        return tuple(-self.fov / 2 + (k + 0.5) * share for k in range(self.beams))


DepthSpec = LaserSpec | DepthCameraSpec | PointCloudSpec


@dataclass(frozen=True, slots=True)
class DetectorSpec:
    """A person detector on the video.

    ``detection3d`` publishes ``vision_msgs/msg/Detection3DArray`` with positions in
    the depth sensor's frame; ``detection2d`` (with a depth camera only) publishes
    ``Detection2DArray`` boxes in the camera's pixels, stamped like the image;
    ``people`` publishes ``people_msgs/msg/People`` (a people tracker) in the depth
    sensor's frame; ``position_measurements`` publishes
    ``people_msgs/msg/PositionMeasurementArray`` (leg_detector) in the map frame. A
    person is seen when its centre is within ``fov`` and ``range_max`` and the line
    of sight to it reaches it first.
    """

    kind: Literal["detection3d", "detection2d", "people", "position_measurements"]
    topic: str
    fov: float
    range_max: float
    miss: float
    """Probability that a visible person is not reported."""
    false_alarms: float
    """Mean number of false detections per frame (Poisson), on whatever the depth
    sensor sees at a random bearing in the field of view."""
    position_noise: float
    """Standard deviation (m) of Gaussian noise on each coordinate of a position."""
    latency: Interval
    class_id: str


@dataclass(frozen=True, slots=True)
class SoundSpec:
    """Sound-source localization publishing ``odas_ros_msgs/msg/OdasSslArrayStamped``.

    Every message holds ``candidates`` sources, as ODAS's SSL does: first one per
    talking person (unless missed) and per false alarm, with an energy ``E`` drawn in
    ``energy``; the remaining slots are faint directions with ``E`` in
    ``[0, faint_energy]``. Directions are unit vectors in the array's frame, with the
    elevation of the person's mouth (at 0.93 of its height).
    """

    topic: str
    frame_id: str
    mount: Mount
    bearing_noise: float
    """Standard deviation (rad) of Gaussian noise on the azimuth."""
    miss: float
    energy: Interval
    candidates: int
    faint_energy: float
    false_alarms: float
    """Mean number of loud false directions per frame (Poisson), at random azimuths."""
    latency: Interval


@dataclass(frozen=True, slots=True)
class GroundTruthSpec:
    """The ground-truth topic and the definition of "static".

    An agent is static at time ``t`` when it has stayed within ``motion_tolerance``
    of its position at ``t`` during all of ``[t - static_after, t]``.
    """

    topic: str
    static_after: float
    motion_tolerance: float


@dataclass(frozen=True, slots=True)
class Scenario:
    """Everything ``evlog simulate`` needs to write one recording."""

    name: str
    description: str
    seed: int
    timing: TimingSpec
    map: MapSpec
    robot: RobotSpec
    agents: tuple[AgentSpec, ...]
    depth: DepthSpec
    detector: DetectorSpec | None
    sound: SoundSpec | None
    ground_truth: GroundTruthSpec
