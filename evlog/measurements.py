"""What a frame holds once a recording has been read: plain measurements, no messages.

The contract between :mod:`evlog.recording` and :mod:`evlog.sensors`: metres, radians
(REP 103), integer nanoseconds, ``float64`` unless said; planar, in the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "DepthScan",
    "Frame",
    "FrameIssues",
    "GridGeometry",
    "HumanDetections",
    "Pose2D",
    "SoundSources",
    "StaticMap",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Pose2D:
    """A planar pose: position ``(x, y)`` and heading ``yaw`` of a frame in its parent."""

    x: float
    y: float
    yaw: float

    def compose(self, child: Pose2D) -> Pose2D:
        """The pose of ``child`` (given in this pose's frame) in this pose's parent."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(
            self.x + c * child.x - s * child.y,
            self.y + s * child.x + c * child.y,
            wrap_angle(self.yaw + child.yaw),
        )

    def inverse(self) -> Pose2D:
        """The parent's pose in this frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.yaw))

    def to_parent(self, points: FloatArray) -> FloatArray:
        """Points ``(k, 2)`` given in this frame, expressed in the parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rotation = np.array([[c, -s], [s, c]])
        moved: FloatArray = np.asarray(points, dtype=np.float64) @ rotation.T + (self.x, self.y)
        return moved


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped into ``(-pi, pi]``."""
    wrapped = math.remainder(angle, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True, slots=True)
class GridGeometry:
    """Where the grid lies in the world: the ``nav_msgs/OccupancyGrid`` convention.

    Cell ``(row, col)`` covers ``x`` in ``origin_x + [col, col + 1) * resolution`` and
    ``y`` in ``origin_y + [row, row + 1) * resolution``: rows follow ``y``, columns
    follow ``x``, row-major storage. The grid is axis-aligned with the world frame.
    """

    rows: int
    cols: int
    resolution: float
    origin_x: float = 0.0
    origin_y: float = 0.0

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    def cell_centres(self) -> tuple[FloatArray, FloatArray]:
        """The centres' coordinates: ``xs`` of shape ``(cols,)`` and ``ys`` of ``(rows,)``."""
        xs = self.origin_x + (np.arange(self.cols, dtype=np.float64) + 0.5) * self.resolution
        ys = self.origin_y + (np.arange(self.rows, dtype=np.float64) + 0.5) * self.resolution
        return xs, ys

    def cell_of(self, x: float, y: float) -> tuple[int, int] | None:
        """The ``(row, col)`` holding world point ``(x, y)``, or None outside the grid."""
        col = math.floor((x - self.origin_x) / self.resolution)
        row = math.floor((y - self.origin_y) / self.resolution)
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return row, col
        return None

    def centre_of(self, row: int, col: int) -> tuple[float, float]:
        """The world coordinates of the centre of cell ``(row, col)``."""
        return (
            self.origin_x + (col + 0.5) * self.resolution,
            self.origin_y + (row + 0.5) * self.resolution,
        )


@dataclass(frozen=True, slots=True)
class StaticMap:
    """A prior map of purely static structure (walls, furniture) on the grid."""

    geometry: GridGeometry
    occupied: NDArray[np.bool_]
    """``(rows, cols)`` True where the map holds an obstacle."""


@dataclass(frozen=True, slots=True)
class DepthScan:
    """One depth measurement as planar beams, in the depth sensor's frame.

    A laser scan gives its beams directly; a depth image is reduced to one beam per
    column by its adapter. ``ranges`` are raw: NaN, infinite, negative or
    out-of-limits readings are kept and left to the sensor model (which makes the
    cells asking them vacuous, or counts them as no return, per the spec).
    """

    pose: Pose2D
    """The sensor's pose in the world frame at the frame's stamp."""
    angles: FloatArray
    """``(n,)`` beam bearings in the sensor frame, strictly increasing."""
    ranges: FloatArray
    """``(n,)`` measured ranges in metres, as recorded."""
    range_min: float
    range_max: float
    angle_min: float
    """Start of the field of view in the sensor frame (the scan's ``angle_min``)."""
    angle_max: float
    """End of the field of view in the sensor frame (the scan's ``angle_max``)."""
    clear_to: FloatArray | None = None
    """``(n,)`` or None: per beam with no return, how far its line of sight is known to
    be clear, metres: free up to it, unknown beyond (a cloud's bin whose points all lie
    outside the height band: clear to the nearest of them). ``+inf``: no limit but
    ``max_range`` (REP 117's no return). Read for no-return beams only; None: every
    no-return beam is clear to ``max_range``."""


@dataclass(frozen=True, slots=True)
class HumanDetections:
    """People seen by the video detector in this frame, placed in the world frame."""

    positions: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    """``(k, 2)`` world ``(x, y)`` of each detected person; ``k = 0``: nobody seen."""


@dataclass(frozen=True, slots=True)
class SoundSources:
    """Sound-source localization results of this frame: bearings only."""

    pose: Pose2D
    """The microphone array's pose in the world frame at the frame's stamp."""
    bearings: FloatArray
    """``(k,)`` azimuths in the array's frame."""
    energies: FloatArray
    """``(k,)`` detection strengths in ``[0, 1]`` (ODAS energy or activity, HARK power
    normalised); the audio model keeps those at least ``audio.min_energy``."""


@dataclass(frozen=True, slots=True)
class FrameIssues:
    """What reading the recording found wrong around one frame (all counted, none fatal).

    The run's totals, by topic and reason, are in the reading statistics
    (:class:`~evlog.recording.ReadingStats`); these are the ones that belong to
    this frame, for its row of ``frames.csv`` and its ``/evlog/frame_stats``.
    """

    detections_dropped: int = 0
    """Detections of the frame's detection message left out: a non-finite position,
    no pose for their frame, or (2D) no camera info or depth along their bearing."""
    sound_sources_dropped: int = 0
    """Sources of the frame's sound message left out: a direction of zero or
    non-finite length, a non-finite energy, or no pose for the array."""
    skipped_before: int = 0
    """Depth messages skipped (no frame made) since the previous frame."""
    time_gap: bool = False
    """More than ``sync.max_gap`` seconds since the previous frame's stamp."""
    pose_jump: bool = False
    """The depth sensor moved faster than ``sync.max_speed`` since the previous frame."""


@dataclass(frozen=True, slots=True)
class Frame:
    """One synchronized frame: opened by a depth message, at its header stamp."""

    index: int
    stamp_ns: int
    depth: DepthScan
    humans: HumanDetections
    sound: SoundSources | None
    """None: no sound-localization message within the sync tolerance (silence)."""
    issues: FrameIssues = field(default_factory=FrameIssues)

    @property
    def stamp(self) -> float:
        """The stamp in seconds."""
        return self.stamp_ns * 1e-9
