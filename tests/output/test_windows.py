"""Grid messages as windows of the run's grid: exact, valid standalone grids, read back whole.

The window finder against a plain numpy reference; then a real recording processed
with windows (the default) and with ``output.windows: false``: evlog's reader and two
readers that are not evlog's (mcap-ros2-support, rosbags) give the same whole grids
from both, bit for bit, and a run written before windows (full-size messages, no
``grid`` metadata) reads as it did.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from evlog.config import load_config
from evlog.output.windows import Window, estimate_window, perception_window
from evlog.pipeline import process_recording
from evlog.run_replay import replay
from evlog.runs.run_reader import RunFrame, read_run_info, run_frames
from tests.foreign_grid import grid_window, whole_cells, whole_grid
from tests.output.runs import copy_run

REAL = Path(
    os.environ.get(
        "EVLOG_REAL_LOGS", Path(__file__).resolve().parents[2].parent / "shared" / "real"
    )
)
HOKUYO = REAL / "corridor_odom_hokuyo.bag"
PAPER = Path(__file__).resolve().parents[2] / "sample_data" / "paper.mcap"
EVERY = 40
"""Grids every 40th frame (and the last): the perception of every frame is the test's."""

_ONE = np.float32(1.0).view(np.uint32)


def reference_window(planes: np.ndarray) -> Window:
    """The bounding box of the cells not exactly vacuous, by numpy (1 x 1 at 0 if none)."""
    bits = planes.view(np.uint32)
    seen = (bits[-1] != _ONE) | (bits[:-1] != 0).any(axis=0)
    rows, cols = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
    if rows.size == 0:
        return Window(0, 0, 1, 1)
    return Window(rows[0], cols[0], rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1)


def vacuous(sets: int, shape: tuple[int, int]) -> np.ndarray:
    planes = np.zeros((sets, *shape), np.float32)
    planes[-1] = 1.0
    return planes


@pytest.mark.parametrize("sets", [4, 8])
def test_the_window_is_the_bounding_box_of_the_cells_not_exactly_vacuous(sets: int) -> None:
    find = perception_window if sets == 4 else estimate_window
    rng = np.random.default_rng(sets)
    assert find(vacuous(sets, (7, 9))) == Window(0, 0, 1, 1)  # nothing seen: one vacuous cell
    for _ in range(200):
        shape = (int(rng.integers(1, 12)), int(rng.integers(1, 12)))
        planes = vacuous(sets, shape)
        for _ in range(int(rng.integers(0, 4))):
            row, col = int(rng.integers(shape[0])), int(rng.integers(shape[1]))
            plane = int(rng.integers(sets))
            # evidence however small: -0.0, a subnormal, m(Theta) = 1 beside a tiny mass
            value = rng.choice([np.float32(-0.0), np.float32(1e-45), np.float32(0.25)])
            planes[plane, row, col] = value
            if plane != sets - 1 and rng.random() < 0.5:
                planes[-1, row, col] = 1.0
        assert find(planes) == reference_window(planes), planes


@pytest.fixture(
    scope="module", params=[PAPER, pytest.param(HOKUYO, marks=pytest.mark.slow, id="hokuyo")],
    ids=["paper", "hokuyo"],
)  # fmt: skip
def hokuyo_runs(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, Path]:
    """A recording processed with windows (the default) and with whole grids.

    The paper sample (every grid), and a real one: the Hokuyo bag, a robot driving
    down a corridor (every 40th grid and the last).
    """
    source = Path(request.param)
    if not source.exists():
        pytest.skip(f"{source} not found (set EVLOG_REAL_LOGS)")
    out = tmp_path_factory.mktemp("windows")
    runs = {}
    every = EVERY if source == HOKUYO else 1
    for name, windows in (("windows", "true"), ("whole", "false")):
        runs[name] = out / f"{name}.mcap"
        settings = [f"output.every={every}", f"output.windows={windows}"]
        process_recording(source, runs[name], load_config(overrides=settings))
    return runs


def frames_of(path: Path) -> list[RunFrame]:
    return list(run_frames(read_run_info(path), skip=("timeline",)))


def same_frames(ours: list[RunFrame], theirs: list[RunFrame]) -> None:
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs, strict=True):
        assert a.stamp_ns == b.stamp_ns
        assert a.perception is not None
        assert b.perception is not None
        np.testing.assert_array_equal(a.perception.planes, b.perception.planes)
        for name in ("masses", "label", "decision", "occupancy"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_windows_read_back_as_the_whole_grids_bit_for_bit(hokuyo_runs: dict[str, Path]) -> None:
    windowed, whole = frames_of(hokuyo_runs["windows"]), frames_of(hokuyo_runs["whole"])
    same_frames(windowed, whole)
    assert sum(f.masses is not None for f in whole) > 2
    assert (
        read_run_info(hokuyo_runs["windows"]).geometry
        == read_run_info(hokuyo_runs["whole"]).geometry
    )
    # the windows hold fewer cells: what the laser did not see is not written
    assert hokuyo_runs["windows"].stat().st_size < hokuyo_runs["whole"].stat().st_size


def _decoded(path: Path, topic: str) -> list[Any]:
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        return [m for _, _, _, m in reader.iter_decoded_messages(topics=[topic])]


def test_a_windowed_message_is_a_valid_grid_of_its_own(hokuyo_runs: dict[str, Path]) -> None:
    """Its own origin, size and strides (what Foxglove and RViz place it by), inside the
    run's grid; the OccupancyGrid beside it covers the same window."""
    run = hokuyo_runs["windows"]
    whole = whole_grid(run)
    info = read_run_info(run)
    assert (whole["rows"], whole["cols"]) == info.geometry.shape
    smaller = 0
    for topic in ("/evlog/grid", "/evlog/perception"):
        for grid in _decoded(run, topic):
            assert grid.frame_id == whole["frame_id"] == info.frame_id
            assert grid.column_count >= 1
            assert grid.row_stride == grid.cell_stride * grid.column_count
            assert len(grid.data) % grid.row_stride == 0
            assert len(grid.data) >= grid.row_stride
            assert all(f.offset < grid.cell_stride for f in grid.fields)
            assert grid.cell_size.x == grid.cell_size.y == whole["resolution"]
            orientation = grid.pose.orientation
            assert (orientation.x, orientation.y, orientation.z, orientation.w) == (0, 0, 0, 1)
            _, _, rows, cols = grid_window(grid, whole, grid.cell_stride)  # a cell's corner
            smaller += rows * cols < whole["rows"] * whole["cols"]
    assert smaller > 0
    grids = _decoded(run, "/evlog/grid")
    occupancy = _decoded(run, "/evlog/occupancy")
    assert len(grids) == len(occupancy)
    for grid, occ in zip(grids, occupancy, strict=True):
        assert grid_window(occ, whole, 1) == grid_window(grid, whole, grid.cell_stride)
        assert len(occ.data) == occ.info.width * occ.info.height
        cells = np.frombuffer(bytes(grid.data), np.uint8).reshape(-1, grid.cell_stride)
        np.testing.assert_array_equal(cells[:, 34].view(np.int8), np.asarray(occ.data))


def test_readers_that_are_not_evlog_paste_the_same_whole_grids(
    hokuyo_runs: dict[str, Path],
) -> None:
    """mcap-ros2-support and rosbags decode each window; pasted into the run's grid (cells
    outside it vacuous) they are the whole-grid run's messages, byte for byte."""
    run, full = hokuyo_runs["windows"], hokuyo_runs["whole"]
    whole = whole_grid(run)
    with AnyReader([run]) as reader:
        connections = [c for c in reader.connections if c.topic == "/evlog/perception"]
        by_rosbags = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections)
        ]
    for topic in ("/evlog/grid", "/evlog/perception"):
        ours = [whole_cells(m, whole) for m in _decoded(run, topic)]
        theirs = [np.frombuffer(bytes(m.data), np.uint8) for m in _decoded(full, topic)]
        assert len(ours) == len(theirs)
        for a, b in zip(ours, theirs, strict=True):
            np.testing.assert_array_equal(a.reshape(-1), b)
        if topic == "/evlog/perception":
            pasted = [whole_cells(m, whole) for m in by_rosbags]
            for a, b in zip(pasted, ours, strict=True):
                np.testing.assert_array_equal(a, b)


def test_a_run_written_before_windows_reads_as_before(
    hokuyo_runs: dict[str, Path], tmp_path: Path
) -> None:
    """Full-size messages and no ``grid`` metadata: the geometry from the first message."""
    old = copy_run(hokuyo_runs["whole"], tmp_path / "old.mcap", drop_metadata=("grid",))
    with old.open("rb") as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert "grid" not in records["evlog"]
    info, new = read_run_info(old), read_run_info(hokuyo_runs["windows"])
    assert (info.geometry, info.frame_id) == (new.geometry, new.frame_id)
    same_frames(frames_of(old), frames_of(hokuyo_runs["windows"]))


def test_replay_writes_the_windows_its_setting_asks_for(
    hokuyo_runs: dict[str, Path], tmp_path: Path
) -> None:
    """A windowed run replayed with whole grids writes whole grids, and the reverse: the
    same messages as a process with that setting (the perception copied only when it is
    what the replay writes)."""
    for source, windows, same in (("windows", "false", "whole"), ("whole", "true", "windows")):
        target = tmp_path / f"{source}.replayed.mcap"
        replay(hokuyo_runs[source], target, overrides=[f"output.windows={windows}"])
        for topic in ("/evlog/grid", "/evlog/perception", "/evlog/occupancy"):
            ours = [np.asarray(m.data).tobytes() for m in _decoded(target, topic)]
            theirs = [np.asarray(m.data).tobytes() for m in _decoded(hokuyo_runs[same], topic)]
            assert ours == theirs, topic
