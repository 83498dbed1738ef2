"""Writing recordings: byte-identical output, atomic placement, errors."""

from __future__ import annotations

from pathlib import Path

import mcap.writer
import numpy as np
import pytest
import yaml

from evlog.errors import OutputError
from evlog.ros.typestore import ros1_typestore, ros2_typestore
from evlog.simulate import RecordingFormat, Scenario, load_scenario, parse_scenario, simulate
from evlog.simulate.message_builder import MessageBuilder
from evlog.simulate.samples import sample_dir
from tests.simulate.recordings import mcap_messages

FORMATS = list(RecordingFormat)


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(sample_dir() / "paper.yaml")


def _files(path: Path) -> dict[str, bytes]:
    if path.is_dir():
        return {item.name: item.read_bytes() for item in sorted(path.iterdir())}
    return {path.name: path.read_bytes()}


@pytest.mark.parametrize("fmt", FORMATS, ids=[fmt.value for fmt in FORMATS])
def test_same_scenario_and_seed_give_the_same_bytes(
    paper: Scenario, tmp_path: Path, fmt: RecordingFormat
) -> None:
    first = simulate(paper, tmp_path / "one" / "rec", fmt=fmt)
    second = simulate(paper, tmp_path / "two" / "rec", fmt=fmt)
    assert _files(first.path) == _files(second.path)
    assert first.bytes == second.bytes > 0


def test_another_seed_gives_other_noise(tmp_path: Path) -> None:
    corridor = load_scenario(sample_dir() / "occlusion.yaml")
    one = simulate(corridor, tmp_path / "a.mcap")
    other = simulate(load_scenario(sample_dir() / "occlusion.yaml", seed=99), tmp_path / "b.mcap")
    assert one.path.read_bytes() != other.path.read_bytes()


def test_summary_counts_every_topic(paper: Scenario, tmp_path: Path) -> None:
    summary = simulate(paper, tmp_path / "paper.mcap")
    assert summary.frames == 26
    assert summary.messages["/scan"] == 26
    assert summary.messages["/evlog/ground_truth"] == 26
    assert summary.messages["/tf_static"] == 1
    assert summary.messages["/map"] == 1
    # /tf at 10 Hz from one period before frame 0 to one after frame 25.
    assert summary.messages["/tf"] == 253
    assert summary.start_ns == paper.timing.start_ns - 10**9


def test_an_existing_output_is_kept_unless_forced(paper: Scenario, tmp_path: Path) -> None:
    target = tmp_path / "paper.mcap"
    target.write_bytes(b"precious")
    with pytest.raises(OutputError, match="exists already"):
        simulate(paper, target)
    assert target.read_bytes() == b"precious"
    simulate(paper, target, force=True)
    assert target.read_bytes().startswith(b"\x89MCAP")
    assert sorted(tmp_path.iterdir()) == [target]


def test_force_replaces_a_bag_folder(paper: Scenario, tmp_path: Path) -> None:
    target = tmp_path / "paper_ros2"
    simulate(paper, target, fmt=RecordingFormat.ROS2)
    (target / "stray.txt").write_text("old")
    simulate(paper, target, fmt=RecordingFormat.ROS2, force=True)
    assert sorted(item.name for item in target.iterdir()) == ["metadata.yaml", "paper_ros2.db3"]
    assert sorted(tmp_path.iterdir()) == [target]


def test_a_failure_leaves_nothing_behind(
    paper: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class BrokenError(Exception):
        pass

    def explode(*args: object, **kwargs: object) -> None:
        raise BrokenError

    # the recording's file is open when its first message fails to be written
    monkeypatch.setattr(mcap.writer.Writer, "add_message", explode)
    with pytest.raises(BrokenError):
        simulate(paper, tmp_path / "out" / "paper.mcap")
    assert list(tmp_path.iterdir()) == []  # the folder made for it went too


def test_an_unwritable_place_is_an_output_error(paper: Scenario, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OutputError, match="cannot write here"):
        simulate(paper, blocker / "paper.mcap")


def test_a_32fc1_depth_camera_writes_metres_and_no_reading_markers(tmp_path: Path) -> None:
    document = yaml.safe_load((sample_dir() / "depth_camera.yaml").read_text())
    document["time"]["frames"] = 3
    document["sensors"]["depth"]["encoding"] = "32FC1"
    document["sensors"]["depth"]["range_max"] = 4.0  # the wall, 5 m ahead, is too far
    summary = simulate(parse_scenario(document), tmp_path / "camera.mcap")
    images = [
        message
        for topic, _, _, message in mcap_messages(summary.path)
        if topic == "/camera/depth/image_rect_raw"
    ]
    assert len(images) == 3
    image = images[0]
    assert image.encoding == "32FC1"
    depth = np.frombuffer(bytes(image.data), dtype="<f4").reshape(image.height, image.width)
    assert np.all(depth == depth[0])  # a planar world: every row alike
    assert np.isposinf(depth[0]).any()  # beyond range_max
    finite = depth[0][np.isfinite(depth[0])]
    assert finite.size > 0
    assert np.all((finite >= 0.3) & (finite <= 4.0))


def test_the_builder_refuses_a_field_the_layout_lacks() -> None:
    builder = MessageBuilder(ros2_typestore())
    with pytest.raises(OutputError, match="sensor_msgs/msg/LaserScan has no field 'rangez'"):
        builder.build("sensor_msgs/msg/LaserScan", {"rangez": [1.0]})
    ros1 = MessageBuilder(ros1_typestore())
    header = ros1.header(5, "map", counter="/x")
    assert header["seq"] == 0
    assert ros1.header(6, "map", counter="/x")["seq"] == 1
    info = ros1.build("sensor_msgs/msg/CameraInfo", {"k": [1.0] * 9})
    assert list(info.K) == [1.0] * 9  # type: ignore[attr-defined]
