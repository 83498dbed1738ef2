"""evlog process end to end on the paper sample: outputs, readers, formats, failures."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from evlog.config import load_config
from evlog.errors import ConfigError
from evlog.evidence import FILTER_SETS, EvidentialFilter, PerceptionGrid
from evlog.output.run_messages import FILTER_SET_NAMES
from evlog.pipeline import process_recording
from evlog.ros import file_digest
from evlog.ros.typestore import ros2_typestore
from tests.foreign_grid import grid_window, whole_cells, whole_grid

CELL = (36, 20)


def run(source: Path, target: Path, *settings: str, csv_dir: Path | None = None) -> Any:
    config = load_config(overrides=[f"timeline.cells=[[{CELL[0]}, {CELL[1]}]]", *settings])
    return process_recording(source, target, config, csv_dir=csv_dir)


def grids(path: Path, topic: str) -> list[tuple[int, np.ndarray, Any]]:
    """(log time, data as (cells, stride) bytes, message) of every Grid on ``topic``.

    Each message's window pasted into the run's whole grid (the run's ``grid``
    metadata), as a reader that is not evlog's does it.
    """
    out = []
    whole = whole_grid(path)
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, message, grid in reader.iter_decoded_messages(topics=[topic]):
            out.append((message.log_time, whole_cells(grid, whole), grid))
    return out


def masses_of(data: np.ndarray, count: int) -> np.ndarray:
    return data[:, : 4 * count].copy().view("<f4")


@pytest.fixture(scope="module")
def paper_run(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run")
    run(recordings["mcap"], out / "paper.run.mcap", csv_dir=out / "csv")
    return out / "paper.run.mcap"


def test_grid_equals_the_filter_driven_with_the_written_perception(paper_run: Path) -> None:
    perception = grids(paper_run, "/evlog/perception")
    estimate = grids(paper_run, "/evlog/grid")
    assert len(perception) == len(estimate) == 26
    whole = whole_grid(paper_run)
    rows, cols = whole["rows"], whole["cols"]
    f = EvidentialFilter((rows, cols), decay="per_second")  # the run's default decay
    for (stamp, p_data, _), (stamp2, g_data, grid) in zip(perception, estimate, strict=True):
        assert stamp == stamp2
        planes = masses_of(p_data, 4).T.reshape(4, rows, cols)
        f.step(PerceptionGrid(np.ascontiguousarray(planes)), stamp=stamp * 1e-9)
        expected = f.planes().reshape(len(FILTER_SETS), -1).T
        np.testing.assert_array_equal(masses_of(g_data, len(FILTER_SETS)), expected)
        np.testing.assert_array_equal(g_data[:, 32], f.readings().label.reshape(-1))
        assert [fl.name for fl in grid.fields][3:] == [f"m:{n}" for n in FILTER_SET_NAMES]


def test_rosbags_anyreader_decodes_every_message(paper_run: Path) -> None:
    counts: dict[str, int] = {}
    whole = whole_grid(paper_run)
    with AnyReader([paper_run], default_typestore=ros2_typestore()) as reader:
        for connection, _, raw in reader.messages():
            # rosbags types deserialize as object: the classes are generated at run time
            message: Any = reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            if connection.topic == "/evlog/occupancy":  # a window of the 50 x 50 grid
                row, col, rows, cols = grid_window(message, whole, 1)
                assert len(message.data) == rows * cols
                assert 0 <= row < row + rows <= 50
                assert 0 <= col < col + cols <= 50
    assert counts == {
        "/evlog/grid": 26,
        "/evlog/perception": 26,
        "/evlog/occupancy": 26,
        "/evlog/timeline": 26,
        "/evlog/frame_stats": 26,
        "/evlog/robot": 26,
        "/evlog/field_of_view": 26,
        "/evlog/map": 1,
    }


def test_metadata_names_version_config_and_inputs(
    paper_run: Path, recordings: dict[str, Path]
) -> None:
    with paper_run.open("rb") as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert set(records["evlog"]) == {"version", "config", "inputs", "roles", "grid", "every"}
    assert "gamma: 0.4" in records["evlog"]["config"]
    inputs = json.loads(records["evlog"]["inputs"])
    path = recordings["mcap"]
    assert inputs == [
        {
            "name": path.name,
            "sha256": file_digest(path),
            "path": str(path),
            "absolute": str(path.absolute()),
        }
    ]


def test_same_input_and_config_give_the_same_bytes(
    recordings: dict[str, Path], paper_run: Path, tmp_path: Path
) -> None:
    run(recordings["mcap"], tmp_path / "again.mcap")
    assert (tmp_path / "again.mcap").read_bytes() == paper_run.read_bytes()


@pytest.mark.parametrize("fmt", ["ros2", "ros1"])
def test_every_format_gives_the_same_grids(
    fmt: str, recordings: dict[str, Path], paper_run: Path, tmp_path: Path
) -> None:
    run(recordings[fmt], tmp_path / "run.mcap")
    ours = [(t, d) for t, d, _ in grids(tmp_path / "run.mcap", "/evlog/grid")]
    reference = [(t, d) for t, d, _ in grids(paper_run, "/evlog/grid")]
    assert len(ours) == len(reference)
    for (t1, d1), (t2, d2) in zip(ours, reference, strict=True):
        assert t1 == t2
        np.testing.assert_array_equal(d1, d2)


def test_csv_summaries(paper_run: Path) -> None:
    folder = paper_run.parent / "csv"
    with (folder / "frames.csv").open() as stream:
        frames = list(csv.DictReader(stream))
    assert len(frames) == 26
    assert sum(int(v) for k, v in frames[0].items() if k.startswith("cells:")) == 2500
    assert float(frames[0]["conflict_eq13_sum"]) == 0.0  # nothing was believed free before
    with (folder / "timeline.csv").open() as stream:
        timeline = list(csv.DictReader(stream))
    assert len(timeline) == 26
    assert (timeline[0]["row"], timeline[0]["col"]) == (str(CELL[0]), str(CELL[1]))
    masses = [float(timeline[5][f"m:{n}"]) for n in FILTER_SET_NAMES]
    assert sum(masses) == pytest.approx(1.0, abs=1e-5)


def test_every_nth_frame(recordings: dict[str, Path], tmp_path: Path) -> None:
    summary = run(recordings["mcap"], tmp_path / "sparse.mcap", "output.every=5")
    assert (summary.frames, summary.written) == (26, 6)
    assert len(grids(tmp_path / "sparse.mcap", "/evlog/grid")) == 6
    assert len(grids(tmp_path / "sparse.mcap", "/evlog/perception")) == 26


def test_a_failed_run_leaves_nothing_behind(recordings: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="timeline cell"):
        run(recordings["mcap"], tmp_path / "out.mcap", "timeline.cells=[[99, 99]]")
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_run_leaves_nothing_behind(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    def interrupt(frames: int, stamp: float) -> None:
        if frames == 10:
            raise KeyboardInterrupt

    config = load_config()
    with pytest.raises(KeyboardInterrupt):
        process_recording(
            recordings["mcap"], tmp_path / "out.mcap", config, csv_dir=tmp_path / "csv",
            progress=interrupt,
        )  # fmt: skip
    assert [p.name for p in tmp_path.rglob("*")] in ([], ["csv"])
