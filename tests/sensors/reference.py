"""Plain, cell-by-cell versions of the sensor models: slow and obviously right.

The production models (:mod:`evlog.sensors`) are vectorised over cells and beams;
these walk every cell and, for each, every beam, straight from the table of spec
section 2, so that the two can be compared on random scenes. Boundaries follow the
documented rule: comparisons are inclusive up to the geometry tolerances, each beam
covers half its gap to each neighbour (spec 1.1; over a full turn the last beam and
the first are neighbours), and a tie between two beams goes to the one
counter-clockwise of the cell's bearing.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from evlog.evidence.focal_sets import OMEGA, F, H, O
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, SoundSources
from evlog.sensors import AudioParams, VideoParams
from evlog.sensors.geometry import ANGLE_TOLERANCE, LENGTH_TOLERANCE

__all__ = ["reference_audio", "reference_video"]


def _nearest_beam(phi: float, directions: list[float], *, full_circle: bool) -> int:
    """The beam nearest to ``phi``; a tie goes to the one counter-clockwise of it.

    ``directions``: the beams' bearings from the first beam. Over a full turn the
    first beam looks a turn further too (when no beam does already).
    """
    signed = [(i, a - phi) for i, a in enumerate(directions)]  # signed angle to each
    if full_circle and directions[-1] < math.tau:
        signed.append((0, math.tau - phi))
    nearest = min(abs(s) for _, s in signed)
    candidates = [(i, s) for i, s in signed if abs(s) <= nearest + 2 * ANGLE_TOLERANCE]
    counter_clockwise = [(s, i) for i, s in candidates if s >= 0.0]
    if counter_clockwise:
        return min(counter_clockwise)[1]
    return max((s, i) for i, s in candidates)[1]


def _depth_verdict(r: float, z: float, clear: float, scan: DepthScan, half: float) -> int:
    if math.isnan(z) or z < 0 or z < scan.range_min:
        return OMEGA  # invalid reading: vacuous
    if z > scan.range_max:  # no return: free up to max_range, or only up to clear
        return F if r <= clear + LENGTH_TOLERANCE else OMEGA
    if abs(r - z) <= half:
        return H | O
    return F if r < z else OMEGA


def reference_video(
    geometry: GridGeometry,
    scan: DepthScan,
    humans: HumanDetections,
    params: VideoParams,
    walls: NDArray[np.bool_] | None = None,
) -> NDArray[np.uint8]:
    """``(rows, cols)`` focal bitmasks of ``m_v``, one cell and one beam at a time."""
    max_range = params.max_range if params.max_range is not None else scan.range_max
    angles = [float(a) for a in scan.angles]
    directions = [a - angles[0] for a in angles]
    # each beam covers half its gap to each neighbour; the end beams half their one
    # gap, or out to the declared angle_min / angle_max when that is wider
    lead = max(angles[0] - scan.angle_min, 0.0)
    trail = max(scan.angle_max - angles[-1], 0.0)
    if len(angles) > 1:
        lead = max(lead, (angles[1] - angles[0]) / 2)
        trail = max(trail, (angles[-1] - angles[-2]) / 2)
    full_circle = lead + directions[-1] + trail >= math.tau - ANGLE_TOLERANCE
    own = geometry.cell_of(scan.pose.x, scan.pose.y)
    half = geometry.resolution / 2 + LENGTH_TOLERANCE
    focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
    in_view = np.zeros(geometry.shape, dtype=bool)
    for row in range(geometry.rows):
        for col in range(geometry.cols):
            if (row, col) == own:
                continue
            x, y = geometry.centre_of(row, col)
            r = math.hypot(x - scan.pose.x, y - scan.pose.y)
            bearing = math.atan2(y - scan.pose.y, x - scan.pose.x)
            # from the first beam, wrapped into [-lead, 2 pi - lead)
            phi = (bearing - scan.pose.yaw - angles[0] + lead + ANGLE_TOLERANCE) % math.tau
            phi -= lead + ANGLE_TOLERANCE
            if r > max_range + LENGTH_TOLERANCE:
                continue
            if len(angles) == 1:  # one beam: its declared view, both ends in
                if phi > trail + ANGLE_TOLERANCE:
                    continue
            elif not full_circle and phi >= directions[-1] + trail - ANGLE_TOLERANCE:
                continue
            in_view[row, col] = True
            k = _nearest_beam(phi, directions, full_circle=full_circle)
            z = float(scan.ranges[k])
            clear = math.inf if scan.clear_to is None else float(scan.clear_to[k])
            focal[row, col] = _depth_verdict(r, z, clear, scan, half)
    for x, y in humans.positions:
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        cell = geometry.cell_of(x, y)
        if cell is None or not in_view[cell]:
            continue
        if walls is not None and walls[cell]:
            continue
        focal[cell] = H
    return focal


def reference_audio(
    geometry: GridGeometry,
    sound: SoundSources | None,
    params: AudioParams,
    walls: NDArray[np.bool_] | None = None,
) -> NDArray[np.uint8]:
    """``(rows, cols)`` focal bitmasks of ``m_a``, one cell and one source at a time."""
    focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
    if sound is None:
        return focal
    half = math.radians(params.cone) / 2
    own = geometry.cell_of(sound.pose.x, sound.pose.y)
    for row in range(geometry.rows):
        for col in range(geometry.cols):
            if (row, col) == own or (walls is not None and walls[row, col]):
                continue
            x, y = geometry.centre_of(row, col)
            r = math.hypot(x - sound.pose.x, y - sound.pose.y)
            if params.max_range is not None and r > params.max_range + LENGTH_TOLERANCE:
                continue
            bearing = math.atan2(y - sound.pose.y, x - sound.pose.x)
            for theta, energy in zip(sound.bearings, sound.energies, strict=True):
                if not math.isfinite(theta) or not energy >= params.min_energy:
                    continue
                off = math.remainder(bearing - (theta + sound.pose.yaw), math.tau)
                if abs(off) <= half + ANGLE_TOLERANCE:
                    focal[row, col] = H
    return focal
