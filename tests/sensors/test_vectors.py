"""The spec's whole sensor grids (shared/spec/vectors, spec 1.1): video and audio.

``video_grid.json`` and ``audio_grid.json`` give small scenes with the expected grid
``(rows, cols, 8)`` over Omega, cell by cell; they cover the field of view's edges
(half an increment past the last beam), a full turn of beams, invalid readings, no
returns, detections at the edges and cones that wrap past +-pi.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.measurements import DepthScan, GridGeometry, HumanDetections, Pose2D, SoundSources
from evlog.sensors import AudioModel, AudioParams, VideoDepthModel, VideoParams
from tests.spec_vectors import load_vector, vector_params

# The grids' masses are float32 (0.9 stored is 0.8999999762): exact up to that.
FLOAT32_ATOL = 1e-7


def _number(value: float | str) -> float:
    return float(value)  # "inf", "nan", "-inf" as float() reads them


def _geometry(case: dict[str, Any]) -> GridGeometry:
    rows, cols = case["shape"]
    return GridGeometry(rows, cols, case["resolution"], *case["origin"])


def _cases(name: str) -> list[dict[str, Any]]:
    return list(load_vector(name)["cases"])


def _case_params(name: str) -> list[Any]:
    return vector_params([name], lambda: _cases(name))


def assert_cells_match(got: NDArray[np.float64], expected: NDArray[np.float64]) -> None:
    """Every cell's masses within :data:`FLOAT32_ATOL` of the vector's; else the first few."""
    wrong = np.argwhere(np.abs(got - expected).max(axis=-1) > FLOAT32_ATOL)
    assert wrong.size == 0, (
        f"{len(wrong)} cells differ, first (row, col) {wrong[:5].tolist()}: "
        f"got {got[tuple(wrong[0])].tolist()}, expected {expected[tuple(wrong[0])].tolist()}"
    )


@pytest.mark.parametrize("case", _case_params("video_grid"), ids=lambda c: str(c["what"])[:40])
def test_video_grid(case: dict[str, Any]) -> None:
    n = len(case["ranges"])
    inc = case["angle_increment"]
    angles = case["angle_min"] + inc * np.arange(n, dtype=np.float64)
    scan = DepthScan(
        pose=Pose2D(case["sensor"][0], case["sensor"][1], case["yaw"]),
        angles=angles,
        ranges=np.array([_number(z) for z in case["ranges"]], dtype=np.float64),
        range_min=0.0,
        range_max=case["range_max"],
        angle_min=float(angles[0]),
        angle_max=float(angles[-1]),
    )
    masses = case["masses"]
    params = VideoParams(masses["video.human"], masses["video.occupied"], masses["video.free"])
    humans = HumanDetections(np.array(case["detections"], dtype=np.float64).reshape(-1, 2))
    out = VideoDepthModel(_geometry(case), params).grid(scan, humans)
    assert_cells_match(out.grid.to_masses(), np.array(case["expected"]))


@pytest.mark.parametrize("case", _case_params("audio_grid"), ids=lambda c: str(c["what"])[:40])
def test_audio_grid(case: dict[str, Any]) -> None:
    bearings = np.array(case["bearings"], dtype=np.float64)
    sound = SoundSources(
        Pose2D(case["sensor"][0], case["sensor"][1], case["yaw"]), bearings, np.ones_like(bearings)
    )
    params = AudioParams(human=case["mass"], cone=case["cone_deg"], max_range=case["max_range"])
    out = AudioModel(_geometry(case), params).grid(sound)
    assert_cells_match(out.grid.to_masses(), np.array(case["expected"]))


def test_the_video_vectors_cover_the_edges_of_the_view() -> None:
    # The vector's scene: a detection just past the last beam (within half an
    # increment) is placed, one far outside is not; a full turn's cells are all seen.
    first, turn = _cases("video_grid")
    n = len(first["ranges"])
    assert n * first["angle_increment"] < math.tau <= len(turn["ranges"]) * turn["angle_increment"]
    expected = np.array(first["expected"])
    assert int((expected[..., 1] > 0).sum()) >= 2  # detections placed: H cells
