"""A run's outputs opened and closed as one: in place when complete, gone on failure."""

from __future__ import annotations

import threading
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from evlog.errors import OutputError
from evlog.measurements import StaticMap
from evlog.output.output_params import OutputParams
from evlog.output.run_outputs import run_outputs
from evlog.output.run_writer import TOPICS
from evlog.runs.run_reader import read_run_info, run_frames
from tests.output.records import CELLS, GEOMETRY, records

METADATA = {"version": "test", "config": "{}", "inputs": "[]"}
WALLS = StaticMap(GEOMETRY, np.eye(*GEOMETRY.shape, dtype=bool))


def writer_threads() -> set[threading.Thread]:
    return {t for t in threading.enumerate() if t.name == "evlog-writer"}


def topics(path: Path) -> Counter[str]:
    with path.open("rb") as stream:
        return Counter(channel.topic for _, channel, _ in make_reader(stream).iter_messages())


def test_a_complete_run_is_in_place_with_every_layer(tmp_path: Path) -> None:
    target, csv_dir = tmp_path / "run.mcap", tmp_path / "csv"
    with run_outputs(target, csv_dir, force=False, geometry=GEOMETRY, cells=CELLS) as outputs:
        writer = outputs.start_run("map", OutputParams(every=2), METADATA, WALLS)
        assert writer is not None
        assert outputs.sinks[-1] is writer
        for record in records(5):
            for sink in outputs.sinks:
                sink.write(record)
        assert not target.exists()  # nothing in place before the end
    assert writer.grids_written == 3  # frames 0, 2, 4
    assert topics(target) == {
        TOPICS["perception"]: 5,
        TOPICS["grid"]: 3,
        TOPICS["occupancy"]: 3,
        TOPICS["timeline"]: 5,
        TOPICS["frame_stats"]: 5,
        TOPICS["map"]: 1,
        TOPICS["robot"]: 5,
        TOPICS["field_of_view"]: 5,
    }
    info = read_run_info(target)
    assert (info.geometry, info.frames, info.grids) == (GEOMETRY, 5, 3)
    frames = list(run_frames(info))
    assert [f.masses is not None for f in frames] == [True, False, True, False, True]
    assert sorted(p.name for p in csv_dir.iterdir()) == ["frames.csv", "timeline.csv"]
    assert (csv_dir / "timeline.csv").read_text().count("\n") == 1 + 5 * len(CELLS)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["csv", "run.mcap"]


def _fail_while_writing(target: Path, csv_dir: Path, error: BaseException) -> None:
    """Three frames into a run, ``error`` (with the writer's thread running)."""
    before = writer_threads()
    with run_outputs(target, csv_dir, force=True, geometry=GEOMETRY, cells=CELLS) as outputs:
        outputs.start_run("map", OutputParams(), METADATA)
        assert len(writer_threads() - before) == 1
        for record in records(3):
            for sink in outputs.sinks:
                sink.write(record)
        raise error


@pytest.mark.parametrize("error", [OutputError("a full disk"), KeyboardInterrupt()])
def test_a_failure_removes_every_output_and_stops_the_writer(
    tmp_path: Path, error: BaseException
) -> None:
    target, csv_dir = tmp_path / "run.mcap", tmp_path / "csv"
    target.write_bytes(b"the previous run")
    before = writer_threads()
    with pytest.raises(type(error)):
        _fail_while_writing(target, csv_dir, error)
    assert writer_threads() - before == set()
    assert target.read_bytes() == b"the previous run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_without_a_target_only_the_tables_are_sinks(tmp_path: Path) -> None:
    with run_outputs(None, tmp_path / "csv", force=False, geometry=GEOMETRY) as outputs:
        assert outputs.start_run("map", OutputParams(), METADATA) is None
        assert outputs.writer is None
        assert len(outputs.sinks) == 1  # frames.csv: no cell is tracked
        for record in records(2, cells=()):
            for sink in outputs.sinks:
                sink.write(record)
    assert [p.name for p in (tmp_path / "csv").iterdir()] == ["frames.csv"]
    assert (tmp_path / "csv" / "frames.csv").read_text().count("\n") == 3


def test_an_existing_output_is_kept_without_force(tmp_path: Path) -> None:
    (tmp_path / "csv").mkdir()
    (tmp_path / "csv" / "frames.csv").write_text("previous\n")
    with (
        pytest.raises(OutputError, match="exists already"),
        run_outputs(tmp_path / "run.mcap", tmp_path / "csv", force=False, geometry=GEOMETRY),
    ):
        pass
    assert (tmp_path / "csv" / "frames.csv").read_text() == "previous\n"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["csv", "frames.csv"]
