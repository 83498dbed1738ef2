"""Properties of the sensor grids on random scenes (hypothesis).

* The vectorised models agree cell for cell with the plain per-cell reference.
* Every cell is a simple support function with an allowed focal set and the model's
  mass; in the interchange layout the masses are in [0, 1] and sum to 1.
* Turning the whole scene (sensor poses, detections) by 90 degrees about the grid's
  centre turns the grids by 90 degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from evlog.evidence.focal_sets import OMEGA, F, H, O
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D, SoundSources
from evlog.sensors import AudioModel, AudioParams, VideoDepthModel, VideoParams
from evlog.sensors.geometry import ANGLE_TOLERANCE
from tests.sensors.reference import reference_audio, reference_video

FINITE = {"allow_nan": False, "allow_infinity": False}


@dataclass(frozen=True)
class Scene:
    geometry: GridGeometry
    scan: DepthScan
    humans: HumanDetections
    sound: SoundSources | None
    video: VideoParams
    audio: AudioParams


@st.composite
def point_in_a_cell(draw: st.DrawFn, geometry: GridGeometry, margin: int) -> tuple[float, float]:
    """A point well inside some cell (never on a boundary), maybe off the grid."""
    row = draw(st.integers(-margin, geometry.rows - 1 + margin))
    col = draw(st.integers(-margin, geometry.cols - 1 + margin))
    ox, oy = (draw(st.floats(-0.4, 0.4)) for _ in range(2))
    x, y = geometry.centre_of(row, col)
    return x + ox * geometry.resolution, y + oy * geometry.resolution


@st.composite
def scans(draw: st.DrawFn, geometry: GridGeometry) -> DepthScan:
    x, y = draw(point_in_a_cell(geometry, margin=2))
    yaw = draw(st.floats(-math.pi, math.pi))
    angle_min = draw(st.floats(-math.pi, 0.0))
    span = draw(st.one_of(st.just(math.tau), st.just(0.0), st.floats(0.0, math.tau)))
    beams = 1 if span < 1e-3 else draw(st.integers(1, 40))
    if draw(st.booleans()) or beams < 3:
        angles = angle_min + np.linspace(0.0, span, beams)
    else:
        # Not uniform: sorted random bearings inside the field of view.
        inner = draw(st.lists(st.floats(0.0, span), min_size=beams, max_size=beams, unique=True))
        angles = np.unique(angle_min + np.array(inner))  # distinct once added
        # Bearings closer than ANGLE_TOLERANCE are one bearing to the model (its ties go
        # counter-clockwise), not to the literal reference: beams must be farther apart
        # (a depth image's columns are 1e-3 rad apart; hypothesis once drew 1e-38).
        assume(bool(np.all(np.diff(angles) > 10 * ANGLE_TOLERANCE)))
    range_min = draw(st.floats(0.0, 0.3))
    extent = max(geometry.rows, geometry.cols) * geometry.resolution
    range_max = draw(st.floats(range_min + 0.1, 1.5 * extent))
    reading = st.one_of(
        st.floats(0.0, 1.3 * range_max),
        st.sampled_from([math.inf, -math.inf, math.nan, -1.0]),
    )
    ranges = np.array(draw(st.lists(reading, min_size=angles.size, max_size=angles.size)))
    clear_to = None
    if draw(st.booleans()):  # no-return beams clear only so far (a cloud's out-of-band bins)
        cut = st.one_of(st.just(math.inf), st.floats(0.0, 1.3 * range_max))
        clear_to = np.array(draw(st.lists(cut, min_size=angles.size, max_size=angles.size)))
    return DepthScan(
        Pose2D(x, y, yaw),
        angles,
        ranges,
        range_min,
        range_max,
        angle_min,
        angle_min + span,
        clear_to,
    )


@st.composite
def scenes(draw: st.DrawFn, *, square: bool = False) -> Scene:
    rows = draw(st.integers(3, 10))
    cols = rows if square else draw(st.integers(3, 10))
    resolution = draw(st.sampled_from([0.1, 0.25, 0.5, 1.0]))
    origin = (draw(st.floats(-5.0, 5.0)), draw(st.floats(-5.0, 5.0)))
    geometry = GridGeometry(rows, cols, resolution, *origin)
    scan = draw(scans(geometry))
    people = draw(st.lists(point_in_a_cell(geometry, margin=1), max_size=4))
    humans = HumanDetections(np.array(people, dtype=np.float64).reshape(-1, 2))
    sound = None
    if draw(st.booleans()):
        array = Pose2D(*draw(point_in_a_cell(geometry, margin=1)), draw(st.floats(-4.0, 4.0)))
        k = draw(st.integers(0, 3))
        bearings = np.array(draw(st.lists(st.floats(-4.0, 4.0), min_size=k, max_size=k)))
        energies = np.array(draw(st.lists(st.floats(0.0, 1.0), min_size=k, max_size=k)))
        sound = SoundSources(array, bearings, energies)
    mass = st.floats(0.0, 1.0)
    reach = st.one_of(st.none(), st.floats(0.05, 20.0))
    video = VideoParams(draw(mass), draw(mass), draw(mass), draw(reach))
    audio = AudioParams(draw(mass), draw(st.floats(1.0, 360.0)), draw(reach), draw(mass))
    return Scene(geometry, scan, humans, sound, video, audio)


@settings(max_examples=300, deadline=None)
@given(scenes())
def test_vectorised_models_agree_with_the_per_cell_reference(scene: Scene) -> None:
    video = VideoDepthModel(scene.geometry, scene.video).grid(scene.scan, scene.humans)
    expected = reference_video(scene.geometry, scene.scan, scene.humans, scene.video)
    assert np.array_equal(video.grid.focal, expected)
    audio = AudioModel(scene.geometry, scene.audio).grid(scene.sound)
    assert np.array_equal(
        audio.grid.focal, reference_audio(scene.geometry, scene.sound, scene.audio)
    )


@settings(max_examples=100, deadline=None)
@given(scenes())
def test_cells_are_simple_support_functions(scene: Scene) -> None:
    video = VideoDepthModel(scene.geometry, scene.video).grid(scene.scan, scene.humans).grid
    audio = AudioModel(scene.geometry, scene.audio).grid(scene.sound).grid
    params = scene.video
    for grid, mass_of in (
        (video, {H: params.human, H | O: params.occupied, F: params.free, OMEGA: 0.0}),
        (audio, {H: scene.audio.human, OMEGA: 0.0}),
    ):
        assert grid.focal.dtype == np.uint8
        assert grid.mass.dtype == np.float32
        assert set(np.unique(grid.focal).tolist()) <= set(mass_of)
        # the model's bounds hold every cell it says something in
        assert grid.bounds is not None
        first_row, end_row, first_col, end_col = grid.bounds
        outside = np.ones(grid.shape, np.bool_)
        outside[first_row:end_row, first_col:end_col] = False
        assert np.all(grid.focal[outside] == OMEGA)
        assert np.all(grid.mass[outside] == 0.0)
        for focal, mass in mass_of.items():
            np.testing.assert_array_equal(grid.mass[grid.focal == focal], np.float32(mass))
        masses = grid.to_masses()
        assert np.all((masses >= 0.0) & (masses <= 1.0))
        assert np.all(masses[..., 0] == 0.0)
        np.testing.assert_allclose(masses.sum(axis=-1), 1.0, atol=1e-6)


def _turned(pose: Pose2D, cx: float, cy: float) -> Pose2D:
    """``pose`` turned by +90 degrees about ``(cx, cy)``."""
    return Pose2D(cx - (pose.y - cy), cy + (pose.x - cx), pose.yaw + math.pi / 2)


@settings(max_examples=200, deadline=None)
@given(scenes(square=True))
def test_turning_the_scene_by_90_degrees_turns_the_grids(scene: Scene) -> None:
    # A turn by +90 degrees about the grid's centre sends the centre of cell
    # (row, col) to that of cell (col, n - 1 - row): the grid turns clockwise as
    # stored (row 0 first), i.e. np.rot90(k=-1).
    g = scene.geometry
    cx = g.origin_x + g.cols * g.resolution / 2
    cy = g.origin_y + g.rows * g.resolution / 2
    s = scene.scan
    turned_scan = DepthScan(
        _turned(s.pose, cx, cy),
        s.angles,
        s.ranges,
        s.range_min,
        s.range_max,
        s.angle_min,
        s.angle_max,
        s.clear_to,
    )
    p = scene.humans.positions
    turned_humans = HumanDetections(np.column_stack((cx - (p[:, 1] - cy), cy + (p[:, 0] - cx))))
    video = VideoDepthModel(g, scene.video)
    before = video.grid(s, scene.humans)
    after = video.grid(turned_scan, turned_humans)
    assert np.array_equal(after.grid.focal, np.rot90(before.grid.focal, k=-1))
    assert after.detections == before.detections

    if scene.sound is not None:
        sound = scene.sound
        turned_sound = SoundSources(_turned(sound.pose, cx, cy), sound.bearings, sound.energies)
        audio = AudioModel(g, scene.audio)
        heard = audio.grid(sound).grid.focal
        assert np.array_equal(audio.grid(turned_sound).grid.focal, np.rot90(heard, k=-1))
