"""evlog process on bad input: what it reports, per run and per frame, and when it fails.

A damaged or odd recording is processed as far as it can be, and what was wrong is
in the run summary (the closing report), per frame in ``frames.csv`` and
``/evlog/frame_stats``; the run fails only when no frame can be made, or with
``strict`` when anything was wrong, and then writes nothing.
"""

from __future__ import annotations

import copy
import csv
import math
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from evlog.config import load_config
from evlog.errors import RecordingError
from evlog.output.frame_record import FRAME_COUNTS
from evlog.pipeline import SENSOR_REFUSED, StrictError, process_recording
from evlog.ros.typestore import ros2_typestore
from tests.recording.damage import chunks, drive, flip
from tests.recording.recordings import Spec, detections_3d, write


def nth(specs: list[Spec], topic: str, index: int) -> int:
    return [i for i, spec in enumerate(specs) if spec.topic == topic][index]


def odd_drive() -> list[Spec]:
    """The drive with NaN ranges in scan 1, NaN detections at scan 2, a skipped scan 4."""
    specs = copy.deepcopy(drive(frames=8))
    at = nth(specs, "/scan", 1)
    specs[at].fields["ranges"][:3] = [math.nan, math.nan, -1.0]
    at = nth(specs, "/people", 2)
    stamp = specs[at].fields["header"]["stamp"]
    specs[at] = specs[at]._replace(
        fields=detections_3d(stamp["sec"] * 10**9 + stamp["nanosec"], "laser", [(math.nan, 0)])
    )
    at = nth(specs, "/scan", 4)
    specs[at].fields["angle_increment"] = 0.0
    return specs


def process(source: Path, target: Path, *settings: str, **options: Any) -> Any:
    return process_recording(source, target, load_config(overrides=list(settings)), **options)


def frames_csv(folder: Path) -> list[dict[str, str]]:
    with (folder / "frames.csv").open() as stream:
        return list(csv.DictReader(stream))


def test_bad_readings_are_in_the_summary_and_on_their_frames(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", odd_drive())
    summary = process(source, tmp_path / "run.mcap", csv_dir=tmp_path / "csv")
    assert summary.frames == 7
    assert summary.skipped == {"unusable depth message (bad angle_increment)": 1}
    assert summary.reading.invalid == {
        ("/scan", "NaN range"): 2,
        ("/scan", "negative range"): 1,
        ("/scan", "bad angle_increment"): 1,
        ("/people", "non-finite detection position"): 1,
    }
    assert summary.problems() == [
        "skipped 1 frame(s): unusable depth message (bad angle_increment)",
        "/people: 1 x non-finite detection position",
        "/scan: 2 x NaN range",
        "/scan: 1 x bad angle_increment",
        "/scan: 1 x negative range",
    ]
    rows = frames_csv(tmp_path / "csv")
    assert list(rows[0])[-len(FRAME_COUNTS) :] == list(FRAME_COUNTS)
    column = {name: [int(row[name]) for row in rows] for name in FRAME_COUNTS}
    assert column["invalid_ranges"] == [0, 3, 0, 0, 0, 0, 0]
    assert column["detections_dropped"] == [0, 0, 1, 0, 0, 0, 0]
    assert column["skipped_before"] == [0, 0, 0, 0, 1, 0, 0]
    assert summary.totals.invalid_ranges == 3
    # the same counts on /evlog/frame_stats
    with AnyReader([tmp_path / "run.mcap"], default_typestore=ros2_typestore()) as reader:
        connections = [c for c in reader.connections if c.topic == "/evlog/frame_stats"]
        # rosbags types deserialize as object: the classes are generated at run time
        stats: list[Any] = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections)
        ]
    assert [s.detections_dropped for s in stats] == column["detections_dropped"]
    assert [s.skipped_before for s in stats] == column["skipped_before"]


def test_a_clean_recording_has_no_problems(tmp_path: Path) -> None:
    summary = process(write(tmp_path, "mcap", drive()), tmp_path / "run.mcap", strict=True)
    assert summary.problems() == []
    assert summary.frames == 20


def damaged_drive(tmp_path: Path) -> Path:
    source = write(tmp_path, "mcap", drive(), chunk_size=2048)
    offset, length = chunks(source)[len(chunks(source)) // 2]
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(flip(source.read_bytes(), offset + length // 2))
    return damaged


def test_a_damaged_recording_is_processed_as_far_as_it_reads(tmp_path: Path) -> None:
    summary = process(damaged_drive(tmp_path), tmp_path / "run.mcap")
    assert 0 < summary.frames < 20
    assert summary.reading.damage is not None
    assert "unreadable" in summary.reading.damage
    read, listed = summary.reading.lost["/scan"]
    assert (read, listed) == (summary.frames, 20)
    problems = summary.problems()
    assert problems[0].startswith("damaged recording: chunk at byte")
    assert f"/scan: read {read} of the 20 messages the index lists" in problems
    assert (tmp_path / "run.mcap").stat().st_size > 0


@pytest.mark.parametrize("existing", [False, True])
def test_strict_writes_nothing_and_keeps_what_was_there(tmp_path: Path, existing: bool) -> None:
    target, csv_dir = tmp_path / "out" / "run.mcap", tmp_path / "out" / "csv"
    if existing:
        csv_dir.mkdir(parents=True)
        target.write_bytes(b"the previous run")
        (csv_dir / "frames.csv").write_text("previous\n")
    with pytest.raises(
        StrictError, match=r"--strict: damaged recording: .* more; no output"
    ) as err:
        process(damaged_drive(tmp_path), target, csv_dir=csv_dir, strict=True, force=True)
    assert err.value.summary.frames > 0  # the whole report is there for the caller
    assert err.value.summary.reading.damage is not None
    if existing:
        assert target.read_bytes() == b"the previous run"
        assert (csv_dir / "frames.csv").read_text() == "previous\n"
        assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["csv", "run.mcap"]
        assert [p.name for p in csv_dir.iterdir()] == ["frames.csv"]
    else:
        assert [p.name for p in (tmp_path / "out").rglob("*")] == []


def test_strict_fails_on_one_bad_reading(tmp_path: Path) -> None:
    with pytest.raises(StrictError, match=r"skipped 1 frame\(s\): unusable depth message"):
        process(write(tmp_path, "mcap", odd_drive()), tmp_path / "run.mcap", strict=True)
    assert not (tmp_path / "run.mcap").exists()


def test_nothing_usable_is_an_error_that_says_why(tmp_path: Path) -> None:
    specs = [s for s in drive(frames=4) if not s.topic.startswith("/tf")]
    specs += [
        Spec("/tf", "tf2_msgs/msg/TFMessage", 1, {"transforms": []}),  # a pose topic, empty
    ]
    with pytest.raises(RecordingError, match=r"no frame could be made \(skipped 4 frame\(s\)"):
        process(write(tmp_path, "mcap", specs), tmp_path / "run.mcap", "inputs.world_frame=map")
    assert not (tmp_path / "run.mcap").exists()


def test_sensor_model_refusals_are_one_reason_with_an_example(tmp_path: Path) -> None:
    specs = copy.deepcopy(drive(frames=5))
    for i in (1, 3):
        specs[nth(specs, "/scan", i)].fields["range_max"] = math.inf  # no video.max_range
    summary = process(write(tmp_path, "mcap", specs), tmp_path / "run.mcap")
    assert summary.frames == 3
    assert summary.skipped == {SENSOR_REFUSED: 2}
    assert "range_max inf" in summary.examples[SENSOR_REFUSED]
    assert summary.problems()[0].startswith(f"skipped 2 frame(s): {SENSOR_REFUSED} (first: ")
    # with a model range, such scans are fine
    summary = process(write(tmp_path, "mcap", specs, name="b"), tmp_path / "b.mcap",
                      "video.max_range=5.0")  # fmt: skip
    assert (summary.frames, summary.skipped) == (5, {})


def test_a_map_lost_to_damage_is_a_recording_error(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", drive(), chunk_size=2048)
    with source.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    [map_channel] = [i for i, c in summary.channels.items() if c.topic == "/map"]
    [chunk] = [c for c in summary.chunk_indexes if map_channel in c.message_index_offsets]
    offset, length = chunk.chunk_start_offset, chunk.chunk_length
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(flip(source.read_bytes(), offset + length // 2))
    with pytest.raises(RecordingError, match=r"no static map .* damaged recording"):
        process(damaged, tmp_path / "run.mcap")
    summary = process(damaged, tmp_path / "run.mcap", "grid.resolution=0.2",
                      "grid.size=[4, 4]", "grid.origin=[-2, -2]")  # fmt: skip
    assert summary.frames > 0


def test_a_run_whose_every_frame_is_refused_writes_nothing(tmp_path: Path) -> None:
    specs = copy.deepcopy(drive(frames=3))
    for i in range(3):
        specs[nth(specs, "/scan", i)].fields["range_max"] = math.inf
    with pytest.raises(
        RecordingError, match=rf"no frame could be made \(skipped 3 frame\(s\): {SENSOR_REFUSED}"
    ):
        process(write(tmp_path, "mcap", specs), tmp_path / "out" / "run.mcap")
    assert not (tmp_path / "out").exists()
