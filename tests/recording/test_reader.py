"""Readers: every format reads back the same topics and messages."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.well_known import MessageEncoding
from mcap.writer import Writer as McapWriter

from evlog.errors import RecordingError
from evlog.recording import RecordingFormat, open_recording
from evlog.ros import ros2_typestore
from tests.recording.recordings import (
    FORMATS,
    SEC,
    Spec,
    detections_3d,
    hark,
    scan,
    ssl,
    sst,
    tf,
    transform,
    write,
)

EXPECTED_FORMAT = {
    "mcap": RecordingFormat.MCAP_ROS2,
    "mcap-ros1": RecordingFormat.MCAP_ROS1,
    "ros2-db3": RecordingFormat.ROS2_BAG,
    "ros2-mcap": RecordingFormat.ROS2_BAG,
    "ros1": RecordingFormat.ROS1_BAG,
}


def specs() -> list[Spec]:
    out = [
        Spec("/tf_static", "tf2_msgs/msg/TFMessage", 0, tf(transform(0, "base", "laser", 1, 0, 0)))
    ]
    for i in range(1, 4):
        t = i * SEC // 10
        out.append(Spec("/scan", "sensor_msgs/msg/LaserScan", t, scan(t, "laser", [1.0, 2.5, 3.0])))
        out.append(
            Spec(
                "/people",
                "vision_msgs/msg/Detection3DArray",
                t + 1,
                detections_3d(t, "laser", [(1, 2)]),
            )
        )
    out.append(
        Spec("/ssl", "odas_ros_msgs/msg/OdasSslArrayStamped", 5, ssl(5, "mic", [(1, 0, 0, 0.4)]))
    )
    out.append(
        Spec("/sst", "odas_ros_msgs/msg/OdasSstArrayStamped", 6, sst(6, "mic", [(0, 1, 0, 0.7)]))
    )
    out.append(Spec("/hark", "hark_msgs/msg/HarkSource", 7, hark(7, "mic", [(90.0, 33.0)])))
    return out


def plain(message: Any) -> Any:
    """A decoded message as nested dicts, without ROS 1's Header.seq."""
    if hasattr(message, "__msgtype__"):
        fields = ros2_typestore().fielddefs[message.__msgtype__][1]
        return {name: plain(getattr(message, name)) for name, _ in fields}
    if isinstance(message, np.ndarray):
        return message.tolist()
    if isinstance(message, list):
        return [plain(item) for item in message]
    return message


def read_all(path: Path) -> list[tuple[str, str, int, Any]]:
    with open_recording(path) as recording:
        return [
            (m.topic, m.typename, m.log_time_ns, plain(m.message)) for m in recording.messages()
        ]


@pytest.mark.parametrize("fmt", FORMATS)
def test_topics_and_format(tmp_path: Path, fmt: str) -> None:
    path = write(tmp_path, fmt, specs())
    with open_recording(path) as recording:
        assert recording.format is EXPECTED_FORMAT[fmt]
        summary = {n: (i.typename, i.count, i.decodable) for n, i in recording.topics.items()}
    assert summary == {
        "/hark": ("hark_msgs/msg/HarkSource", 1, True),
        "/people": ("vision_msgs/msg/Detection3DArray", 3, True),
        "/scan": ("sensor_msgs/msg/LaserScan", 3, True),
        "/ssl": ("odas_ros_msgs/msg/OdasSslArrayStamped", 1, True),
        "/sst": ("odas_ros_msgs/msg/OdasSstArrayStamped", 1, True),
        "/tf_static": ("tf2_msgs/msg/TFMessage", 1, True),
    }


def test_every_format_reads_the_same_messages(tmp_path: Path) -> None:
    reference = read_all(write(tmp_path, "mcap", specs()))
    assert [m[2] for m in reference] == sorted(m[2] for m in reference)
    for fmt in FORMATS[1:]:
        assert read_all(write(tmp_path, fmt, specs())) == reference, fmt


def test_topics_filter_and_first_message(tmp_path: Path) -> None:
    with open_recording(write(tmp_path, "ros2-db3", specs())) as recording:
        assert [m.topic for m in recording.messages(["/scan"])] == ["/scan"] * 3
        first = recording.first_message("/people")
        assert first is not None
        assert first.message.detections[0].bbox.center.position.y == 2


@pytest.mark.parametrize("fmt", ["mcap", "mcap-ros1"])
def test_files_without_definitions_use_evlogs(tmp_path: Path, fmt: str) -> None:
    path = write(tmp_path, fmt, specs(), embed=False)
    with open_recording(path) as recording:
        assert not recording.topics["/ssl"].embedded_definition
        assert recording.topics["/ssl"].decodable
    assert read_all(path) == read_all(write(tmp_path, "mcap", specs(), name="ref"))


def _custom_mcap(path: Path, schema: bytes, typename: str, data: bytes) -> None:
    with path.open("wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="ros2")
        schema_id = writer.register_schema(typename, "ros2msg", schema) if schema is not None else 0
        channel = writer.register_channel("/x", MessageEncoding.CDR, schema_id)
        writer.add_message(channel, 1, data, 1)
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated


def test_the_files_own_definition_wins(tmp_path: Path) -> None:
    path = tmp_path / "own.mcap"
    typename = "odas_ros_msgs/msg/OdasSsl"
    schema = b"float64 x\nfloat64 y\nfloat64 z\nfloat64 e\nfloat64 extra\n"
    data = b"\x00\x01\x00\x00" + np.array([1, 2, 3, 0.5, 7], dtype="<f8").tobytes()
    _custom_mcap(path, schema, typename, data)
    with open_recording(path) as recording:
        message = next(iter(recording.messages())).message
    assert (message.x, message.e, message.extra) == (1.0, 0.5, 7.0)


def test_unknown_type_without_definition(tmp_path: Path) -> None:
    path = tmp_path / "unknown.mcap"
    _custom_mcap(path, b"", "acme_msgs/msg/Widget", b"\x00\x01\x00\x00")
    with open_recording(path) as recording:
        assert not recording.topics["/x"].decodable
        with pytest.raises(RecordingError, match=r"'/x'.*'acme_msgs/msg/Widget'.*schemas"):
            list(recording.messages(["/x"]))
        assert [m[0] for m in recording.raw_messages(["/x"])] == ["/x"]


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("missing.mcap", None, "no such file"),
        ("garbage.mcap", b"not an mcap file at all", "not an MCAP file"),
        ("empty.mcap", b"", r"the file is empty \(0 bytes\)"),
        ("notes.txt", b"hello", "unknown recording format '.txt'"),
        ("garbage.bag", b"#ROSBAG V1.0\nnonsense", "not a ROS 1 bag: it starts with"),
    ],
)
def test_unreadable_files_are_recording_errors(
    tmp_path: Path, name: str, content: bytes | None, match: str
) -> None:
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(RecordingError, match=match):
        open_recording(path)


def test_folder_without_metadata_is_a_recording_error(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    with pytest.raises(RecordingError, match=r"no metadata\.yaml"):
        open_recording(tmp_path / "bag")


def test_unknown_topic_is_a_recording_error(tmp_path: Path) -> None:
    with (
        open_recording(write(tmp_path, "mcap", specs())) as recording,
        pytest.raises(RecordingError, match="no topic '/nope'"),
    ):
        list(recording.messages(["/nope"]))


@pytest.mark.parametrize("fmt", FORMATS)
def test_inputs_are_not_modified(tmp_path: Path, fmt: str) -> None:
    path = write(tmp_path, fmt, specs())
    files = sorted(p for p in ([path] if path.is_file() else path.rglob("*")) if p.is_file())

    def digest() -> list[tuple[str, str, float]]:
        return [
            (str(p), hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime) for p in files
        ]

    before = digest()
    read_all(path)
    assert digest() == before


@pytest.mark.parametrize("fmt", ["mcap", "mcap-ros1"])
def test_a_truncated_mcap_is_read_up_to_the_damage(tmp_path: Path, fmt: str) -> None:
    rng = np.random.default_rng(0)
    big = [
        Spec(
            "/scan",
            "sensor_msgs/msg/LaserScan",
            t,
            scan(t, "laser", rng.uniform(size=500).tolist()),
        )
        for t in range(1, 9)
    ]
    path = write(tmp_path, fmt, big, chunk_size=256)
    whole = read_all(path)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with open_recording(cut) as recording:
        assert recording.damage is not None
        assert " cut at byte " in recording.damage
    partial = read_all(cut)
    assert 0 < len(partial) < len(whole)
    assert partial == whole[: len(partial)]
