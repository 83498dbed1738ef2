"""The compiled depth verdict against its numpy form, bit for bit (spec section 2).

:func:`evlog.sensors._depth_kernel.depth_window` must decide every cell as
:func:`~evlog.sensors.inverse_sensor_model.depth_verdict` on numpy's ``hypot`` and
``arctan2`` does, boundaries included: scans on the cells' own bearings (a scene
turned by 90 degrees), hits on cell edges, full turns, a single beam, invalid and
no-return readings (clear to max_range, or only to a range of their own), and a
sensor that stays put between frames (the cached ranges and bearings) while it turns
and its readings change.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.evidence.focal_sets import OMEGA
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D
from evlog.sensors import VideoDepthModel, VideoParams
from evlog.sensors.geometry import CellCentres, angle_from, sector_bounds
from evlog.sensors.inverse_sensor_model import beam_table, depth_verdict

NOBODY = HumanDetections()


def numpy_grid(
    geometry: GridGeometry, scan: DepthScan, params: VideoParams
) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """The depth part of ``m_v`` as the numpy form computes it (no detections)."""
    max_range = params.max_range if params.max_range is not None else scan.range_max
    table, _ = beam_table(scan, max_range)
    centres = CellCentres(geometry)
    pose = scan.pose
    first = pose.yaw + float(scan.angles[0])
    window = centres.window(
        sector_bounds(pose.x, pose.y, first - table.lead, table.width, max_range)
    )
    dx, dy = centres.offsets(window, pose.x, pose.y)
    phi = angle_from(np.arctan2(dy, dx), first, table.lead)
    focal_seen, _ = depth_verdict(table, np.hypot(dx, dy), phi, geometry.resolution)
    own = geometry.cell_of(pose.x, pose.y)
    rows, cols = window
    if own is not None and rows.start <= own[0] < rows.stop and cols.start <= own[1] < cols.stop:
        focal_seen[own[0] - rows.start, own[1] - cols.start] = OMEGA
    focal = np.full(geometry.shape, OMEGA, dtype=np.uint8)
    focal[window] = focal_seen
    mass_of = np.zeros(8, dtype=np.float32)
    mass_of[3], mass_of[4] = params.occupied, params.free
    return focal, mass_of[focal]


def random_scan(rng: np.random.Generator, pose: Pose2D, grid_aligned: bool) -> DepthScan:
    n = int(rng.choice([1, 2, 7, 90, 360, 726]))
    if grid_aligned:  # beams on the cells' own bearings: multiples of 45 / 90 degrees, ties at 45
        inc = math.radians(float(rng.choice([0.25, 0.5, 1.0, 45.0, 90.0])))
        angle_min = math.radians(float(rng.choice([-135.0, -90.0, -45.0, 0.0])))
    else:
        inc = float(rng.uniform(0.001, 0.05)) if n > 7 else float(rng.uniform(0.01, 1.5))
        angle_min = float(rng.uniform(-math.pi, math.pi))
    angles: NDArray[np.float64] = angle_min + inc * np.arange(n, dtype=np.float64)
    ranges = rng.uniform(0.0, 12.0, n)
    if grid_aligned:  # hits on cell edges and centres
        ranges = np.round(ranges * 4.0) / 4.0
    special = rng.random(n)
    ranges[special < 0.05] = np.nan
    ranges[(special >= 0.05) & (special < 0.1)] = np.inf
    ranges[(special >= 0.1) & (special < 0.13)] = -1.0
    angle_max = float(angles[-1]) + float(rng.choice([0.0, inc / 2, inc]))
    # no-return beams clear only so far (a cloud's bins whose points all lie outside
    # the band), some of them on cell edges and centres; +inf: up to max_range
    clear_to = rng.uniform(0.0, 12.0, n)
    if grid_aligned:
        clear_to = np.round(clear_to * 8.0) / 8.0
    clear_to[rng.random(n) < 0.3] = np.inf
    return DepthScan(pose, angles, ranges, 0.1, 10.0, angle_min, angle_max, clear_to)


@pytest.mark.parametrize("seed", range(12))
def test_compiled_verdict_equals_numpy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    geometry = GridGeometry(60, 80, 0.25, -10.0, -7.5)
    params = VideoParams(max_range=None if seed % 2 else 6.0)
    model = VideoDepthModel(geometry, params)
    for frame in range(25):
        grid_aligned = frame % 2 == 0
        if frame % 5 == 0 or grid_aligned:  # sometimes on a cell centre or corner
            x = -10.0 + 0.125 * int(rng.integers(-8, 170))
            y = -7.5 + 0.125 * int(rng.integers(-8, 130))
        else:
            x, y = float(rng.uniform(-12, 12)), float(rng.uniform(-9, 9))
        yaw = math.radians(90.0 * int(rng.integers(-2, 3))) if grid_aligned else rng.uniform(-4, 4)
        for _ in range(3):  # the same position again: cached ranges and bearings
            scan = random_scan(rng, Pose2D(x, y, float(yaw)), grid_aligned)
            focal, mass = numpy_grid(geometry, scan, params)
            out = model.grid(scan, NOBODY).grid
            np.testing.assert_array_equal(out.focal, focal)
            np.testing.assert_array_equal(out.mass, mass)
            yaw = float(yaw) + float(rng.choice([0.0, 0.5, math.pi / 2]))


def test_full_turn_and_wrap() -> None:
    # 360 beams of 1 degree: a full turn, k modulo n; the scan starts behind the
    # sensor so that bearings wrap on both sides of the first beam.
    geometry = GridGeometry(41, 41, 0.5, -10.25, -10.25)
    angles = np.radians(np.arange(360.0) - 180.0)
    ranges = 3.0 + 2.0 * np.sin(np.arange(360.0) / 17.0)
    scan = DepthScan(Pose2D(0.0, 0.0, 0.3), angles, ranges, 0.0, 8.0, -math.pi, math.pi)
    params = VideoParams()
    focal, mass = numpy_grid(geometry, scan, params)
    out = VideoDepthModel(geometry, params).grid(scan, NOBODY).grid
    np.testing.assert_array_equal(out.focal, focal)
    np.testing.assert_array_equal(out.mass, mass)
    assert (out.focal == 4).sum() > 100
    assert (out.focal == 3).sum() > 20
