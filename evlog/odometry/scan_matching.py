"""The sensor's motion from its own scans: point-to-line ICP against a local map of keyframes.

How it works and what it measures: docs/recordings.md#a-moving-sensor-with-no-pose.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import Pose2D, wrap_angle
from evlog.odometry._icp import align, cell_index, scan_normals

__all__ = ["MatchResult", "MatcherParams", "ScanMatcher", "scan_points"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class MatcherParams:
    """The scan matcher's constants (metres, radians, seconds)."""

    coarse_distance: float = 0.4
    """How far a point may be from its map point in the first round of alignment."""
    fine_distance: float = 0.12
    """The same in the second round, which starts where the first ended."""
    coarse_scale: float = 0.1
    """Geman-McClure scale of the first round's residuals."""
    fine_scale: float = 0.03
    """The same in the second round (a laser's range noise is about 1-3 cm)."""
    iterations: int = 30
    """Gauss-Newton steps per round at most."""
    keyframe_distance: float = 0.25
    """A scan becomes a keyframe once the sensor is this far from the last one, ..."""
    keyframe_angle: float = math.radians(10.0)
    """... or has turned this much (laser_scan_matcher's kf_dist_angular)."""
    keyframes: int = 6
    """Keyframes in the local map (the newest; older ones leave it)."""
    voxel: float = 0.05
    """The map keeps one point per square of this side (the newest); the scan matched
    against it, one per square of ``scan_voxel``."""
    scan_voxel: float = 0.05
    cell: float = 0.2
    """The side of the map's index cells (a point's candidates: the cells within the
    round's distance)."""
    normal_window: int = 3
    """Beams on each side a point's normal is fitted over, ..."""
    normal_radius: float = 0.2
    """... those at most this far from it."""
    min_matched: float = 0.25
    """A match holds when at least this share of the scan's points found a map point."""
    good_score: float = 0.5
    """A match from the motion model's guess that scores below this (the mean
    Geman-McClure weight of the scan's points in the second round) is tried again
    from other guesses: no motion, and turned by multiples of ``turn_step``."""
    turn_step: float = math.radians(8.0)
    """The turn between the other guesses (in-place turns accelerate fast)."""
    min_range: float = 0.3
    """Returns nearer than this are not matched: the robot's own body, a hand or a
    person at the sensor move with it, or hide the room; they say nothing of the
    motion."""
    prior: float = 0.01
    max_gap_s: float = 1.0
    """After a gap this long between scans, the motion model predicts no motion."""


def scan_points(
    angles: FloatArray, ranges: FloatArray, range_min: float, range_max: float
) -> FloatArray:
    """The scan's returns as points ``(k, 2)`` in the sensor frame, in beam order.

    A return is a finite range in ``[range_min, range_max)``: no-returns (NaN,
    ``+inf``, ``range_max``) and error codes below ``range_min`` are left out.
    """
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(ranges) & (ranges >= range_min) & (ranges < range_max)
    r, a = ranges[ok].astype(np.float64), angles[ok].astype(np.float64)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def _first_per_voxel(points: FloatArray, side: float) -> NDArray[np.intp]:
    """The index of the first point in each square of ``side`` metres, increasing."""
    if points.shape[0] == 0:
        return np.zeros(0, dtype=np.intp)
    voxels = np.floor(points / side).astype(np.int64)
    voxels -= voxels.min(axis=0)
    key = voxels[:, 0] * (int(voxels[:, 1].max()) + 1) + voxels[:, 1]
    _, first = np.unique(key, return_index=True)
    return np.sort(first)


def _as_pose(array: FloatArray) -> Pose2D:
    return Pose2D(float(array[0]), float(array[1]), wrap_angle(float(array[2])))


def _scaled(delta: Pose2D, factor: float) -> Pose2D:
    return Pose2D(delta.x * factor, delta.y * factor, delta.yaw * factor)


@dataclass(slots=True)
class _LocalMap:
    """The keyframes' points and normals in the world frame, with a cell index."""

    points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    normals: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    origin: tuple[float, float] = (0.0, 0.0)
    cols: int = 1
    rows: int = 1
    starts: NDArray[np.int64] = field(default_factory=lambda: np.zeros(2, dtype=np.int64))
    order: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))


@dataclass(frozen=True, slots=True)
class MatchResult:
    """One scan's pose and how well it matched."""

    pose: Pose2D
    """The sensor's pose in the world frame (the sensor's frame at the first scan)."""
    matched: float
    """The share of the scan's points paired with a map point (1 for the first scan)."""
    held: bool
    """Whether the match held; when not, ``pose`` is the motion model's prediction."""


class ScanMatcher:
    """The sensor's pose at each scan, from the scans alone.

    Feed the scans in stamp order (:meth:`match`). The world frame is the sensor's
    frame at the first scan. Each scan is aligned, from a constant-velocity guess,
    to a local map made of the last few keyframes (:class:`MatcherParams`), so
    that the error does not grow scan by scan while the sensor stays among them.
    """

    def __init__(self, params: MatcherParams | None = None) -> None:
        self.params = params or MatcherParams()
        self.pose = Pose2D(0.0, 0.0, 0.0)
        self._stamp_ns: int | None = None
        self._velocity = Pose2D(0.0, 0.0, 0.0)
        """The last motion between two scans, per second, in the sensor's frame."""
        self._keyframes: deque[tuple[FloatArray, FloatArray]] = deque(maxlen=self.params.keyframes)
        self._keyframe_pose = self.pose
        self._map = _LocalMap()
        self.keyframes_made = 0
        """Scans that became a keyframe (the first one included)."""
        self.scores: list[float] = []
        self.failed = 0
        """Scans whose match did not hold (placed with the motion model's guess)."""

    def match(
        self,
        stamp_ns: int,
        angles: FloatArray,
        ranges: FloatArray,
        range_min: float,
        range_max: float,
    ) -> MatchResult:
        """The sensor's pose at ``stamp_ns``, from its scan (bearings and ranges).

        The returns from ``max(range_min, MatcherParams.min_range)`` to
        ``range_max`` are matched (:func:`scan_points`).
        """
        p = self.params
        points = scan_points(angles, ranges, max(range_min, p.min_range), range_max)
        sparse = points[_first_per_voxel(points, p.scan_voxel)] if p.scan_voxel > 0 else points
        if self._stamp_ns is None:
            self._stamp_ns = stamp_ns
            self._add_keyframe(points)
            return MatchResult(self.pose, matched=1.0, held=True)
        dt = (stamp_ns - self._stamp_ns) * 1e-9
        if dt <= 0.0 or dt > p.max_gap_s:
            guess = self.pose
        else:
            guess = self.pose.compose(_scaled(self._velocity, dt))
        pose, matched, score = self._align(sparse, guess)
        self.scores.append(score)
        held = points.shape[0] > 0 and matched >= p.min_matched
        if not held:
            self.failed += 1
            pose = guess
        if 0.0 < dt <= p.max_gap_s:
            self._velocity = _scaled(self.pose.inverse().compose(pose), 1.0 / dt)
        self.pose, self._stamp_ns = pose, stamp_ns
        moved = self._keyframe_pose.inverse().compose(pose)
        if held and (
            math.hypot(moved.x, moved.y) >= p.keyframe_distance
            or abs(moved.yaw) >= p.keyframe_angle
        ):
            self._add_keyframe(points)
        return MatchResult(pose, matched=matched, held=held)

    def _align(self, points: FloatArray, guess: Pose2D) -> tuple[Pose2D, float, float]:
        """``(pose, matched share, score)`` from ``guess``, or from a better guess.

        When the match from ``guess`` scores low, the other guesses are tried too
        (:meth:`_other_guesses`), and the best score wins.
        """
        if points.shape[0] == 0 or self._map.points.shape[0] == 0:
            return guess, 0.0, 0.0
        best = self._align_from(points, guess)
        if best[2] >= self.params.good_score:
            return best
        for other in self._other_guesses(guess):
            found = self._align_from(points, other)
            if found[2] > best[2]:
                best = found
        return best

    def _other_guesses(self, guess: Pose2D) -> list[Pose2D]:
        turns = [k * self.params.turn_step for k in (1, -1, 2, -2, 3, -3)]
        return [self.pose, *(Pose2D(guess.x, guess.y, guess.yaw + turn) for turn in turns)]

    def _align_from(self, points: FloatArray, guess: Pose2D) -> tuple[Pose2D, float, float]:
        p, m = self.params, self._map
        start = np.array([guess.x, guess.y, guess.yaw])
        weight = 0.0
        for distance, scale in (
            (p.coarse_distance, p.coarse_scale),
            (p.fine_distance, p.fine_scale),
        ):
            start, matched, weight = align(
                points, m.points, m.normals, m.starts, m.order, m.origin[0], m.origin[1],
                p.cell, m.cols, m.rows, start, distance, scale, p.iterations, p.prior,
            )  # fmt: skip
        n = points.shape[0]
        return _as_pose(start), matched / n, weight / n

    def _add_keyframe(self, points: FloatArray) -> None:
        """Make the scan ``points``, placed at :attr:`pose`, the newest keyframe."""
        p = self.params
        normals = scan_normals(points, p.normal_window, p.normal_radius)
        ok = np.isfinite(normals[:, 0])
        c, s = math.cos(self.pose.yaw), math.sin(self.pose.yaw)
        rotation = np.array([[c, -s], [s, c]])
        world = points[ok] @ rotation.T + (self.pose.x, self.pose.y)
        self._keyframes.append((world, normals[ok] @ rotation.T))
        self._keyframe_pose = self.pose
        self.keyframes_made += 1
        self._rebuild()

    def _rebuild(self) -> None:
        """The local map from the keyframes: one point per voxel, the newest."""
        p = self.params
        points = np.concatenate([k[0] for k in reversed(self._keyframes)])
        normals = np.concatenate([k[1] for k in reversed(self._keyframes)])
        if points.shape[0] == 0:
            self._map = _LocalMap()
            return
        first = _first_per_voxel(points, p.voxel)
        points, normals = points[first], normals[first]
        cell = p.cell
        low = points.min(axis=0) - cell
        cols, rows = (np.floor((points.max(axis=0) + cell - low) / cell).astype(int) + 1).tolist()
        starts, order = cell_index(points, float(low[0]), float(low[1]), cell, cols, rows)
        self._map = _LocalMap(
            points, normals, (float(low[0]), float(low[1])), cols, rows, starts, order
        )
