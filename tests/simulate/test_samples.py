"""The bundled samples: their topics and types, decoded by rosbags and by mcap."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from evlog.simulate.samples import SAMPLES, Sample, differences, sample_dir
from evlog.simulate.writers import RecordingFormat
from tests.simulate.recordings import any_reader_messages, mcap_messages, topic_types

SAMPLE_DIR = sample_dir()
COMMON = {
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/odas/ssl": "odas_ros_msgs/msg/OdasSslArrayStamped",
    "/evlog/ground_truth": "evlog_msgs/msg/GroundTruth",
}
EXPECTED_TOPICS = {
    "paper": {
        **COMMON,
        "/scan": "sensor_msgs/msg/LaserScan",
        "/humans": "vision_msgs/msg/Detection3DArray",
    },
    "corridor": {
        **COMMON,
        "/scan": "sensor_msgs/msg/LaserScan",
        "/people/detections": "vision_msgs/msg/Detection3DArray",
    },
    "occlusion": {
        **COMMON,
        "/scan": "sensor_msgs/msg/LaserScan",
        "/humans": "vision_msgs/msg/Detection3DArray",
    },
    "depth_camera": {
        **COMMON,
        "/camera/depth/image_rect_raw": "sensor_msgs/msg/Image",
        "/camera/depth/camera_info": "sensor_msgs/msg/CameraInfo",
        "/camera/color/detections": "vision_msgs/msg/Detection2DArray",
    },
}
FRAMES = {"paper": 26, "corridor": 600, "occlusion": 200, "depth_camera": 100}


def _id(sample: Sample) -> str:
    return sample.output


@pytest.mark.parametrize("sample", SAMPLES, ids=_id)
def test_topics_and_types(sample: Sample) -> None:
    assert topic_types(SAMPLE_DIR / sample.output) == EXPECTED_TOPICS[sample.scenario]


@pytest.mark.parametrize("sample", SAMPLES, ids=_id)
def test_rosbags_decodes_every_message(sample: Sample) -> None:
    counts: Counter[str] = Counter()
    last_log_time = 0
    for topic, _type, log_time, message in any_reader_messages(SAMPLE_DIR / sample.output):
        assert message is not None
        assert log_time >= last_log_time  # written in log order
        last_log_time = log_time
        counts[topic] += 1
    frames = FRAMES[sample.scenario]
    assert counts["/evlog/ground_truth"] == frames
    assert counts["/odas/ssl"] == frames
    assert counts["/tf_static"] == counts["/map"] == 1


MCAP_SAMPLES = [sample for sample in SAMPLES if sample.format is RecordingFormat.MCAP]


@pytest.mark.parametrize("sample", MCAP_SAMPLES, ids=_id)
def test_mcap_ros2_decodes_every_message(sample: Sample) -> None:
    path = SAMPLE_DIR / sample.output
    decoded = list(mcap_messages(path))
    assert len(decoded) == sum(1 for _ in any_reader_messages(path))
    assert {topic: schema for topic, schema, _, _ in decoded} == EXPECTED_TOPICS[sample.scenario]


@pytest.mark.parametrize("sample", MCAP_SAMPLES, ids=_id)
def test_header_stamps_precede_log_times(sample: Sample) -> None:
    """Sensors stamp at measurement time and are logged later (their latency)."""
    for topic, _type, log_time, message in mcap_messages(SAMPLE_DIR / sample.output):
        header = getattr(message, "header", None)
        if header is None or topic in ("/evlog/ground_truth", "/map"):
            continue
        stamp = header.stamp.sec * 10**9 + header.stamp.nanosec
        assert 0 < log_time - stamp < 10**8, topic


def test_the_samples_stay_small() -> None:
    sizes = [
        sum(item.stat().st_size for item in path.rglob("*"))
        if path.is_dir()
        else path.stat().st_size
        for path in (SAMPLE_DIR / sample.output for sample in SAMPLES)
    ]
    assert sum(sizes) < 20 * 2**20


def test_the_committed_samples_are_what_the_code_writes() -> None:
    """Golden files: run `make samples` after changing the simulation."""
    assert differences(SAMPLE_DIR) == []


def test_the_paper_sample_is_the_same_in_three_formats() -> None:
    def messages(path: Path) -> list[tuple[str, int]]:
        return [(topic, log_time) for topic, _, log_time, _ in any_reader_messages(path)]

    reference = messages(SAMPLE_DIR / "paper.mcap")
    assert messages(SAMPLE_DIR / "paper.bag") == reference
    assert messages(SAMPLE_DIR / "paper_ros2") == reference
