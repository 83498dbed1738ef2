"""Plain, cell-by-cell versions of the sensor models: slow and obviously right.

The production models (:mod:`evlog.sensors`) are vectorised over cells and beams;
these walk every cell and, for each, every beam, straight from the table of spec
section 2, so that the two can be compared on random scenes. Boundaries follow the
documented rule: comparisons are inclusive up to the geometry tolerances, beams
looking the same way (within BEAM_SEPARATION) answer with the first of them, and a
tie between two beams goes to the one counter-clockwise of the cell's bearing.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from evlog.evidence.frames import OMEGA, F, H, O
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, SoundSources
from evlog.sensors import AudioParams, VideoParams
from evlog.sensors.geometry import ANGLE_TOLERANCE, LENGTH_TOLERANCE
from evlog.sensors.inverse_sensor_model import BEAM_SEPARATION

__all__ = ["reference_audio", "reference_video"]


def _distinct_beams(offsets: list[float], full_circle: bool) -> list[tuple[int, float]]:
    """``(beam, direction)`` of the beams asked: in each run of beams whose sorted
    directions are within BEAM_SEPARATION of the next, the first in scan order."""
    turned = []
    for i, offset in enumerate(offsets):
        a = offset
        if full_circle:
            a = offset % math.tau
            if a >= math.tau - BEAM_SEPARATION:
                a -= math.tau
        turned.append((a, i))
    turned.sort()
    runs: list[list[tuple[float, int]]] = []
    for a, i in turned:
        if runs and a - runs[-1][-1][0] <= BEAM_SEPARATION:
            runs[-1].append((a, i))
        else:
            runs.append([(a, i)])
    kept = []
    for run in runs:
        a, i = min(run, key=lambda entry: entry[1])
        kept.append((i, a))
    return kept


def _nearest_beam(phi: float, beams: list[tuple[int, float]], full_circle: bool) -> int:
    """The beam nearest to ``phi``; a tie goes to the one counter-clockwise of it."""
    signed = []  # (beam, signed angle from phi to it)
    for i, a in beams:
        s = a - phi
        if full_circle:
            s = math.remainder(s, math.tau)
        signed.append((i, s))
    nearest = min(abs(s) for _, s in signed)
    candidates = [(i, s) for i, s in signed if abs(s) <= nearest + 2 * ANGLE_TOLERANCE]
    counter_clockwise = [(s, i) for i, s in candidates if s >= 0.0]
    if counter_clockwise:
        return min(counter_clockwise)[1]
    return max((s, i) for i, s in candidates)[1]


def _depth_verdict(r: float, z: float, scan: DepthScan, half: float) -> int:
    if math.isnan(z) or z < 0 or z < scan.range_min:
        return OMEGA  # invalid reading: vacuous
    if z > scan.range_max:  # no return: free up to max_range
        return F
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
    span = scan.angle_max - scan.angle_min
    full_circle = span >= math.tau - ANGLE_TOLERANCE
    beams = _distinct_beams([float(a) - scan.angle_min for a in scan.angles], full_circle)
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
            phi = (bearing - scan.pose.yaw - scan.angle_min) % math.tau
            if phi >= math.tau - ANGLE_TOLERANCE:  # a hair clockwise of angle_min
                phi -= math.tau
            if r > max_range + LENGTH_TOLERANCE:
                continue
            if not full_circle and phi > span + ANGLE_TOLERANCE:
                continue
            in_view[row, col] = True
            z = float(scan.ranges[_nearest_beam(phi, beams, full_circle)])
            focal[row, col] = _depth_verdict(r, z, scan, half)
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
