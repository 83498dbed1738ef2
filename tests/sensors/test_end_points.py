"""The opt-in depth-model variants: end points marked, free cells next to them guarded.

Each variant is checked against spec 1.1's grid of the same scan: it changes only
what it says it changes, and the scans are chosen so that it changes something.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from evlog.errors import ConfigError
from evlog.evidence.focal_sets import OMEGA, F
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D
from evlog.sensors.end_points import DEPTH_MODELS, DepthModel, end_point_cells
from evlog.sensors.inverse_sensor_model import OCCUPIED, beam_table, sees
from evlog.sensors.model_params import VideoParams
from evlog.sensors.video import VideoDepthModel

GEOMETRY = GridGeometry(80, 100, 0.1, -5.0, -4.0)
NOBODY = HumanDetections()


def wall_scan(seed: int) -> DepthScan:
    """A sensor grazing a wall at y = 2.5: sparse beams, some no-returns, some invalid."""
    rng = np.random.default_rng(seed)
    n = 90
    angles = np.linspace(-0.3, 2.8, n)
    x, y, yaw = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 0.5), rng.uniform(-0.2, 0.2)
    with np.errstate(divide="ignore"):
        ranges = (2.5 - y) / np.sin(angles + yaw)
    ranges = np.where((ranges > 0) & (ranges < 4.5), ranges, np.inf)
    ranges[rng.random(n) < 0.1] = np.nan
    return DepthScan(Pose2D(x, y, yaw), angles, ranges, 0.05, 5.0, -0.3, 2.8)


def grids(scan: DepthScan, variant: DepthModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    out = VideoDepthModel(GEOMETRY, VideoParams(depth_model=variant)).grid(scan, NOBODY).grid
    return out.focal, out.mass, end_point_mask(scan)


def end_point_mask(scan: DepthScan) -> np.ndarray:
    table, _ = beam_table(scan, 5.0)
    mask = np.zeros(GEOMETRY.shape, dtype=bool)
    mask[end_point_cells(scan, table, GEOMETRY)] = True
    return mask


def near(mask: np.ndarray) -> np.ndarray:
    """Cells within one cell (the 8 neighbours) of a True cell, and those cells."""
    padded = np.pad(mask, 1)
    out = np.zeros_like(mask)
    for dr in range(3):
        for dc in range(3):
            out |= padded[dr : dr + mask.shape[0], dc : dc + mask.shape[1]]
    return out


def test_the_end_points_are_those_of_the_hits() -> None:
    scan = DepthScan(Pose2D(0.0, 0.0, math.pi / 2), np.array([0.0, 0.5]),
                     np.array([1.0, np.inf]), 0.05, 5.0, 0.0, 0.5)  # fmt: skip
    table, _ = beam_table(scan, 5.0)
    rows, cols = end_point_cells(scan, table, GEOMETRY)
    # one hit straight up (the pose turns the sensor a quarter turn): (0, 1) m
    assert list(zip(rows.tolist(), cols.tolist(), strict=True)) == [(50, 50)]


@pytest.mark.parametrize("seed", range(6))
def test_end_points_marks_every_end_point_and_changes_nothing_else(seed: int) -> None:
    scan = wall_scan(seed)
    spec, _, ends = grids(scan, "spec")
    marked, marked_mass, _ = grids(scan, "end_points")
    xs, ys = GEOMETRY.cell_centres()
    view = sees(scan, 5.0, *np.meshgrid(xs, ys))
    assert np.all(marked[ends & view] == OCCUPIED)
    np.testing.assert_array_equal(marked_mass[ends & view], np.float32(0.9))
    changed = marked != spec
    assert np.all((ends & view)[changed])
    # spec 1.1 leaves some end points' cells free or vacuous (their nearest beam)
    assert changed.any()


@pytest.mark.parametrize("seed", range(6))
def test_end_points_guarded_frees_no_cell_next_to_an_end_point(seed: int) -> None:
    scan = wall_scan(seed)
    spec, _, ends = grids(scan, "spec")
    marked, _, _ = grids(scan, "end_points")
    guarded, guarded_mass, _ = grids(scan, "end_points_guarded")
    around = near(ends)
    assert not np.any(guarded[around] == F)
    assert np.all(guarded_mass[(guarded == OMEGA)] == 0.0)
    # away from the end points it is spec 1.1; next to them, F became vacuous
    np.testing.assert_array_equal(guarded[~around], spec[~around])
    unfreed = (marked == F) & (guarded != F)
    assert unfreed.any()
    assert np.all(guarded[unfreed] == OMEGA)
    np.testing.assert_array_equal(guarded[~unfreed], marked[~unfreed])


def test_the_default_is_spec_and_a_bad_name_is_refused() -> None:
    assert VideoParams().depth_model == "spec"
    assert DEPTH_MODELS == ("spec", "end_points", "end_points_guarded")
    with pytest.raises(ConfigError, match=r"video\.depth_model"):
        VideoParams(depth_model="nearest")  # type: ignore[arg-type]
