"""Scans of simulated rooms, ray-cast from known poses: the scan matcher's ground truth."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

ROOM = np.array(
    [
        # outer walls of an L-shaped room (x, y pairs of each segment's ends)
        [-2.0, -2.0, 8.0, -2.0],
        [8.0, -2.0, 8.0, 6.0],
        [8.0, 6.0, 3.0, 6.0],
        [3.0, 6.0, 3.0, 2.0],
        [3.0, 2.0, -2.0, 2.0],
        [-2.0, 2.0, -2.0, -2.0],
        # a cupboard and a pillar: structure along both axes
        [0.5, -2.0, 0.5, -1.4],
        [0.5, -1.4, 1.5, -1.4],
        [1.5, -1.4, 1.5, -2.0],
        [5.0, 0.5, 5.4, 0.5],
        [5.4, 0.5, 5.4, 0.9],
        [5.4, 0.9, 5.0, 0.9],
        [5.0, 0.9, 5.0, 0.5],
    ]
)
"""Wall segments ``(x0, y0, x1, y1)`` in metres."""


@dataclass(frozen=True)
class Laser:
    """A planar laser: its beams and limits."""

    angle_min: float = -math.radians(135.0)
    increment: float = math.radians(0.5)
    beams: int = 541
    range_min: float = 0.05
    range_max: float = 8.0
    noise: float = 0.01

    @property
    def angles(self) -> FloatArray:
        return self.angle_min + self.increment * np.arange(self.beams, dtype=np.float64)


def cast(
    pose: tuple[float, float, float],
    laser: Laser,
    rng: np.random.Generator,
    walls: FloatArray = ROOM,
    blobs: tuple[tuple[float, float, float], ...] = (),
) -> FloatArray:
    """The ranges a laser at ``pose`` (x, y, yaw) reads: walls, then round ``blobs``
    ``(x, y, radius)`` in front of them (people); no return beyond ``range_max``."""
    x, y, yaw = pose
    bearing = yaw + laser.angles
    dx, dy = np.cos(bearing), np.sin(bearing)
    ranges = np.full(laser.beams, np.inf)
    for x0, y0, x1, y1 in walls:
        ex, ey = x1 - x0, y1 - y0
        denominator = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((x0 - x) * ey - (y0 - y) * ex) / denominator
            u = ((x0 - x) * dy - (y0 - y) * dx) / denominator
        hit = (np.abs(denominator) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
        ranges = np.where(hit & (t < ranges), t, ranges)
    for bx, by, radius in blobs:
        along = (bx - x) * dx + (by - y) * dy
        across2 = (bx - x) ** 2 + (by - y) ** 2 - along**2
        inside = (along > 0) & (across2 < radius**2)
        near = along - np.sqrt(np.maximum(radius**2 - across2, 0.0))
        ranges = np.where(inside & (near < ranges), near, ranges)
    ranges = ranges + rng.normal(0.0, laser.noise, laser.beams)
    return np.where(ranges < laser.range_max, ranges, np.inf)


def trajectory(seconds: float, rate_hz: float) -> tuple[NDArray[np.int64], FloatArray]:
    """Stamps and poses of a drive through the room: along x, a turn left, along y."""
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    poses = np.zeros((t.size, 3))
    for i, s in enumerate(t):
        if s < 8.0:  # 0.5 m/s along x, weaving a little
            poses[i] = (0.5 * s, 0.1 * math.sin(0.8 * s), 0.08 * math.cos(0.8 * s))
        elif s < 11.0:  # a turn of 90 degrees on the spot, 30 deg/s
            poses[i] = (4.0, 0.1 * math.sin(6.4), 0.08 * math.cos(6.4) + math.radians(30) * (s - 8))
        else:  # 0.4 m/s along y
            poses[i] = (4.0, 0.1 * math.sin(6.4) + 0.4 * (s - 11.0), poses[i - 1, 2])
    return np.round(t * 1e9).astype(np.int64) + 1_000_000_000, poses
