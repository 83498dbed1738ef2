"""The even-beam kernel against the per-cell kernel, bit for bit, boundaries included.

:func:`evlog.sensors._even_beams.depth_window_even` decides the cells of evenly
spaced beams by cross products and squared ranges, and defers to
:func:`evlog.sensors._depth_kernel.depth_window` (numpy's ``hypot`` and ``arctan2``) the
cells within its bands of a boundary. Here, on random scans (seeded and hypothesis),
scenes made to put cells exactly on boundaries, and every frame of the sample
recordings and the real bags:

- every cell it decides gets ``depth_window``'s focal set, mass and "in view" bit
  for bit;
- every cell it defers lies within the bands of a boundary (angle: within
  ``2.5 * ANGLE_BAND`` rad of an arc edge; range: within ``2.5 * RANGE_BAND`` of a
  threshold, relative; or the sensor's own position), and the count is reported;
- with the deferred cells decided, the model's grid is the per-cell kernel's.

And against :mod:`tests.sensors.spec_reading` (section 2 read literally, no
tolerance), on LaserScans drawn by hypothesis and seeded: the model's grid differs
only in cells within ``SPEC_BAND`` (4e-9 rad or m) of a beam boundary or a range
threshold, where evlog's 1e-9 tolerances decide a tie (13 of 34,560 cells on the
seeded scans, built to have such ties; none on the samples'
frames, ``test_against_the_spec.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from evlog.config import load_config
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording
from evlog.sensors import VideoDepthModel, VideoParams
from evlog.sensors._depth_kernel import depth_window, index_constants
from evlog.sensors._even_beams import ANGLE_BAND, RANGE_BAND, depth_window_even
from evlog.sensors.geometry import ANGLE_TOLERANCE, LENGTH_TOLERANCE, CellCentres, sector_bounds
from evlog.sensors.inverse_sensor_model import BeamTable, beam_table
from tests.sensors.spec_reading import LaserBeams
from tests.sensors.spec_reading import _video_cell as spec_video_cell
from tests.sensors.test_kernel import numpy_grid, random_scan

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"
REAL = Path(__file__).resolve().parents[3] / "shared" / "real"
NOBODY = HumanDetections()
Outputs = tuple[NDArray[np.uint8], NDArray[np.float32], NDArray[np.bool_]]
"""A window's focal sets, masses and cells in view."""
MASS_OF = np.array([0, 0, 0, 0.7, 0.9, 0, 0, 0], dtype=np.float32)


@dataclass(frozen=True)
class Compared:
    """One window decided both ways."""

    deferred: int
    """Cells the even-beam kernel left to the per-cell one."""
    cells: int
    """Cells in the window."""


def compare(geometry: GridGeometry, scan: DepthScan, max_range: float) -> Compared:
    """Decide the scan's window with both kernels; assert what the module docstring says."""
    table, _ = beam_table(scan, max_range)
    assert table.step is not None or table.directions.size == 1, "evenly spaced beams only"
    single = table.directions.size == 1
    pose = scan.pose
    first = pose.yaw + float(scan.angles[0])
    centres = CellCentres(geometry)
    window = centres.window(
        sector_bounds(pose.x, pose.y, first - table.lead, table.width, max_range)
    )
    dx, dy = centres.offsets(window, pose.x, pose.y)
    h, w = dy.shape[0], dx.shape[1]
    step = 0.0 if single else float(table.step or 0.0)
    start = math.remainder(first, math.tau)
    low = -table.lead - ANGLE_TOLERANCE
    reach_limit = table.reach + ANGLE_TOLERANCE if single else table.reach - ANGLE_TOLERANCE
    range_limit = max_range + LENGTH_TOLERANCE
    half_cell = geometry.resolution / 2.0 + LENGTH_TOLERANCE
    arguments = (
        table.z,
        table.free_limit,
        start,
        low,
        step,
        table.full_circle,
        reach_limit,
        single,
        range_limit,
        half_cell,
        MASS_OF,
    )
    r = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx)
    expected: Outputs = (
        np.empty((h, w), np.uint8),
        np.empty((h, w), np.float32),
        np.empty((h, w), bool),
    )
    depth_window(r, bearing, *arguments, *expected)
    got: Outputs = (
        np.full((h, w), 99, np.uint8),
        np.full((h, w), -1, np.float32),
        np.empty((h, w), bool),
    )
    deferred = np.empty(h * w, dtype=np.intp)
    count = depth_window_even(dx[0], dy[:, 0], *arguments, *got, deferred)
    flat = deferred[:count]
    assert np.unique(flat).size == count
    decided = np.ones(h * w, dtype=bool)
    decided[flat] = False
    decided = decided.reshape(h, w)
    np.testing.assert_array_equal(got[0][decided], expected[0][decided])
    np.testing.assert_array_equal(got[1][decided], expected[1][decided])
    np.testing.assert_array_equal(got[2][decided], expected[2][decided])
    if count:
        i, j = flat // w, flat % w
        phi = bearing[i, j] - start
        phi = np.where(phi < low, phi + math.tau, phi)
        phi = np.where(phi >= low + math.tau, phi - math.tau, phi)
        assert np.all(
            _near_an_edge(phi, low, step, reach_limit)
            | _near_a_range(r[i, j], phi, table, step, range_limit, half_cell)
            | (r[i, j] < 1e-100)
        ), "a deferred cell is not within the bands of a boundary"
    return Compared(count, h * w)


def _near_an_edge(
    phi: NDArray[np.float64], low: float, step: float, reach_limit: float
) -> NDArray[np.bool_]:
    """Bearings within 2.5 bands of the wrap, the view's far edge or a beam boundary."""
    band = 2.5 * ANGLE_BAND
    near = (np.abs(phi - low) <= band) | (np.abs(phi - low - math.tau) <= band)
    near |= np.abs(phi - reach_limit) <= band
    if step > 0.0:
        _, offset = index_constants(step)
        k = np.round(phi / step + offset)
        near |= np.abs(phi - (k - offset) * step) <= band
    return near


def _near_a_range(
    r: NDArray[np.float64],
    phi: NDArray[np.float64],
    table: BeamTable,
    step: float,
    range_limit: float,
    half_cell: float,
) -> NDArray[np.bool_]:
    """Ranges within 2.5 bands of ``max_range``, of ``z -+ res/2`` or of the cut of a
    no-return beam clear only so far, for a beam near ``phi``."""
    band = 2.5 * RANGE_BAND
    z = table.z
    near = np.abs(r - range_limit) <= band * range_limit
    if step > 0.0:
        centre = np.floor(phi / step + 0.5).astype(np.intp)
        beams = [np.mod(centre + d, z.size) for d in (-1, 0, 1)]
    else:
        beams = [np.zeros(r.shape, np.intp)]
    for k in beams:
        zk = z[k]
        for edge in (zk - half_cell, zk + half_cell):
            with np.errstate(invalid="ignore"):
                near |= np.abs(r - edge) <= band * (zk + half_cell)
        cut = table.free_limit[k]
        with np.errstate(invalid="ignore"):
            near |= np.abs(r - cut) <= band * cut
    return near


@pytest.mark.parametrize("seed", range(16))
def test_random_scans_decide_as_the_per_cell_kernel(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    geometry = GridGeometry(60, 80, 0.25, -10.0, -7.5)
    total = 0
    for frame in range(30):
        grid_aligned = frame % 2 == 0
        if frame % 5 == 0 or grid_aligned:  # on a cell centre or corner
            x = -10.0 + 0.125 * int(rng.integers(-8, 170))
            y = -7.5 + 0.125 * int(rng.integers(-8, 130))
        else:
            x, y = float(rng.uniform(-12, 12)), float(rng.uniform(-9, 9))
        yaw = math.radians(90.0 * int(rng.integers(-2, 3))) if grid_aligned else rng.uniform(-4, 4)
        scan = random_scan(rng, Pose2D(x, y, float(yaw)), grid_aligned)
        max_range = float(rng.choice([6.0, 10.0, 1e-3]))
        total += compare(geometry, scan, max_range).deferred
    # grid-aligned scenes put the sensor on cell centres: a few cells deferred
    assert total < 60 * 80 * 30 / 100


def _exact_in_both(geometry: GridGeometry, scan: DepthScan, max_range: float) -> int:
    """The deferred cells of a scene; its model grid is the per-cell kernel's."""
    result = compare(geometry, scan, max_range)
    params = VideoParams(max_range=max_range)
    out = VideoDepthModel(geometry, params).grid(scan, NOBODY).grid
    focal, mass = numpy_grid(geometry, scan, params)
    np.testing.assert_array_equal(out.focal, focal)
    np.testing.assert_array_equal(out.mass, mass)
    return result.deferred


@pytest.mark.parametrize("ulps", [-2, -1, 0, 1, 2])
def test_cells_on_the_edges_of_beams_are_deferred_and_decided_alike(ulps: int) -> None:
    # 1 m cells, the sensor at a cell centre (its own offset (0, 0)); 180 beams of
    # 1 degree whose first starts its half increment (and the tolerance) on +x,
    # moved by a few units in the last place: the wrap edge of the view runs along
    # +x and the beams' boundaries along the axes and the diagonals, through centres.
    geometry = GridGeometry(21, 21, 1.0, -10.5, -10.5)
    inc = math.radians(1.0)
    angles: NDArray[np.float64] = inc * np.arange(180, dtype=np.float64)
    yaw = _ulps(inc / 2 + ANGLE_TOLERANCE, ulps)
    ranges = np.full(angles.size, 6.25)
    scan = DepthScan(Pose2D(0.0, 0.0, yaw), angles, ranges, 0.0, 10.0, 0.0, float(angles[-1]))
    assert _exact_in_both(geometry, scan, 10.0) >= 3 * 9


@pytest.mark.parametrize("ulps", [-2, -1, 0, 1, 2])
def test_cells_on_range_thresholds_are_deferred_and_decided_alike(ulps: int) -> None:
    # A full turn of 1 degree beams whose boundaries miss the axes; along +x the hit's
    # near threshold z - res/2 lies on the centre 2 m out, along +y its far threshold
    # z + res/2 on the centre 3 m out, and max_range on the centres 4 m out along -x
    # and -y, each moved by a few units in the last place.
    geometry = GridGeometry(21, 21, 1.0, -10.0, -10.0)
    angles: NDArray[np.float64] = 0.123 + math.radians(1.0) * np.arange(360, dtype=np.float64)
    ranges = np.full(angles.size, math.inf)
    bearing = np.degrees(angles)
    ranges[np.argmin(np.abs(bearing - 360.0))] = _ulps(2.5 + LENGTH_TOLERANCE, ulps)
    ranges[np.argmin(np.abs(bearing - 90.0))] = _ulps(2.5 - LENGTH_TOLERANCE, ulps)
    first, last = float(angles[0]), float(angles[-1])
    scan = DepthScan(Pose2D(0.5, 0.5, 0.0), angles, ranges, 0.0, 10.0, first, last)
    assert _exact_in_both(geometry, scan, _ulps(4.0 - LENGTH_TOLERANCE, ulps)) >= 3


@pytest.mark.parametrize("ulps", [-2, -1, 0, 1, 2])
def test_cells_on_the_cut_of_a_beam_clear_only_so_far_are_decided_alike(ulps: int) -> None:
    # No-return beams of a full turn, each clear only to 3 m (a cloud's bins whose
    # points all lie outside the band): the centres 3 m out along the axes lie on the
    # cut, moved by a few units in the last place. Free up to it, vacuous beyond.
    geometry = GridGeometry(21, 21, 1.0, -10.0, -10.0)
    angles: NDArray[np.float64] = 0.123 + math.radians(1.0) * np.arange(360, dtype=np.float64)
    ranges = np.full(angles.size, math.inf)
    clear_to = np.full(angles.size, _ulps(3.0 - LENGTH_TOLERANCE, ulps))
    first, last = float(angles[0]), float(angles[-1])
    scan = DepthScan(Pose2D(0.5, 0.5, 0.0), angles, ranges, 0.0, 10.0, first, last, clear_to)
    assert _exact_in_both(geometry, scan, 10.0) >= 4
    focal = VideoDepthModel(geometry, VideoParams(max_range=10.0)).grid(scan, NOBODY).grid.focal
    own = geometry.cell_of(0.5, 0.5)
    assert own is not None
    # 2 m along +x: free; 4 m: beyond the cut, vacuous (not free up to max_range)
    assert focal[own[0], own[1] + 2] == 4
    assert focal[own[0], own[1] + 4] == 7
    # on the cut: free when the cut (the tolerance included) reaches the centre
    reached = float(clear_to[0]) + LENGTH_TOLERANCE >= 3.0
    assert focal[own[0], own[1] + 3] == (4 if reached else 7)


def _ulps(value: float, count: int) -> float:
    """``value`` moved by ``count`` units in the last place."""
    for _ in range(abs(count)):
        value = math.nextafter(value, math.copysign(math.inf, count))
    return value


@st.composite
def even_scans(draw: st.DrawFn) -> tuple[GridGeometry, DepthScan, float]:
    rows, cols = draw(st.integers(2, 40)), draw(st.integers(2, 40))
    resolution = draw(st.sampled_from([0.05, 0.1, 0.25, 1.0]))
    geometry = GridGeometry(rows, cols, resolution, draw(st.floats(-3, 3)), draw(st.floats(-3, 3)))
    x0, y0 = geometry.origin_x, geometry.origin_y
    x = draw(st.floats(x0 - 1, x0 + cols * resolution + 1))
    y = draw(st.floats(y0 - 1, y0 + rows * resolution + 1))
    if draw(st.booleans()):  # on a cell centre, a corner or an edge
        x = x0 + resolution * draw(st.integers(-2, 2 * cols + 2)) / 2
        y = y0 + resolution * draw(st.integers(-2, 2 * rows + 2)) / 2
    n = draw(st.integers(1, 800))
    if draw(st.booleans()):
        inc = math.radians(draw(st.sampled_from([0.25, 0.3515625, 0.5, 1.0, 45.0, 90.0])))
        angle_min = math.radians(draw(st.sampled_from([-135.0, -127.5, -90.0, 0.0, 45.0])))
        yaw = math.radians(draw(st.sampled_from([0.0, 90.0, -90.0, 180.0, 45.0])))
    else:
        inc = draw(st.floats(1e-4, 2 * math.pi / max(n - 1, 1) * 1.2))
        angle_min, yaw = draw(st.floats(-4, 4)), draw(st.floats(-4, 4))
    angles = angle_min + inc * np.arange(n, dtype=np.float64)
    reading = st.one_of(
        st.floats(0.0, 12.0),
        st.sampled_from([math.inf, math.nan, -1.0, 0.0]),
        st.integers(0, 48).map(lambda q: q * resolution / 4),
    )
    ranges = np.array(draw(st.lists(reading, min_size=n, max_size=n)))
    trail = draw(st.sampled_from([0.0, inc / 2, inc]))
    clear_to = None
    if draw(st.booleans()):  # no-return beams clear only so far, some on cell edges
        cut = st.one_of(
            st.just(math.inf),
            st.floats(0.0, 12.0),
            st.integers(0, 48).map(lambda q: q * resolution / 2),
        )
        clear_to = np.array(draw(st.lists(cut, min_size=n, max_size=n)))
    scan = DepthScan(
        Pose2D(x, y, yaw),
        angles,
        ranges,
        0.0,
        12.0,
        angle_min,
        float(angles[-1]) + trail,
        clear_to,
    )
    max_range = draw(st.one_of(st.floats(0.01, 12.0), st.integers(1, 48).map(lambda q: q / 4)))
    return geometry, scan, max_range


@settings(max_examples=400, deadline=None)
@given(even_scans())
def test_hypothesis_scans_decide_as_the_per_cell_kernel(
    case: tuple[GridGeometry, DepthScan, float],
) -> None:
    compare(*case)


RECORDINGS = {
    SAMPLES / "paper.mcap": 1,
    SAMPLES / "occlusion.mcap": 1,
    SAMPLES / "corridor.mcap": 1,
    REAL / "corridor_odom_hokuyo.bag": 1,
    REAL / "legs_fixed_laser.bag": 1,
}
"""Each recording and how often its frames are checked (every one). The depth camera
sample is not here: its columns are uneven and keep the numpy form."""


@pytest.mark.parametrize("recording", sorted(RECORDINGS), ids=lambda p: p.stem)
def test_every_frame_of_the_recordings_decides_as_the_per_cell_kernel(recording: Path) -> None:
    if not recording.exists():
        pytest.skip(f"{recording} is not here (the real bags live in ../shared/real)")
    every = RECORDINGS[recording]
    wide = recording.suffix == ".bag"
    options = load_config().recording
    deferred = cells = checked = 0
    with open_recording(recording) as source:
        for frame in frames(source, options):
            if frame.index % every:
                continue
            scan = frame.depth
            pose = scan.pose
            if not wide:
                geometry = GridGeometry(400, 400, 0.05, pose.x - 10.0137, pose.y - 9.9871)
            else:  # 40 m around the sensor, not on round offsets from it
                geometry = GridGeometry(800, 800, 0.05, pose.x - 20.0113, pose.y - 19.9957)
            result = compare(geometry, scan, min(scan.range_max, 20.0))
            deferred += result.deferred
            cells += result.cells
            checked += 1
    assert checked > 20
    # cells a hair from a boundary would still be decided exactly (deferred), but
    # these recordings have none: every cell of every frame took the cheap tests
    assert deferred == 0, f"{recording.name}: {deferred} of {cells} cells deferred"


SPEC_BAND = 4e-9
"""Radians and metres: evlog's boundaries sit ``ANGLE_TOLERANCE`` / ``LENGTH_TOLERANCE``
(1e-9) from the spec's exact ones; a cell may differ from the spec's reading only
this close to a boundary."""


def spec_differences(
    geometry: GridGeometry,
    pose: Pose2D,
    angle_min: float,
    inc: float,
    ranges: NDArray[np.float64],
    max_range: float | None,
) -> int:
    """Cells where the model's depth grid is not spec_reading's; each near a boundary.

    The scan is a LaserScan's: ``n`` beams at ``angle_min + i * inc``, its declared
    field of view from the first beam to the last (spec 1.1 widens it by half an
    increment). Returns how many cells differ; asserts each lies within
    :data:`SPEC_BAND` of a beam boundary (the view's edges included) or of a range
    threshold.
    """
    n = ranges.size
    angles = angle_min + inc * np.arange(n, dtype=np.float64)
    scan = DepthScan(pose, angles, ranges, 0.05, 10.0, angle_min, float(angles[-1]))
    params = VideoParams(max_range=max_range)
    focal = VideoDepthModel(geometry, params).grid(scan, NOBODY).grid.focal
    message = SimpleNamespace(
        angle_min=angle_min, angle_increment=inc, ranges=ranges, range_min=0.05, range_max=10.0
    )
    beams = LaserBeams(message)
    reach = 10.0 if max_range is None else max_range
    res = geometry.resolution
    own = geometry.cell_of(pose.x, pose.y)
    differ = 0
    for row in range(geometry.rows):
        for col in range(geometry.cols):
            if (row, col) == own:
                continue
            x, y = geometry.centre_of(row, col)
            r = math.hypot(x - pose.x, y - pose.y)
            phi = math.atan2(y - pose.y, x - pose.x) - pose.yaw
            _, expected = spec_video_cell(r, phi, beams, reach, res)
            if focal[row, col] == expected:
                continue
            differ += 1
            # from the first beam, in increments: boundaries at half-integers
            position = ((phi - angle_min + inc / 2) % math.tau - inc / 2) / inc
            near_edge = abs(position + 0.5 - round(position + 0.5)) * inc <= SPEC_BAND
            k = min(max(round(position), 0), n - 1) if n * inc < math.tau else round(position) % n
            z = float(ranges[k])
            thresholds = [reach, z - res / 2, z + res / 2]
            near_range = any(abs(r - t) <= SPEC_BAND for t in thresholds if math.isfinite(t))
            assert near_edge or near_range, (
                f"cell {(row, col)} differs from the spec ({focal[row, col]} against "
                f"{expected}) away from every boundary: r={r!r}, phi={phi!r}"
            )
    return differ


@st.composite
def laser_scans(
    draw: st.DrawFn,
) -> tuple[GridGeometry, Pose2D, float, float, NDArray[np.float64], float | None]:
    rows, cols = draw(st.integers(2, 24)), draw(st.integers(2, 24))
    resolution = draw(st.sampled_from([0.1, 0.25, 0.5, 1.0]))
    geometry = GridGeometry(rows, cols, resolution, 0.0, 0.0)
    if draw(st.booleans()):  # a grid-aligned scene: centres, corners, right angles
        x = resolution * draw(st.integers(0, 2 * cols)) / 2
        y = resolution * draw(st.integers(0, 2 * rows)) / 2
        yaw = math.radians(draw(st.sampled_from([0.0, 90.0, -90.0, 180.0])))
        inc = math.radians(draw(st.sampled_from([0.25, 0.5, 1.0, 45.0, 90.0])))
        angle_min = math.radians(draw(st.sampled_from([-135.0, -90.0, 0.0])))
        if draw(st.booleans()):  # beam boundaries on the axes and the diagonals
            angle_min += inc / 2
    else:
        x = draw(st.floats(-1.0, cols * resolution + 1.0))
        y = draw(st.floats(-1.0, rows * resolution + 1.0))
        yaw, angle_min = draw(st.floats(-4.0, 4.0)), draw(st.floats(-math.pi, math.pi))
        inc = draw(st.floats(1e-3, 0.3))
    n = draw(st.integers(2, min(1000, int(1.1 * math.tau / inc) + 2)))
    reading = st.one_of(
        st.floats(0.0, 11.0),
        st.sampled_from([math.inf, math.nan, -1.0]),
        st.integers(0, 40).map(lambda q: q * resolution / 2),
    )
    ranges = np.array(draw(st.lists(reading, min_size=n, max_size=n)), dtype=np.float64)
    max_range = draw(st.one_of(st.none(), st.floats(0.5, 10.0)))
    return geometry, Pose2D(x, y, yaw), angle_min, inc, ranges, max_range


@settings(max_examples=150, deadline=None)
@given(laser_scans())
def test_random_laser_scans_read_as_the_spec_away_from_boundaries(
    case: tuple[GridGeometry, Pose2D, float, float, NDArray[np.float64], float | None],
) -> None:
    spec_differences(*case)


def test_how_many_cells_differ_from_the_spec_on_seeded_scans() -> None:
    # 60 seeded scans, half of them grid-aligned, their beams along the axes and the
    # diagonals, the readings 5e-10 m short of a quarter metre: the cells on the
    # axes at z + res/2 + 5e-10 are {H,O} to evlog (LENGTH_TOLERANCE) and occluded to
    # the spec. Those differ, each within SPEC_BAND of a boundary (asserted).
    rng = np.random.default_rng(7)
    geometry = GridGeometry(24, 24, 0.25, 0.0, 0.0)
    differ = cells = 0
    for scene in range(60):
        if scene % 2:
            pose = Pose2D(0.125 * int(rng.integers(0, 48)), 0.125 * int(rng.integers(0, 48)), 0.0)
            inc, angle_min = math.radians(1.0), math.radians(-135.0)
            ranges = np.round(rng.uniform(0.0, 8.0, 271) * 4.0) / 4.0 - 5e-10
        else:
            x, y = (float(v) for v in rng.uniform(0.0, 6.0, 2))
            pose = Pose2D(x, y, float(rng.uniform(-4.0, 4.0)))
            inc, angle_min = float(rng.uniform(0.002, 0.02)), float(rng.uniform(-math.pi, 0.0))
            ranges = rng.uniform(0.0, 9.0, int(rng.integers(50, 700)))
        differ += spec_differences(geometry, pose, angle_min, inc, ranges, None)
        cells += geometry.rows * geometry.cols
    assert 0 < differ <= cells // 100, (differ, cells)
    print(f"cells differing from the spec: {differ} of {cells}")
