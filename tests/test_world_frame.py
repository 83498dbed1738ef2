"""The world frame: named or chosen, it is the ``frame_id`` of every output topic.

Recordings are written with the real writers, processed by ``process_recording``,
and the run MCAP is read back with mcap's reader and mcap-ros2's decoder. The real
robot bags of ``../shared/real`` are processed too when they are there.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import RecordingError
from evlog.pipeline import RunSummary, process_recording
from evlog.recording import RecordingOptions, frames, open_recording
from tests.recording.recordings import SEC, Spec, scan, tf, transform, write

MS = SEC // 1000
SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"
GRID = ["grid.resolution=0.25", "grid.size=[8, 8]", "grid.origin=[-4, -4]"]
REAL = Path(__file__).resolve().parents[2] / "shared" / "real"


def robot(count: int = 12, map_odom_shift: int = 0) -> list[Spec]:
    """A robot driving along x in odom, odom 1 m along x in map."""
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0)))]
    for i in range(count + 3):
        t = i * 100 * MS
        link = transform(t + map_odom_shift, "map", "odom", 1.0, 0.0, 0.0)
        specs.append(Spec("/tf", TF, t, tf(link)))
        specs.append(
            Spec("/tf", TF, t + MS, tf(transform(t, "odom", "base_link", t / SEC / 4, 0, 0)))
        )
    for i in range(1, count + 1):
        t = i * 100 * MS + 5 * MS
        ranges = [1.0, 1.5, 2.0]
        specs.append(Spec("/scan", SCAN, t + 2 * MS, scan(t, "laser", ranges, -0.5, 0.5)))
    return specs


def frame_ids(path: Path) -> Counter[tuple[str, str]]:
    """``(topic, frame_id)`` -> messages, for every message of the run that names a frame."""
    found: Counter[tuple[str, str]] = Counter()
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, message in reader.iter_decoded_messages():
            frame: Any = getattr(message, "frame_id", None)
            header = getattr(message, "header", None)
            if header is not None:
                frame = header.frame_id
            if frame is not None:
                found[(channel.topic, str(frame))] += 1
    return found


def process(source: Path, target: Path, *settings: str) -> RunSummary:
    return process_recording(source, target, load_config(overrides=[*GRID, *settings]))


def test_a_named_world_frame_is_every_outputs_frame_id(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", robot())
    summary = process(source, tmp_path / "odom.mcap", "inputs.world_frame=odom")
    ids = frame_ids(tmp_path / "odom.mcap")
    topics = {topic for topic, _ in ids}
    assert {"/evlog/grid", "/evlog/perception", "/evlog/occupancy", "/evlog/robot"} <= topics
    assert {frame for _, frame in ids} == {"odom"}
    assert "world frame 'odom': named by inputs.world_frame" in summary.notes
    # chosen: the TF tree holds map
    summary = process(source, tmp_path / "map.mcap")
    assert {frame for _, frame in frame_ids(tmp_path / "map.mcap")} == {"map"}
    assert "world frame 'map': the TF tree holds 'map'" in summary.notes


def test_a_map_odom_link_on_another_clock_writes_odom_and_says_why(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", robot(map_odom_shift=-3600 * SEC))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == 12
    assert summary.problems() == []
    assert {frame for _, frame in frame_ids(tmp_path / "run.mcap")} == {"odom"}
    (note,) = [n for n in summary.notes if n.startswith("world frame")]
    assert note.startswith("world frame 'odom': below the TF link map -> odom, stamped on")
    assert "3600.0 s behind /scan's header stamps" in note
    with pytest.raises(RecordingError, match=r"inputs\.world_frame 'map'.*map -> odom.*3600\.0 s"):
        process(source, tmp_path / "named.mcap", "inputs.world_frame=map")
    assert not (tmp_path / "named.mcap").exists()


def test_the_cli_exits_1_naming_the_link_and_the_offset(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", robot(map_odom_shift=2 * 3600 * SEC))
    grid = [item for setting in GRID for item in ("--set", setting)]
    target = tmp_path / "run.mcap"
    args = ["process", str(source), "-o", str(target), *grid]
    result = CliRunner().invoke(cli, [*args, "--set", "inputs.world_frame=map"])
    assert result.exit_code == 1, result.output
    assert "map -> odom" in result.output
    assert "7200.0 s ahead of /scan's header stamps" in result.output
    assert not target.exists()
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert "world frame 'odom': below the TF link map -> odom" in result.output


def test_a_depth_only_recording_is_a_fixed_sensor_in_its_own_frame(tmp_path: Path) -> None:
    specs = [s for s in robot() if s.topic == "/scan"]
    summary = process(write(tmp_path, "mcap", specs), tmp_path / "run.mcap")
    assert summary.frames == 12
    assert summary.problems() == []
    assert {frame for _, frame in frame_ids(tmp_path / "run.mcap")} == {"laser"}
    assert "world frame 'laser': the depth sensor's own frame (a fixed sensor)" in summary.notes
    (pose,) = [n for n in summary.notes if n.startswith("pose: ")]
    assert pose.startswith("pose: none: no TF, odometry or pose topic, so a fixed sensor")


needs_real = pytest.mark.skipif(
    not REAL.is_dir(), reason=f"the real robot bags are not there ({REAL} is absent)"
)


@needs_real
@pytest.mark.parametrize(
    ("name", "scans", "world"),
    [("corridor_odom_hokuyo.bag", 611, "odom"), ("legs_fixed_laser.bag", 1265, "laser")],
)
def test_every_scan_of_the_real_bags_makes_a_frame(name: str, scans: int, world: str) -> None:
    with open_recording(REAL / name) as recording:
        stream = frames(recording, RecordingOptions())
        made = sum(1 for _ in stream)
    stats = stream.stats
    assert made == scans
    assert stats.skipped == {}
    assert stream.world_frame == stats.world_frame == world
    assert {reason for _, reason in stats.invalid} <= {"NaN range", "range below range_min"}


@needs_real
def test_the_real_fixed_laser_is_processed_with_its_frame_named(tmp_path: Path) -> None:
    target = tmp_path / "legs.run.mcap"
    summary = process_recording(
        REAL / "legs_fixed_laser.bag",
        target,
        load_config(
            overrides=[
                "grid.resolution=0.2",
                "grid.size=[12, 12]",
                "grid.origin=[-6, -6]",
                "output.every=50",
            ]
        ),
    )
    assert summary.frames == 1265
    assert summary.skipped == {}
    assert {frame for _, frame in frame_ids(target)} == {"laser"}
