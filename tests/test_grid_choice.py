"""A grid without a map: chosen from the depth sensor's trajectory, completed, limited.

The recordings are written with the real libraries (:mod:`tests.recording.recordings`):
a robot whose laser sits 0.2 m ahead of ``base_link`` drives an L from (0, 0) to
(4, 0) to (4, 3) in ``odom``, so that its laser's positions span x 0.2..4.2 and y
0..3, and its scans reach 5 m.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import load_config, to_yaml
from evlog.errors import ConfigError, RecordingError
from evlog.grid_choice import describe_grid, grid_over, resolution_that_fits
from evlog.measurements import GridGeometry
from evlog.pipeline import process_recording
from evlog.recording.extent import FIRST_DEPTH_MESSAGES, Bounds, sensor_extent
from evlog.recording.reader import Recording, open_recording
from evlog.run_replay import replay
from evlog.runs.run_reader import read_run_info
from tests.recording.recordings import (
    SEC,
    Spec,
    occupancy_grid,
    odometry,
    scan,
    tf,
    transform,
    write,
)

TF = "tf2_msgs/msg/TFMessage"
SCAN = "sensor_msgs/msg/LaserScan"
ODOM = "nav_msgs/msg/Odometry"
MAP = "nav_msgs/msg/OccupancyGrid"
MS = SEC // 1000


def path_at(t: float) -> tuple[float, float]:
    """``base_link`` at ``t`` seconds: 1 m/s along x to (4, 0), then along y to (4, 3)."""
    return (t, 0.0) if t <= 4 else (4.0, min(t - 4, 3.0))


def l_drive(*, odom_topic: bool = False, with_map: bool = False, scans: int = 70) -> list[Spec]:
    """The L drive: TF odom -> base_link every 50 ms (or /odom), a scan every 0.1 s."""
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0)))]
    if with_map:
        grid = np.zeros((40, 60))
        specs.append(Spec("/map", MAP, 0, occupancy_grid(0, "odom", grid, 0.25, (-5.0, -4.0))))
    for i in range(int(7.5 / 0.05) + 1):
        t = i * 50 * MS
        x, y = path_at(t / SEC)
        if odom_topic:
            specs.append(Spec("/odom", ODOM, t, odometry(t, "odom", "base_link", x, y, 0.0)))
        else:
            specs.append(Spec("/tf", TF, t, tf(transform(t, "odom", "base_link", x, y, 0.0))))
    angles = np.linspace(-math.pi / 2, math.pi / 2, 31)
    for i in range(1, scans + 1):
        t = i * 100 * MS + 5 * MS
        ranges = [2.0, 4.995] * (len(angles) // 2) + [2.0]  # 99 % of the returns within 5 m
        fields = scan(t, "laser", ranges, -math.pi / 2, math.pi / 30, 0.1, 5.0)
        specs.append(Spec("/scan", SCAN, t + MS, fields))
    return specs


def process(source: Path, target: Path, *settings: str) -> Any:
    return process_recording(source, target, load_config(overrides=list(settings)))


# The grid the L drive gets: the laser's positions grown by the 5 m its returns reach.
L_GRID = GridGeometry(260, 280, 0.05, -4.8, -5.0)
L_LINE = "grid 260 rows x 280 columns of 0.05 m, from the trajectory: x -4.8..9.2 m, y -5.0..8.0 m"


def test_the_line_has_the_issue_s_form() -> None:
    geometry = GridGeometry(520, 360, 0.05, -7.0, -6.0)
    assert describe_grid(geometry, "the trajectory") == (
        "grid 520 rows x 360 columns of 0.05 m, from the trajectory: x -7.0..11.0 m, y -6.0..20.0 m"
    )


@pytest.mark.parametrize("resolution", [0.05, 0.1, 0.25, 0.3, 1.0])
@pytest.mark.parametrize(
    "bounds",
    [Bounds(-1.317, 8.939, -5.611, 19.648), Bounds(0.0, 0.0, 0.0, 0.0), Bounds(-7, 11, -6, 20)],
    ids=["corridor", "point", "example"],
)
def test_grid_over_covers_the_bounds_in_whole_cells(bounds: Bounds, resolution: float) -> None:
    g = grid_over(bounds, resolution)
    x_end, y_end = g.origin_x + g.cols * resolution, g.origin_y + g.rows * resolution
    assert g.origin_x <= bounds.x_min + 1e-9
    assert g.origin_y <= bounds.y_min + 1e-9
    assert x_end >= bounds.x_max - 1e-9
    assert y_end >= bounds.y_max - 1e-9
    # corners on multiples of the resolution, and not a cell more than needed
    for corner in (g.origin_x, g.origin_y):
        assert abs(corner / resolution - round(corner / resolution)) < 1e-6
    assert g.origin_x > bounds.x_min - resolution
    assert x_end < bounds.x_max + resolution or g.cols == 1


def test_no_resolution_fits_fewer_cells_than_bounds_straddling_zero_need() -> None:
    assert resolution_that_fits(Bounds(-50.0, 950.0, -20.0, 380.0), 3) is None
    assert resolution_that_fits(Bounds(10.0, 950.0, 20.0, 380.0), 1) is not None


def test_an_exact_example_gives_the_issue_s_numbers() -> None:
    assert grid_over(Bounds(-7.0, 11.0, -6.0, 20.0), 0.05) == GridGeometry(
        520, 360, 0.05, -7.0, -6.0
    )


@pytest.mark.parametrize("max_cells", [4, 1000, 123_457, 25_000_000])
def test_the_resolution_that_fits_is_the_finest_that_does(max_cells: int) -> None:
    bounds = Bounds(-50.0, 950.0, -20.0, 380.0)
    fits = resolution_that_fits(bounds, max_cells)
    assert fits is not None
    g = grid_over(bounds, fits)
    assert g.rows * g.cols <= max_cells
    digits = 10 ** (math.floor(math.log10(fits)) - 1)
    finer = grid_over(bounds, round(fits - digits, 12))
    assert finer.rows * finer.cols > max_cells


@pytest.mark.parametrize("fmt", ["mcap", "ros1", "ros2-db3"])
def test_no_map_gives_a_grid_from_the_trajectory(tmp_path: Path, fmt: str) -> None:
    source = write(tmp_path, fmt, l_drive())
    summary = process(source, tmp_path / "run.mcap")
    assert summary.frames == 70
    assert not summary.skipped
    assert summary.notes[0] == L_LINE
    info = read_run_info(tmp_path / "run.mcap")
    assert info.geometry == L_GRID
    assert info.frame_id == "odom"
    # the run's config holds the grid: it reproduces it
    grid = info.config["grid"]
    assert (grid["resolution"], grid["size"], grid["origin"]) == (0.05, [14.0, 13.0], [-4.8, -5.0])
    printed = tmp_path / "printed.yaml"
    printed.write_text(to_yaml(info.config))
    again = process_recording(source, tmp_path / "again.mcap", load_config(printed))
    assert again.notes[0].startswith("grid 260 rows x 280 columns of 0.05 m, from config grid.*")
    assert read_run_info(tmp_path / "again.mcap").geometry == L_GRID


def test_a_replay_of_a_sensor_change_keeps_the_chosen_grid(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=20))
    process(source, tmp_path / "run.mcap")
    result = replay(tmp_path / "run.mcap", tmp_path / "new.mcap", overrides=["video.free=0.7"])
    assert result.mode == "recording"
    assert list(result.changes) == ["video.free"]
    assert read_run_info(tmp_path / "new.mcap").geometry == L_GRID


def test_odometry_alone_gives_the_same_grid(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(odom_topic=True))
    summary = process(source, tmp_path / "run.mcap")
    assert summary.notes[0] == L_LINE


@pytest.mark.parametrize(
    ("settings", "grid", "source"),
    [
        (["grid.auto_margin=1"], GridGeometry(100, 120, 0.05, -0.8, -1.0), "the trajectory"),
        (["video.max_range=2.5"], GridGeometry(160, 180, 0.05, -2.3, -2.5), "the trajectory"),
        (["grid.resolution=0.25"], GridGeometry(52, 57, 0.25, -5.0, -5.0), "the trajectory"),
        (
            ["grid.size=[10, 6]"],
            GridGeometry(120, 200, 0.05, -2.8, -1.5),
            "grid.size and the trajectory",
        ),
        (
            ["grid.origin=[-1, -2]"],
            GridGeometry(200, 204, 0.05, -1.0, -2.0),
            "grid.origin and the trajectory",
        ),
        (
            ["grid.size=[4, 4]", "grid.origin=[0, 0]"],
            GridGeometry(80, 80, 0.05, 0.0, 0.0),
            "config grid.*",
        ),
    ],
    ids=["auto_margin", "max_range", "resolution", "size", "origin", "size+origin"],
)
def test_what_is_given_is_completed_from_the_trajectory(
    tmp_path: Path, settings: list[str], grid: GridGeometry, source: str
) -> None:
    """Positions x 0.2..4.2, y 0..3; the size is centred on them, the origin grows to
    the far corner of the trajectory's grid (x 9.2, y 8.0)."""
    summary = process(write(tmp_path, "mcap", l_drive(scans=10)), tmp_path / "run.mcap", *settings)
    assert summary.notes[0] == describe_grid(grid, source)
    assert read_run_info(tmp_path / "run.mcap").geometry == grid


@pytest.mark.parametrize(
    ("settings", "line"),
    [
        ([], "grid 40 rows x 60 columns of 0.25 m, from the recording's map topic"),
        (["grid.size=[5, 5]"], "grid 20 rows x 20 columns of 0.25 m, from config grid.* and"),
        (["grid.origin=[0, 0]"], "grid 24 rows x 40 columns of 0.25 m, from config grid.* and"),
        (["grid.resolution=0.5"], "grid 20 rows x 30 columns of 0.5 m, from config grid.* and"),
    ],
    ids=["map", "size", "origin", "resolution"],
)
def test_with_a_map_what_is_missing_comes_from_the_map(
    tmp_path: Path, settings: list[str], line: str
) -> None:
    source = write(tmp_path, "mcap", l_drive(with_map=True, scans=10))
    summary = process(source, tmp_path / "run.mcap", *settings)
    assert summary.notes[0].startswith(line)
    grid = read_run_info(tmp_path / "run.mcap").geometry
    given_origin = bool(settings) and settings[0].startswith("grid.origin")
    assert (grid.origin_x, grid.origin_y) == ((0.0, 0.0) if given_origin else (-5.0, -4.0))


def test_a_fixed_sensor_gets_a_square_of_its_reach(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=10))
    summary = process(source, tmp_path / "run.mcap", 'inputs.pose=""')
    assert summary.notes[0] == (
        "grid 200 rows x 200 columns of 0.05 m, from the fixed sensor's reach: "
        "x -5.0..5.0 m, y -5.0..5.0 m"
    )


def test_a_grid_over_the_limit_stops_with_exit_2_and_numbers(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=10))
    run = tmp_path / "run.mcap"
    result = CliRunner().invoke(
        cli, ["process", str(source), "-o", str(run), "--set", "grid.max_cells=10000"]
    )
    assert result.exit_code == 2, result.output
    message = result.stderr
    assert "grid 260 rows x 280 columns of 0.05 m, from the trajectory" in message
    assert "x -4.8..9.2 m, y -5.0..8.0 m" in message
    assert "72,800 cells, over grid.max_cells = 10,000" in message
    assert "grid.resolution=0.14 would fit" in message
    assert not run.exists()
    # the resolution it names does fit
    summary = process(source, run, "grid.max_cells=10000", "grid.resolution=0.14")
    assert summary.frames == 10


def test_an_explicit_grid_over_the_limit_is_refused_too(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=10))
    with pytest.raises(ConfigError, match=r"over grid\.max_cells = 25,000,000"):
        process(source, tmp_path / "run.mcap", "grid.size=[1000, 1000]", "grid.origin=[0, 0]")


def test_an_origin_beyond_the_trajectory_is_refused(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=10))
    with pytest.raises(ConfigError, match=r"grid\.origin \[20\.0, 0\.0\] is beyond the far"):
        process(source, tmp_path / "run.mcap", "grid.origin=[20, 0]")


def test_a_sensor_never_placed_in_the_world_frame_says_so(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", l_drive(scans=10))
    with pytest.raises(RecordingError, match=r"'laser' is never placed in the world frame 'map'"):
        process(source, tmp_path / "run.mcap", "inputs.world_frame=map")


class Reads:
    """What a pass asked of a recording: the topics of each read, and the messages."""

    def __init__(self, recording: Recording, monkeypatch: pytest.MonkeyPatch) -> None:
        self.topics: list[set[str]] = []
        self.messages: dict[str, int] = {}
        real = recording.messages

        def messages(topics: Any = None, **kwargs: Any) -> Iterator[Any]:
            self.topics.append(set(topics))
            for message in real(topics, **kwargs):
                self.messages[message.topic] = self.messages.get(message.topic, 0) + 1
                yield message

        monkeypatch.setattr(recording, "messages", messages)


def test_the_extent_pass_reads_poses_and_the_depth_ranges_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    source = write(tmp_path, "ros1", l_drive())
    with open_recording(source) as recording:
        reads = Reads(recording, monkeypatch)
        extent = sensor_extent(recording, load_config().recording)
    assert reads.topics == [{"/scan"}, {"/tf", "/tf_static", "/scan"}]
    assert reads.messages["/scan"] <= FIRST_DEPTH_MESSAGES + 70
    assert (extent.sensor_frame, extent.range_max, extent.fixed) == ("laser", 5.0, False)
    assert (extent.returns, extent.observed_reach) == (70 * 31, 5.0)
    box = extent.positions["odom"]
    assert (box.x_min, box.x_max, box.y_min, box.y_max) == pytest.approx((0.2, 4.2, 0.0, 3.0))
    assert extent.world_frame(None, None) == "odom"


def test_a_link_on_another_clock_leaves_the_frames_below_it(tmp_path: Path) -> None:
    """``map -> odom`` stamped an hour ahead: the laser is placed in ``odom`` all the same."""
    hour = 3600 * SEC
    specs = l_drive(scans=10)
    for i in range(16):
        t = i * 500 * MS
        link = transform(t + hour, "map", "odom", 100.0, 0.0, 0.0)
        specs.append(Spec("/tf", TF, t + 1, tf(link)))
    source = write(tmp_path, "mcap", specs)
    with open_recording(source) as recording:
        extent = sensor_extent(recording, load_config().recording)
    box = extent.positions["odom"]
    assert (box.x_min, box.x_max, box.y_min, box.y_max) == pytest.approx((0.2, 4.2, 0.0, 3.0))
    assert "map" not in extent.positions
    assert extent.world_frame(None, None) == "map"
    # the run falls back to odom, below the link, and so does its grid
    summary = process(source, tmp_path / "run.mcap")
    assert summary.notes[0] == describe_grid(L_GRID, "the trajectory")
    assert read_run_info(tmp_path / "run.mcap").frame_id == "odom"


def test_print_config_documents_the_new_keys() -> None:
    printed = yaml.safe_load(to_yaml(load_config().tree))
    assert printed["grid"]["auto_margin"] == 10.0
    assert printed["grid"]["max_cells"] == 25_000_000
    assert printed["video"]["nan_is"] == "invalid"
