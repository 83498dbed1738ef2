"""Recordings laid out as robots in the wild lay them out, processed with no options.

Small bags written with rosbags (:mod:`tests.recording.recordings`): a robot drives
along x in ``odom`` with its laser 0.2 m ahead of ``base_link``; the variants add a
map in a frame off the sensor's TF tree, a large mostly unknown map, several scan
topics and an empty one. See docs/recordings.md for the rules they check.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import RecordingError
from evlog.pipeline import RunSummary, process_recording
from evlog.recording.reach import ReachHistogram
from evlog.runs.run_reader import read_run_info, run_static_map
from tests.recording.recordings import (
    SEC,
    Spec,
    occupancy_grid,
    point_cloud,
    scan,
    tf,
    transform,
    write,
)

TF = "tf2_msgs/msg/TFMessage"
SCAN = "sensor_msgs/msg/LaserScan"
MAP = "nav_msgs/msg/OccupancyGrid"
MS = SEC // 1000
SCANS = 30


def drive(
    *, map_frame: str | None = None, map_odom: bool = False, map_size: float = 20.0
) -> list[Spec]:
    """The robot at 0.5 m/s along x for 3 s, TF every 50 ms, a scan every 0.1 s (3 m).

    ``map_frame``: a ``map_size`` square map centred on 0 (cells of 0.25 m, unknown but
    for a wall at x = 4 m) in that frame; ``map_odom``: a ``map -> odom`` link (odom 1 m
    along x in map).
    """
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0)))]
    if map_frame is not None:
        side = round(map_size / 0.25)
        cells = np.full((side, side), -1)
        cells[:, round((4.0 + map_size / 2) / 0.25)] = 100
        grid = occupancy_grid(0, map_frame, cells, 0.25, (-map_size / 2, -map_size / 2))
        specs.append(Spec("/map", MAP, 0, grid))
    for i in range(70):
        t = i * 50 * MS
        links = [transform(t, "odom", "base_link", 0.5 * t / SEC, 0.0, 0.0)]
        if map_odom:
            links.append(transform(t, "map", "odom", 1.0, 0.0, 0.0))
        specs.append(Spec("/tf", TF, t, tf(*links)))
    angles = np.linspace(-math.pi / 2, math.pi / 2, 31)
    for i in range(1, SCANS + 1):
        t = i * 100 * MS + 5 * MS
        fields = scan(t, "laser", [3.0] * len(angles), -math.pi / 2, math.pi / 30, 0.1, 8.0)
        specs.append(Spec("/scan", SCAN, t + MS, fields))
    return specs


def process(source: Path, target: Path, *settings: str) -> RunSummary:
    return process_recording(source, target, load_config(overrides=list(settings)))


def note(summary: RunSummary, start: str) -> str:
    (line,) = [n for n in summary.notes if n.startswith(start)]
    return line


@pytest.mark.parametrize("fmt", ["ros1", "ros2-db3"])
def test_a_map_off_the_sensors_tree_is_left_out_and_the_grid_is_in_the_root(
    tmp_path: Path, fmt: str
) -> None:
    source = write(tmp_path, fmt, drive(map_frame="map"))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == SCANS
    assert summary.problems() == []
    info = read_run_info(tmp_path / "run.mcap")
    assert info.frame_id == "odom"
    assert note(summary, "map: ") == (
        "map: none: /map is left out: its frame 'map' is not in the depth sensor's TF tree "
        "(no link joins it to 'laser'); the grid is in 'odom', the root of the sensor's tree"
    )
    assert note(summary, "world frame") == (
        "world frame 'odom': the root of the depth sensor's TF chain (the map topic /map is "
        "left out)"
    )
    assert "from the trajectory" in summary.notes[0]
    assert run_static_map(info) is None


def test_a_map_joined_to_the_tree_is_the_world(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", drive(map_frame="map", map_odom=True))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == SCANS
    assert read_run_info(tmp_path / "run.mcap").frame_id == "map"
    assert note(summary, "map: ").startswith("map: /map (the only")


def test_a_map_in_another_frame_than_the_named_world_is_left_out(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", drive(map_frame="map", map_odom=True))
    summary = process(source, tmp_path / "run.mcap", "inputs.world_frame=odom")
    assert read_run_info(tmp_path / "run.mcap").frame_id == "odom"
    assert note(summary, "map: ") == (
        "map: none: /map is left out: it is in 'map', and the grid in 'odom' (inputs.world_frame)"
    )


def test_a_map_frame_in_a_tree_apart_from_the_sensors_is_left_out(tmp_path: Path) -> None:
    specs = drive(map_frame="map")
    specs.append(Spec("/tf", TF, 10 * MS, tf(transform(10 * MS, "map", "elevator", 0, 0, 0))))
    source = write(tmp_path, "ros1", specs)
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == SCANS
    assert read_run_info(tmp_path / "run.mcap").frame_id == "odom"
    line: Any = note(summary, "map: ")
    assert line.startswith("map: none: /map is left out: the depth sensor's frame 'laser' is")


CLOUD = "sensor_msgs/msg/PointCloud2"


def several_depth_topics(*, names: tuple[str, str] = ("/scan", "/laser_b")) -> list[Spec]:
    """The drive with its scans on ``names[0]``, each repeated 10 ms later on
    ``names[1]`` (restamped 0.2 s earlier, as the Neato driver's ``/stable_scan``), and a
    cloud of the scan's end points in ``odom`` (a projected scan)."""
    raw, copy = names
    specs = []
    for spec in drive():
        if spec.topic != "/scan":
            specs.append(spec)
            continue
        specs.append(Spec(raw, SCAN, spec.log_time_ns, spec.fields))
        again = dict(spec.fields)
        stamp = spec.fields["header"]["stamp"]
        ns = stamp["sec"] * SEC + stamp["nanosec"] - 200 * MS
        again["header"] = {"stamp": {"sec": ns // SEC, "nanosec": ns % SEC}, "frame_id": "laser"}
        specs.append(Spec(copy, SCAN, spec.log_time_ns + 10 * MS, again))
        points = np.array([[2.0, y, 0.0] for y in np.linspace(-1, 1, 9)])
        cloud = point_cloud(ns, "odom", points)
        specs.append(Spec("/projected_scan", CLOUD, spec.log_time_ns + 12 * MS, cloud))
    return specs


def test_of_several_depth_topics_the_raw_scan_is_chosen_by_the_messages(tmp_path: Path) -> None:
    # names that hint nothing: the copy is told by its readings, the cloud by its frame
    empty = [("/a_scan", SCAN)]
    source = write(tmp_path, "ros1", several_depth_topics(), empty=empty)
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == SCANS
    assert note(summary, "depth: ") == (
        "depth: /scan (of 4 depth topics, by the rule: a LaserScan over a depth image over a "
        "cloud, the raw topic over a derived one, then the most messages; /laser_b: repeats "
        "/scan's readings, published after it; /projected_scan: a cloud, in 'odom', a root "
        "frame of the pose tree: projected; /a_scan: no messages; name another with --set "
        "inputs.depth=/laser_b)"
    )
    roles = read_run_info(tmp_path / "run.mcap").roles
    assert roles["depth"] == "/scan"
    assert roles["world_frame"] == "odom"
    assert roles["grid"]["source"] == "the trajectory"


def test_the_copy_loses_whatever_its_name(tmp_path: Path) -> None:
    # the raw topic's name hints "derived"; its readings come first all the same
    source = write(tmp_path, "ros2-db3", several_depth_topics(names=("/scan_filtered", "/scan")))
    summary = process(source, tmp_path / "run.mcap")
    assert note(summary, "depth: ").startswith("depth: /scan_filtered (of 3 depth topics")


def test_between_two_lasers_the_one_with_more_messages_wins(tmp_path: Path) -> None:
    specs = drive()
    scans = [s for s in specs if s.topic == "/scan"]
    for spec in scans[::2]:  # another laser, at half the rate, with its own readings
        fields = dict(spec.fields) | {"ranges": [2.5] * len(spec.fields["ranges"])}
        specs.append(Spec("/rear_scan", SCAN, spec.log_time_ns + 3 * MS, fields))
    summary = process(write(tmp_path, "ros1", specs), tmp_path / "run.mcap")
    assert note(summary, "depth: ").startswith("depth: /scan (of 2 depth topics")
    assert f"/rear_scan: fewer messages ({SCANS // 2})" in note(summary, "depth: ")


def test_an_empty_topic_is_never_chosen_nor_suggested(tmp_path: Path) -> None:
    specs = [s for s in drive() if s.topic != "/scan"]
    source = write(tmp_path, "ros1", specs, empty=[("/scan", SCAN), ("/stable_scan", SCAN)])
    with pytest.raises(RecordingError, match="no depth topic with messages: /scan, /stable_scan"):
        process(source, tmp_path / "run.mcap")
    specs = drive()
    source = write(tmp_path, "ros1", specs, name="one", empty=[("/aaa", SCAN)])
    summary = process(source, tmp_path / "one.mcap")
    assert note(summary, "depth: ") == (
        "depth: /scan (the only sensor_msgs/msg/LaserScan topic for depth; /aaa: no messages)"
    )


def test_info_and_replay_show_the_runs_roles(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", drive(map_frame="map"))
    process(source, tmp_path / "run.mcap")
    result = CliRunner().invoke(cli, ["info", str(tmp_path / "run.mcap")])
    assert result.exit_code == 0, result.output
    assert "roles:\n  depth: /scan (the only" in result.output
    assert "  map: none: /map is left out: its frame 'map'" in result.output
    assert "  world frame 'odom': the root of the depth sensor's TF chain" in result.output
    target = tmp_path / "again.mcap"
    result = CliRunner().invoke(cli, ["replay", str(tmp_path / "run.mcap"), "-o", str(target)])
    assert result.exit_code == 0, result.output
    assert (
        "  the run's roles: depth /scan, humans none, sound none, pose TF (/tf, /tf_static), "
        "map none; world frame 'odom'; grid " in result.output
    )
    assert read_run_info(target).roles == read_run_info(tmp_path / "run.mcap").roles


def test_the_margin_is_the_reach_the_scans_show_not_range_max(tmp_path: Path) -> None:
    summary = process(write(tmp_path, "ros1", drive()), tmp_path / "run.mcap")
    # every return is 3 m (range_max 8 m): the laser's x 0.2..1.925 m, y 0, grown by 3.01 m
    assert note(summary, "grid margin") == (
        "grid margin 3.01 m: 99 % of the 930 finite returns read lie within 3.01 m "
        "(range_max 8 m, grid.auto_margin bounds it)"
    )
    g = read_run_info(tmp_path / "run.mcap").geometry
    assert (g.origin_x, g.origin_y) == (-2.85, -3.05)
    assert (g.cols, g.rows) == (156, 122)  # x -2.85..4.95 m, y -3.05..3.05 m
    roles = read_run_info(tmp_path / "run.mcap").roles
    assert roles["grid"]["margin"] == note(summary, "grid margin")


def test_a_large_mostly_unknown_map_is_cut_to_what_the_sensor_sees(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", drive(map_frame="map", map_odom=True, map_size=100.0))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == SCANS
    assert (
        "from the recording's map topic, cut to what the sensor sees (its positions "
        in (summary.notes[0])
    )
    info = read_run_info(tmp_path / "run.mcap")
    g = info.geometry
    assert g.resolution == 0.25
    # the laser's x 1.2..2.925 m, y 0 in map, grown by 3.01 m, on the map's cells
    assert (g.origin_x, g.origin_y, g.cols, g.rows) == (-2.0, -3.25, 32, 26)
    walls = run_static_map(info)
    assert walls is not None  # the map's walls, cut with it
    assert walls.geometry == g
    wall_col = round((4.0 - g.origin_x) / g.resolution)
    assert walls.occupied[:, wall_col].all()
    assert walls.occupied.sum() == g.rows


def test_a_map_the_sensor_sees_much_of_keeps_its_grid(tmp_path: Path) -> None:
    source = write(tmp_path, "ros1", drive(map_frame="map", map_odom=True, map_size=10.0))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.notes[0].startswith(
        "grid 40 rows x 40 columns of 0.25 m, from the recording's map topic: x -5.0..5.0 m"
    )


def test_the_reach_is_the_percentile_of_the_returns() -> None:
    rng = np.random.default_rng(7)
    ranges = rng.uniform(0.0, 20.0, 10_000)
    histogram = ReachHistogram()
    for part in np.array_split(np.concatenate([ranges, [np.inf, np.nan, -1.0]]), 7):
        histogram.add(part, 0.05, 30.0)
    kept = ranges[ranges >= 0.05]
    assert histogram.returns == kept.size
    reach = histogram.reach(99.0)
    assert reach is not None
    assert np.percentile(kept, 99.0) <= reach <= np.percentile(kept, 99.0) + 0.011
    assert ReachHistogram().reach() is None
