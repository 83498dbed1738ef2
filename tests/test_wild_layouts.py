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

from evlog.config import load_config
from evlog.output.run_reader import read_run_info, run_static_map
from evlog.pipeline import RunSummary, process_recording
from tests.recording.recordings import SEC, Spec, occupancy_grid, scan, tf, transform, write

TF = "tf2_msgs/msg/TFMessage"
SCAN = "sensor_msgs/msg/LaserScan"
MAP = "nav_msgs/msg/OccupancyGrid"
MS = SEC // 1000
SCANS = 30


def drive(*, map_frame: str | None = None, map_odom: bool = False) -> list[Spec]:
    """The robot at 0.5 m/s along x for 3 s, TF every 50 ms, a scan every 0.1 s.

    ``map_frame``: a 20 m x 20 m map (unknown but for a wall at x = 6 m) in that frame;
    ``map_odom``: a ``map -> odom`` link (odom 1 m along x in map).
    """
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0)))]
    if map_frame is not None:
        cells = np.full((80, 80), -1)
        cells[:, 64] = 100
        grid = occupancy_grid(0, map_frame, cells, 0.25, (-10.0, -10.0))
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
