"""map.walls_exclude_humans: wall cells receive no mass on H (paper, figure 4, t = 9).

Pictures as in ``test_video.py``. A single ray along row 1 of a 3 x 5 grid from the
centre of cell (1, 0), hit at 3 m: cells (1, 1), (1, 2) free, (1, 3) the hit, (1, 4)
behind it. The static map has walls in cells (1, 2) and (1, 3).
"""

from __future__ import annotations

import numpy as np
import pytest

from evlog.errors import SensorError
from evlog.measurements import (
    DepthScan,
    GridGeometry,
    HumanDetections,
    Pose2D,
    SoundSources,
    StaticMap,
)
from evlog.sensors import (
    AudioModel,
    MapParams,
    VideoDepthModel,
    cells_without_humans,
)
from tests.sensors.pictures import assert_grid

GRID = GridGeometry(3, 5, 1.0)
WALLS = np.zeros(GRID.shape, dtype=bool)
WALLS[1, 2] = WALLS[1, 3] = True
STATIC_MAP = StaticMap(GRID, WALLS)
ON = MapParams(walls_exclude_humans=True)
OFF = MapParams()

RAY = DepthScan(Pose2D(0.5, 1.5, 0.0), np.zeros(1), np.array([3.0]), 0.0, 10.0, 0.0, 0.0)
# Detections in both wall cells: on the depth hit (1, 3) and on a cell the depth
# sees free (1, 2), as when the map is out of date.
ON_WALLS = HumanDetections(np.array([[2.5, 1.5], [3.5, 1.5]]))
SOUND = SoundSources(Pose2D(0.5, 1.5, 0.0), np.zeros(1), np.ones(1))


def test_video_off_detections_take_wall_cells() -> None:
    out = VideoDepthModel(GRID, static_map=STATIC_MAP, map_params=OFF).grid(RAY, ON_WALLS)
    assert_grid(out.grid, ". . . . .\nR F H H .\n. . . . .")
    assert out.detections.placed == 2


def test_video_on_wall_cells_keep_the_depth_verdict() -> None:
    # The detections are dropped; each wall cell keeps what its beam says: free at
    # (1, 2), {H,O} at the hit (1, 3). Neither holds mass on H.
    out = VideoDepthModel(GRID, static_map=STATIC_MAP, map_params=ON).grid(RAY, ON_WALLS)
    assert_grid(out.grid, ". . . . .\nR F F X .\n. . . . .")
    assert (out.detections.placed, out.detections.on_wall) == (0, 2)
    assert out.detections.ignored == 2


def test_video_on_detections_off_walls_stay() -> None:
    people = HumanDetections(np.array([[1.5, 1.5]]))
    out = VideoDepthModel(GRID, static_map=STATIC_MAP, map_params=ON).grid(RAY, people)
    assert_grid(out.grid, ". . . . .\nR H F X .\n. . . . .")


def test_audio_off_the_cone_covers_the_walls() -> None:
    # A 20 degree cone along row 1: only the centres straight ahead are inside.
    out = AudioModel(GRID, static_map=STATIC_MAP, map_params=OFF).grid(SOUND)
    assert_grid(out.grid, ". . . . .\nR H H H H\n. . . . .", human=0.6)


def test_audio_on_wall_cells_get_nothing_from_the_cone() -> None:
    # The cone still covers the cells in front of the wall and behind it.
    out = AudioModel(GRID, static_map=STATIC_MAP, map_params=ON).grid(SOUND)
    assert_grid(out.grid, ". . . . .\nR H . . H\n. . . . .", human=0.6)


def test_on_without_a_static_map_changes_nothing() -> None:
    assert cells_without_humans(GRID, None, ON) is None
    out = VideoDepthModel(GRID, map_params=ON).grid(RAY, ON_WALLS)
    assert out.detections.placed == 2


def test_a_static_map_on_another_grid_is_refused() -> None:
    other = StaticMap(GridGeometry(3, 5, 0.5), WALLS)
    with pytest.raises(SensorError, match="static map"):
        VideoDepthModel(GRID, static_map=other, map_params=ON)
    bad_shape = StaticMap(GRID, np.zeros((2, 2), dtype=bool))
    with pytest.raises(SensorError, match="static map"):
        AudioModel(GRID, static_map=bad_shape, map_params=ON)
