"""Reading a run back: what it says about itself, and every frame as it was written.

Runs are written by the real run writer (:func:`~evlog.output.run_outputs.run_outputs`)
from a real filter's records, then read with :mod:`evlog.runs.run_reader` only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from evlog import __version__
from evlog.errors import RecordingError
from evlog.measurements import Pose2D, StaticMap
from evlog.output.output_params import OutputParams
from evlog.output.run_outputs import run_outputs
from evlog.output.run_writer import TOPICS
from evlog.runs.run_reader import (
    chunk_figures,
    read_run_info,
    run_frames,
    run_static_map,
)
from tests.output.records import CELLS, GEOMETRY, records

WALLS = StaticMap(GEOMETRY, np.eye(*GEOMETRY.shape, dtype=bool))
INPUTS = '[{"name": "rec.mcap", "sha256": "ab"}]'
METADATA = {"version": __version__, "config": "filter:\n  gamma: 0.3\n", "inputs": INPUTS}


def write_run(target: Path, frames: int, params: OutputParams) -> list[dict[str, object]]:
    """Write a run of ``frames`` records; what each record held, copied."""
    held: list[dict[str, object]] = []
    with run_outputs(target, None, force=False, geometry=GEOMETRY, cells=CELLS) as outputs:
        outputs.start_run("odom", params, METADATA, WALLS)
        for record in records(frames):
            for sink in outputs.sinks:
                sink.write(record)
            assert record.view is not None
            held.append(
                {
                    "stamp_ns": record.stamp_ns,
                    "perception": record.perception.planes.copy(),
                    "masses": record.planes.copy(),
                    "label": record.readings.label.copy(),
                    "decision": record.readings.decision.copy(),
                    "occupancy": record.readings.occupancy.copy(),
                    "sensor": record.view.pose,
                    "field_of_view": record.view.field_of_view.copy(),
                }
            )
    return held


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict[str, object]]]:
    target = tmp_path_factory.mktemp("reader") / "run.mcap"
    return target, write_run(target, 4, OutputParams(every=2))


def test_the_run_says_what_it_is(run: tuple[Path, list[dict[str, object]]]) -> None:
    path, _ = run
    info = read_run_info(path)
    assert (info.path, info.version, info.frame_id) == (path, __version__, "odom")
    assert info.config == {"filter": {"gamma": 0.3}}
    assert info.inputs == [{"name": "rec.mcap", "sha256": "ab"}]
    # output.every=2: frames 0 and 2, and the last frame's grid
    assert (info.geometry, info.frames, info.grids) == (GEOMETRY, 4, 3)
    assert info.messages[TOPICS["perception"]] == 4
    assert info.messages[TOPICS["grid"]] == 3
    assert info.same_layouts  # written by this evlog
    walls = run_static_map(info)
    assert walls is not None
    assert walls.geometry == GEOMETRY
    np.testing.assert_array_equal(walls.occupied, WALLS.occupied)


def test_every_frame_reads_back_as_written(run: tuple[Path, list[dict[str, object]]]) -> None:
    path, held = run
    frames = list(run_frames(read_run_info(path)))
    assert [f.stamp_ns for f in frames] == [h["stamp_ns"] for h in held]
    for index, (frame, written) in enumerate(zip(frames, held, strict=True)):
        assert frame.perception is not None
        np.testing.assert_array_equal(frame.perception.planes, written["perception"])
        sensor, pose = frame.sensor, written["sensor"]
        assert sensor is not None
        assert isinstance(pose, Pose2D)
        assert (sensor.x, sensor.y, sensor.yaw) == pytest.approx((pose.x, pose.y, pose.yaw))
        assert frame.field_of_view is not None
        np.testing.assert_array_equal(frame.field_of_view, written["field_of_view"])
        assert frame.stats is not None
        assert frame.stats.frame == index
        assert frame.timeline is not None
        assert len(frame.timeline.cells) == len(CELLS)
        if index == 1:  # output.every=2: no grid at odd frames but the last (3)
            assert (frame.masses, frame.label, frame.decision, frame.occupancy) == (None,) * 4
            continue
        for layer in ("masses", "label", "decision", "occupancy"):
            np.testing.assert_array_equal(getattr(frame, layer), written[layer])


def test_skipped_layers_and_a_time_range(run: tuple[Path, list[dict[str, object]]]) -> None:
    path, held = run
    info = read_run_info(path)
    stamps = [int(str(h["stamp_ns"])) for h in held]
    frames = list(run_frames(info, skip=("perception", "timeline"), start_ns=stamps[1],
                             end_ns=stamps[3]))  # fmt: skip
    assert [f.stamp_ns for f in frames] == stamps[1:3]
    assert all(f.perception is None and f.timeline is None for f in frames)
    assert frames[1].masses is not None


def test_the_chunk_figures_are_the_summarys(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_run(path, 3, OutputParams(compression="lz4"))
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    assert summary.statistics is not None
    chunks = len(summary.chunk_indexes)
    figures = chunk_figures(path)
    assert figures.startswith(f"{chunks} chunks (lz4), ")
    assert figures.endswith(f", {summary.statistics.message_count} messages")
    stored = sum(c.compressed_size for c in summary.chunk_indexes)
    assert f" in {stored / 1024:.1f} KiB (" in figures


def test_what_is_not_a_run_is_refused_naming_the_file(tmp_path: Path) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("not an MCAP file")
    with pytest.raises(RecordingError, match=r"notes\.mcap: not an evlog run: not an MCAP file"):
        read_run_info(text)
    with pytest.raises(RecordingError, match=r"missing\.mcap: cannot open the run"):
        read_run_info(tmp_path / "missing.mcap")
