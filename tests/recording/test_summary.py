"""``evlog info``: the typed summary and the click command."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from evlog.cli import cli
from evlog.recording.summary import format_summary, summarize
from tests.recording.recordings import SEC, Spec, detections_3d, scan, tf, transform, write

TF = "tf2_msgs/msg/TFMessage"


def recording(tmp_path: Path, *, two_people: bool = False) -> Path:
    """Two scans (/scan, /scan2: evlog chooses by its rule), one people topic or two."""
    specs = [
        Spec("/tf", TF, t * SEC // 10, tf(transform(t * SEC // 10, "map", "laser", 0, 0, 0)))
        for t in range(5)
    ]
    specs += [
        Spec("/scan", "sensor_msgs/msg/LaserScan", SEC // 10, scan(SEC // 10, "laser", [1.0]))
    ]
    specs += [
        Spec("/scan2", "sensor_msgs/msg/LaserScan", SEC // 5, scan(SEC // 5, "laser2", [1.0]))
    ]
    specs += [
        Spec(
            "/people",
            "vision_msgs/msg/Detection3DArray",
            3 * SEC // 10,
            detections_3d(0, "laser", []),
        )
    ]
    if two_people:
        specs += [
            Spec("/people2", "vision_msgs/msg/Detection3DArray", SEC, detections_3d(0, "laser", []))
        ]
    specs += [Spec("/chatter", "std_msgs/msg/String", 2, {"data": "x"})]
    return write(tmp_path, "ros2-db3", specs)


def test_summary(tmp_path: Path) -> None:
    summary = summarize(recording(tmp_path))
    topics = {t.name: t for t in summary.topics}
    assert (topics["/tf"].count, topics["/tf"].start_ns, topics["/tf"].end_ns) == (
        5,
        0,
        4 * SEC // 10,
    )
    assert topics["/tf"].role == "pose (TF)"
    assert topics["/people"].role == "humans"
    assert topics["/chatter"].role is None
    assert "plays no role" in topics["/chatter"].note
    assert summary.roles.problems == {}
    assert summary.duration_s == 0.4
    text = format_summary(summary)
    assert "depth: /scan (of 2 depth topics, by the rule: " in text
    assert "/scan2: after it by name; name another with --set inputs.depth=/scan2)" in text
    ambiguous = summarize(recording(tmp_path / "two", two_people=True))
    text = format_summary(ambiguous)
    assert "PROBLEM: several topics can be the humans input: /people, /people2" in text


def test_info_command(tmp_path: Path) -> None:
    path = recording(tmp_path)
    result = CliRunner().invoke(cli, ["info", str(path), "--set", "inputs.depth=/scan2"])
    assert result.exit_code == 0, result.output
    assert "depth: /scan2 (inputs.depth)" in result.output
    assert "/chatter: type 'std_msgs/msg/String' plays no role in evlog" in result.output
    assert "ROS 2 bag folder" in result.output


def test_info_help_has_an_example() -> None:
    result = CliRunner().invoke(cli, ["info", "--help"])
    assert result.exit_code == 0
    assert "evlog info sample_data/paper.mcap" in result.output


def test_info_on_a_broken_file_is_one_line_and_exit_1(tmp_path: Path) -> None:
    path = tmp_path / "broken.mcap"
    path.write_bytes(b"\x89MCAP0\r\n garbage")
    result = CliRunner().invoke(cli, ["info", str(path)])
    assert result.exit_code == 1
    assert result.output.startswith("evlog: error: ")
    assert "Traceback" not in result.output


def test_info_bad_setting_is_a_usage_error(tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["info", str(recording(tmp_path)), "--set", "inputs.dpeth=/a"])
    assert result.exit_code == 2
    assert "did you mean 'inputs.depth'?" in result.output
