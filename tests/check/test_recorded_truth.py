"""Reading the ground truth of a recording, and pairing it with the run's frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.path import Path as Polygon

from evlog.cell_classes import CellClass
from evlog.check.outcome import polygon_mask
from evlog.check.recorded_truth import load_ground_truth
from evlog.errors import RecordingError
from evlog.measurements import GridGeometry
from evlog.runs.run_reader import read_run_info, run_frames


def test_the_paper_ground_truth(run_dir: Path) -> None:
    truth = load_ground_truth(run_dir / "paper.mcap")
    info = read_run_info(run_dir / "paper.run.mcap")
    truth.check_grid(info.geometry)
    assert (truth.topic, len(truth.frames), truth.static_after) == ("/evlog/ground_truth", 26, 6.0)
    classes = truth.frames[0].classes()
    assert (classes == CellClass.STATIC_OBJECT).sum() == 23  # the wall
    assert classes[36, 16] == CellClass.MOBILE_HUMAN  # the talker at t = 0
    assert truth.frames[25].classes()[36, 28] == CellClass.STATIC_HUMAN
    talker = truth.frames[5].agents[0]
    assert (talker.name, talker.human, talker.in_view) == ("talker", True, True)
    assert not truth.frames[4].agents[0].in_view
    # each run frame pairs with the ground truth of its frame, despite the jitter
    for index, frame in enumerate(run_frames(info, skip=("perception",))):
        near = truth.near(frame.stamp_ns, 0.05)
        assert near is truth.frames[index]
    assert truth.near(truth.frames[0].stamp_ns - 10**9, 0.05) is None


def test_a_recording_without_ground_truth(run_dir: Path) -> None:
    with pytest.raises(RecordingError, match="metrics need one evlog_msgs/msg/GroundTruth"):
        load_ground_truth(run_dir / "paper.run.mcap")


def test_another_grid_is_refused(run_dir: Path) -> None:
    truth = load_ground_truth(run_dir / "paper.mcap")
    with pytest.raises(RecordingError, match="is not the run's"):
        truth.check_grid(GridGeometry(50, 50, 0.1, -5.1, -5.1))


def test_polygon_mask_against_matplotlib() -> None:
    geometry = GridGeometry(60, 80, 0.25, -3.0, 1.0)
    xs, ys = geometry.cell_centres()
    centres = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    rng = np.random.default_rng(7)
    for corners in [rng.uniform(-4, 19, (n, 2)) for n in (3, 5, 12, 40)]:
        expected = Polygon(corners).contains_points(centres).reshape(geometry.shape)
        np.testing.assert_array_equal(polygon_mask(geometry, corners), expected)
