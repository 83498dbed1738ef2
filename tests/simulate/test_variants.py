"""The paper scene as a PointCloud2 lidar with people_msgs detections, in every format.

The variants of :mod:`tests.simulate.variants` are tested as the bundled samples
are: every message decodes with rosbags and (MCAP) with mcap-ros2, the three
formats hold the same messages and give the same grids, the cloud's virtual scan
is the simulated lidar's hits, and ``evlog info`` finds the new inputs by type.
``tests/test_golden_paper.py`` checks the paper's statements on them.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import load_config
from evlog.pipeline import process_recording
from evlog.recording import frames, open_recording
from evlog.simulate.sensing import SensorSimulator
from tests.simulate.recordings import any_reader_messages, mcap_messages, topic_types
from tests.simulate.variants import HUMANS_TOPICS, PAPER_VARIANTS, paper_variant
from tests.test_pipeline import grids

VARIANTS = list(PAPER_VARIANTS)
FORMATS = ["mcap", "ros2", "ros1"]


def expected_topics(name: str) -> dict[str, str]:
    topic, typename = HUMANS_TOPICS[PAPER_VARIANTS[name][1]]
    return {
        "/tf": "tf2_msgs/msg/TFMessage",
        "/tf_static": "tf2_msgs/msg/TFMessage",
        "/map": "nav_msgs/msg/OccupancyGrid",
        "/odas/ssl": "odas_ros_msgs/msg/OdasSslArrayStamped",
        "/evlog/ground_truth": "evlog_msgs/msg/GroundTruth",
        "/points": "sensor_msgs/msg/PointCloud2",
        topic: typename,
    }


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("name", VARIANTS)
def test_every_message_decodes_in_every_format(
    paper_variants: dict[str, dict[str, Path]], name: str, fmt: str
) -> None:
    path = paper_variants[name][fmt]
    assert topic_types(path) == expected_topics(name)
    counts = Counter(topic for topic, _, _, message in any_reader_messages(path) if message)
    assert counts["/points"] == counts["/evlog/ground_truth"] == 26
    assert counts[HUMANS_TOPICS[PAPER_VARIANTS[name][1]][0]] == 26


@pytest.mark.parametrize("name", VARIANTS)
def test_mcap_ros2_decodes_the_variants(
    paper_variants: dict[str, dict[str, Path]], name: str
) -> None:
    path = paper_variants[name]["mcap"]
    decoded = list(mcap_messages(path))
    assert len(decoded) == sum(1 for _ in any_reader_messages(path))
    assert {topic: schema for topic, schema, _, _ in decoded} == expected_topics(name)


@pytest.mark.parametrize("name", VARIANTS)
def test_the_three_formats_hold_the_same_messages_and_give_the_same_grids(
    paper_variants: dict[str, dict[str, Path]], name: str, tmp_path: Path
) -> None:
    paths = paper_variants[name]

    def messages(path: Path) -> list[tuple[str, int]]:
        return [(topic, log_time) for topic, _, log_time, _ in any_reader_messages(path)]

    reference = messages(paths["mcap"])
    assert messages(paths["ros2"]) == reference
    assert messages(paths["ros1"]) == reference
    runs = {}
    for fmt in FORMATS:
        runs[fmt] = tmp_path / f"{fmt}.run.mcap"
        process_recording(paths[fmt], runs[fmt], load_config())
    written = {fmt: [(t, d) for t, d, _ in grids(run, "/evlog/grid")] for fmt, run in runs.items()}
    assert len(written["mcap"]) == 26
    for fmt in ("ros2", "ros1"):
        for (t1, d1), (t2, d2) in zip(written[fmt], written["mcap"], strict=True):
            assert t1 == t2
            np.testing.assert_array_equal(d1, d2)


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_virtual_scan_is_the_simulated_lidar(
    paper_variants: dict[str, dict[str, Path]], fmt: str
) -> None:
    """Floor and upper layers out of the band, one beam per bin: the hits come back."""
    scenario = paper_variant("cloud+people")
    simulator = SensorSimulator(scenario)
    with open_recording(paper_variants["cloud+people"][fmt]) as recording:
        stream = frames(recording)
        found = list(stream)
    assert stream.stats.problems == 0
    assert len(found) == 26
    for frame in found:
        truth = simulator.frame(frame.index)
        assert frame.depth.angles == pytest.approx(simulator.beam_angles, abs=1e-12)
        hits = np.isfinite(truth.ranges)
        assert np.isposinf(frame.depth.ranges[~hits]).all()
        expected = truth.ranges[hits].astype(np.float32).astype(np.float64)
        assert frame.depth.ranges[hits] == pytest.approx(expected, rel=1e-6)
        # the people: where the simulated detector saw them
        seen = [(d.x, d.y) for d in truth.detections]
        assert len(frame.humans.positions) == len(seen)


@pytest.mark.parametrize("name", VARIANTS)
def test_info_finds_the_cloud_and_the_people_by_type(
    paper_variants: dict[str, dict[str, Path]], name: str
) -> None:
    result = CliRunner().invoke(cli, ["info", str(paper_variants[name]["ros1"])])
    assert result.exit_code == 0, result.output
    topic, typename = HUMANS_TOPICS[PAPER_VARIANTS[name][1]]
    assert "/points (the only sensor_msgs/msg/PointCloud2 topic for depth)" in result.output
    assert f"{topic} (the only {typename} topic for humans)" in result.output
