"""The audio grid on small scenes worked out by hand (spec section 2).

Pictures as in ``test_video.py``; ``H`` here carries ``audio.human`` (0.6). Cells
are 1 m from the origin (0, 0); "(dx, dy)" is a centre's offset from the array.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from evlog.errors import SensorError
from evlog.evidence import SimpleSupportGrid
from evlog.measurements import GridGeometry, Pose2D, SoundSources
from evlog.sensors import AudioModel, AudioParams
from tests.sensors.pictures import assert_grid

GRID = GridGeometry(5, 5, 1.0)


def sources(pose: Pose2D, *bearing_energy: tuple[float, float]) -> SoundSources:
    """Sources given as (bearing in degrees in the array frame, energy)."""
    pairs = np.array(bearing_energy, dtype=np.float64).reshape(-1, 2)
    return SoundSources(pose, np.radians(pairs[:, 0]), pairs[:, 1])


def assert_audio(grid: SimpleSupportGrid, picture: str) -> None:
    assert_grid(grid, picture, human=0.6)


# Array in the corner cell (0, 0), centre (0.5, 0.5); a cone 40 degrees wide pointing
# at 30 degrees in the world, [10, 50] degrees. Bearings of the centres, atan2(dy, dx):
#   dy = 1: 45, 26.6, 18.4, 14.0    -> dx = 1..4 all in
#   dy = 2: 63.4 (out), 45, 33.7, 26.6
#   dy = 3: 71.6, 56.3 (out), 45, 36.9
#   dy = 4: 76, 63.4, 53.1 (out), 45
# row 0 (0 deg) and column 0 (90 deg) are out. The cone runs on past the grid's
# edges; the grid keeps what it holds.
CORNER_CONE = """
    . . . . H
    . . . H H
    . . H H H
    . H H H H
    R . . . .
    """


@pytest.mark.parametrize(
    ("yaw_deg", "bearing_deg"),
    [(0.0, 30.0), (90.0, -60.0), (-170.0, 200.0), (180.0, -150.0)],
)
def test_cone_crossing_the_grid_edge(yaw_deg: float, bearing_deg: float) -> None:
    # Every (yaw, bearing) pair points at 30 degrees in the world.
    pose = Pose2D(0.5, 0.5, math.radians(yaw_deg))
    out = AudioModel(GRID, AudioParams(cone=40.0)).grid(sources(pose, (bearing_deg, 1.0)))
    assert_audio(out.grid, CORNER_CONE)
    assert out.kept == 1


def test_cone_cut_by_max_range() -> None:
    # The same cone with audio.max_range 3: (1, 1) r 1.41, (2, 1) r 2.24, (2, 2) r 2.83
    # stay; (3, 1) r 3.16 and everything farther go.
    params = AudioParams(cone=40.0, max_range=3.0)
    out = AudioModel(GRID, params).grid(sources(Pose2D(0.5, 0.5, 0.0), (30.0, 1.0)))
    assert_audio(
        out.grid,
        """
        . . . . .
        . . . . .
        . . H . .
        . H H . .
        R . . . .
        """,
    )


def test_two_sources_make_the_union_of_their_cones_with_one_bba() -> None:
    # From the corner: cone A [-20, 20] degrees (bearing 0) and cone B [10, 50]
    # (bearing 30), 40 degrees wide. A holds row 0 (0 deg) and (3, 1) 18.4, (4, 1)
    # 14.0; B is CORNER_CONE. The overlap, (3, 1) and (4, 1), gets 0.6 like the
    # rest, not 1 - 0.4 * 0.4 = 0.84: directions from one localizer are not
    # independent evidence. A third source, too faint (0.05 < 0.1), draws nothing.
    pose = Pose2D(0.5, 0.5, 0.0)
    model = AudioModel(GRID, AudioParams(cone=40.0))
    out = model.grid(sources(pose, (0.0, 0.5), (30.0, 0.9), (80.0, 0.05)))
    assert_audio(
        out.grid,
        """
        . . . . H
        . . . H H
        . . H H H
        . H H H H
        R H H H H
        """,
    )
    assert (out.kept, out.faint, out.not_finite) == (2, 1, 0)


def test_sources_at_opposite_bearings_from_the_centre() -> None:
    # Array at the centre cell (2, 2), 20 degree cone (default): at bearing 0 only
    # the centres straight ahead, (1, 0) and (2, 0) (tan 10 deg * 2 = 0.35 < 1); at
    # 90 degrees those straight above. The array's own cell gets nothing.
    out = AudioModel(GRID).grid(sources(Pose2D(2.5, 2.5, 0.0), (0.0, 0.2), (90.0, 0.2)))
    assert_audio(
        out.grid,
        """
        . . H . .
        . . H . .
        . . R H H
        . . . . .
        . . . . .
        """,
    )


def test_full_cone_covers_everything_but_the_array_cell() -> None:
    out = AudioModel(GRID, AudioParams(cone=360.0)).grid(sources(Pose2D(1.2, 3.7, 2.0), (5, 1)))
    expected = np.full(GRID.shape, 1, dtype=np.uint8)
    expected[3, 1] = 7
    assert np.array_equal(out.grid.focal, expected)


def test_cone_edge_is_inclusive() -> None:
    # Cone 90 degrees at bearing 0 from (0.5, 0.5): the diagonal at exactly 45
    # degrees is inside (the spec's "<=").
    out = AudioModel(GRID, AudioParams(cone=90.0)).grid(sources(Pose2D(0.5, 0.5, 0.0), (0, 1)))
    assert out.grid.focal[1, 1] == 1
    assert out.grid.focal[2, 1] == 7


def test_silence_is_vacuous() -> None:
    model = AudioModel(GRID)
    for sound in (None, sources(Pose2D(0.5, 0.5, 0.0))):
        out = model.grid(sound)
        assert np.all(out.grid.focal == 7)
        assert out.kept == 0


def test_faint_and_broken_sources_are_ignored_and_counted() -> None:
    sound = SoundSources(
        Pose2D(0.5, 0.5, 0.0),
        np.array([1.0, math.nan, 0.5, 0.0]),
        np.array([0.09999, 1.0, math.nan, 0.1]),
    )
    out = AudioModel(GRID).grid(sound)
    # Only the last source counts (0.1 >= audio.min_energy 0.1): row 0 beyond the array.
    assert (out.kept, out.faint, out.not_finite) == (1, 2, 1)
    assert_audio(
        out.grid,
        """
        . . . . .
        . . . . .
        . . . . .
        . . . . .
        R H H H H
        """,
    )


def test_mismatched_sources_raise_sensor_error() -> None:
    sound = SoundSources(Pose2D(0.5, 0.5, 0.0), np.zeros(2), np.ones(3))
    with pytest.raises(SensorError, match="one energy per bearing"):
        AudioModel(GRID).grid(sound)
