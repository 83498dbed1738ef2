"""Planar ray casting against the world's rectangles and discs."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.simulate.scenario import Rect

__all__ = ["Disc", "RayHits", "cast_rays", "elementwise"]

FloatArray = NDArray[np.float64]


def elementwise(function: Callable[[float], float], values: FloatArray) -> FloatArray:
    """``function`` (from :mod:`math`) of every value of ``values``, as float64.

    The simulation takes its trigonometry from the C library rather than numpy's
    SIMD kernels, whose last bits differ between CPUs: the sample recordings are
    golden files and must not change with the machine that writes them.
    """
    flat = np.asarray(values, dtype=np.float64).ravel().tolist()
    return np.array([function(value) for value in flat], dtype=np.float64).reshape(np.shape(values))


@dataclass(frozen=True, slots=True)
class Disc:
    """A circle of radius ``radius`` centred on ``(x, y)``."""

    x: float
    y: float
    radius: float


@dataclass(frozen=True, slots=True)
class RayHits:
    """Where each ray stopped."""

    ranges: FloatArray
    """``(n,)`` distance to the first surface, +inf where a ray meets nothing."""
    shape: NDArray[np.int64]
    """``(n,)`` which shape stopped each ray: ``0 .. len(rects) - 1`` a rectangle,
    ``len(rects) + j`` disc ``j``, -1 none."""


def _rect_entry(ox: float, oy: float, dx: FloatArray, dy: FloatArray, rect: Rect) -> FloatArray:
    """``(n,)`` distance along each ray to ``rect`` (slab method), +inf on a miss."""
    with np.errstate(divide="ignore", invalid="ignore"):
        tx1, tx2 = (rect.x_min - ox) / dx, (rect.x_max - ox) / dx
        ty1, ty2 = (rect.y_min - oy) / dy, (rect.y_max - oy) / dy
    t_near = np.maximum(np.minimum(tx1, tx2), np.minimum(ty1, ty2))
    t_far = np.minimum(np.maximum(tx1, tx2), np.maximum(ty1, ty2))
    hit = (t_near <= t_far) & (t_far >= 0.0)
    return np.where(hit, np.maximum(t_near, 0.0), np.inf)


def _disc_entry(ox: float, oy: float, dx: FloatArray, dy: FloatArray, disc: Disc) -> FloatArray:
    """``(n,)`` distance along each (unit) ray to ``disc``, +inf on a miss."""
    rx, ry = ox - disc.x, oy - disc.y
    half_b = dx * rx + dy * ry
    c = rx * rx + ry * ry - disc.radius * disc.radius
    if c <= 0.0:
        return np.zeros_like(dx)
    discriminant = half_b * half_b - c
    root = np.sqrt(np.maximum(discriminant, 0.0))
    t = -half_b - root
    return np.where((discriminant >= 0.0) & (t >= 0.0), t, np.inf)


def cast_rays(
    origin: tuple[float, float],
    angles: FloatArray,
    rects: Sequence[Rect],
    discs: Sequence[Disc],
) -> RayHits:
    """Cast one ray per world-frame angle of ``angles`` ``(n,)`` from ``origin``.

    The world is axis-aligned rectangles (walls, furniture) and discs (people and moving
    objects, seen as vertical cylinders). A ray stops at the first surface it meets; a ray
    starting inside a shape stops at once (range 0).
    """
    angles = np.asarray(angles, dtype=np.float64)
    dx, dy = elementwise(math.cos, angles), elementwise(math.sin, angles)
    # Exact zeros would give 0/0 on a slab edge; a far-below-resolution tilt avoids it.
    dx = np.where(np.abs(dx) < 1e-12, 1e-12, dx)
    dy = np.where(np.abs(dy) < 1e-12, 1e-12, dy)
    ox, oy = origin
    ranges = np.full(angles.shape, np.inf)
    shape = np.full(angles.shape, -1, dtype=np.int64)
    entries = [_rect_entry(ox, oy, dx, dy, rect) for rect in rects]
    entries += [_disc_entry(ox, oy, dx, dy, disc) for disc in discs]
    for index, entry in enumerate(entries):
        nearer = entry < ranges
        ranges = np.where(nearer, entry, ranges)
        shape = np.where(nearer, index, shape)
    return RayHits(ranges, shape)
