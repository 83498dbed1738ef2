"""Recordings real robots made, processed with no configuration at all.

The bags are shared fixtures in ``../shared/real`` beside the checkout (override with
``EVLOG_REAL_LOGS``; see its README.md for where they come from); they are never
copied into the repository. Without them these tests skip, saying where they looked.

For each bag: every scan makes a frame and none is refused; the world frame is the
``frame_id`` of the outputs; and the last grid agrees with the last scan, placed at
the sensor pose the run used for it: for at least 90 % of its valid returns, the end
point lies within one cell of an occupied cell and the cell at 60 % of the range is
labelled F.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from evlog.config import load_config
from evlog.evidence.focal_sets import THETA_F, THETA_MOBILE
from evlog.measurements import GridGeometry, Pose2D
from evlog.output.grid_every import grid_every
from evlog.pipeline import RunSummary, process_recording
from evlog.recording._common import stamp_ns
from evlog.recording.depth import BeamReading, laser_scan_beams
from evlog.recording.point_cloud import cloud_points
from evlog.recording.reader import open_recording
from evlog.runs.run_reader import RunFrame, RunInfo, read_run_info, run_frames

REAL = Path(
    os.environ.get(
        "EVLOG_REAL_LOGS", Path(__file__).resolve().parents[1].parent / "shared" / "real"
    )
)
CORRIDOR = REAL / "corridor_odom_hokuyo.bag"
LEGS = REAL / "legs_fixed_laser.bag"
NEATO = REAL / "neato_ros2_person"
LEG_BENCHMARK = REAL / "leg_benchmark_moving.bag"

AGREEMENT = 0.9
"""Share of the last scan's valid returns the last grid must agree with."""

WALL_SHARE = 0.8
"""A cell holding a return's end point in this share of a fixed sensor's scans is a wall."""


def needs(path: Path) -> None:
    if not path.exists():
        pytest.skip(f"{path} is absent: the real recordings are shared fixtures (EVLOG_REAL_LOGS)")


@dataclass(frozen=True)
class Run:
    """One bag processed: the summary, the run file's description, the scans."""

    summary: RunSummary
    info: RunInfo
    scans: int
    """Depth messages in the bag (``/scan`` unless another topic is named)."""
    last_scan: BeamReading
    """The scan of the latest header stamp: the last frame's."""


def run(source: Path, folder: Path, *settings: str, topic: str = "/scan") -> Run:
    needs(source)
    target = folder / f"{source.stem}.run.mcap"
    summary = process_recording(source, target, load_config(overrides=list(settings)))
    with open_recording(source) as recording:
        scans = [laser_scan_beams(m.message) for m in recording.messages([topic])]
    last = max(scans, key=lambda beams: beams.stamp_ns)
    return Run(summary, read_run_info(target), len(scans), last)


@pytest.fixture(scope="module")
def corridor(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return run(CORRIDOR, tmp_path_factory.mktemp("corridor"))


@pytest.fixture(scope="module")
def legs(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The fixed laser: no pose source at all, so its own frame is the world."""
    return run(LEGS, tmp_path_factory.mktemp("legs"))


def last_frame(info: RunInfo, from_ns: int) -> RunFrame:
    """The last frame with a grid among those stamped ``from_ns`` or later (the last
    scan's stamp: the last frame's grid is always written), read through the index."""
    last = None
    skip = ("perception", "timeline", "frame_stats")
    for frame in run_frames(info, skip=skip, start_ns=from_ns):
        if frame.label is not None:
            last = frame
    assert last is not None
    return last


def agreement(recorded: Run) -> tuple[int, float]:
    """The valid returns of the last scan and the share the last grid agrees with."""
    frame = last_frame(recorded.info, recorded.last_scan.stamp_ns)
    assert frame.stamp_ns == recorded.last_scan.stamp_ns  # whatever output.every
    assert frame.sensor is not None
    assert frame.label is not None
    beams = recorded.last_scan
    pose, g = frame.sensor, recorded.info.geometry
    with np.errstate(invalid="ignore"):
        valid = (beams.ranges >= beams.range_min) & (beams.ranges <= beams.range_max)
    bearings, ranges = pose.yaw + beams.angles[valid], beams.ranges[valid]

    def cells(distance: np.ndarray[Any, Any]) -> tuple[np.ndarray[Any, Any], ...]:
        x = pose.x + distance * np.cos(bearings)
        y = pose.y + distance * np.sin(bearings)
        rows = np.floor((y - g.origin_y) / g.resolution).astype(np.intp)
        cols = np.floor((x - g.origin_x) / g.resolution).astype(np.intp)
        return np.clip(rows, 0, g.rows - 1), np.clip(cols, 0, g.cols - 1)

    label = frame.label  # the max-mass set of Theta, as a bitmask (F = 16, Theta = 31)
    # occupied: a set of occupied classes only (no F: neither F nor Theta)
    occupied = (label != 0) & ((label & THETA_F) == 0)
    rows, cols = cells(ranges)
    near = np.zeros(ranges.shape, dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            r = np.clip(rows + dr, 0, g.rows - 1)
            c = np.clip(cols + dc, 0, g.cols - 1)
            near |= occupied[r, c]
    free = label[cells(0.6 * ranges)] == THETA_F
    return int(valid.sum()), float((near & free).mean())


def wall_cells(
    scans: list[BeamReading], pose: Pose2D, g: GridGeometry, share: float = WALL_SHARE
) -> np.ndarray[Any, Any]:
    """``(rows, cols)`` bool: the cells that hold a return's end point in ``share`` of
    the scans of a sensor standing at ``pose``: what is there whenever it looks."""
    hits = np.zeros(g.shape, dtype=np.int64)
    for beams in scans:
        with np.errstate(invalid="ignore"):
            valid = (beams.ranges >= beams.range_min) & (beams.ranges <= beams.range_max)
        bearings, ranges = pose.yaw + beams.angles[valid], beams.ranges[valid]
        rows = np.floor((pose.y + ranges * np.sin(bearings) - g.origin_y) / g.resolution)
        cols = np.floor((pose.x + ranges * np.cos(bearings) - g.origin_x) / g.resolution)
        inside = (rows >= 0) & (rows < g.rows) & (cols >= 0) & (cols < g.cols)
        seen = np.zeros(g.shape, dtype=bool)
        seen[rows[inside].astype(np.intp), cols[inside].astype(np.intp)] = True
        hits += seen
    walls: np.ndarray[Any, Any] = hits >= share * len(scans)
    return walls


def wall_labels(frame: RunFrame, walls: np.ndarray[Any, Any]) -> tuple[float, int]:
    """The share of the wall cells labelled mobile ({Hm, Om} or a part) and those free."""
    assert frame.label is not None
    labels = frame.label[walls]
    mobile = ((labels | THETA_MOBILE) == THETA_MOBILE) & (labels != 0)
    return float(mobile.mean()), int((labels == THETA_F).sum())


def check_frames(recorded: Run) -> None:
    summary = recorded.summary
    assert summary.frames == recorded.scans
    assert summary.skipped == {}, summary.problems()
    assert recorded.info.frames == recorded.scans


def test_corridor_every_scan_makes_a_frame(corridor: Run) -> None:
    check_frames(corridor)
    assert corridor.summary.notes[0].startswith("grid ")
    assert "from the trajectory: x " in corridor.summary.notes[0]


def test_corridor_world_frame_is_the_outputs_frame_id(corridor: Run) -> None:
    assert corridor.info.frame_id == "odom"  # the root of the laser's TF chain


def test_corridor_last_grid_agrees_with_the_last_scan(corridor: Run) -> None:
    valid, share = agreement(corridor)
    assert valid > 100
    assert share >= AGREEMENT


def test_corridor_reports_its_nan_returns(corridor: Run) -> None:
    notes = [n for n in corridor.summary.notes if "are NaN" in n]
    assert len(notes) == 1
    assert "video.nan_is: no_return" in notes[0]


def test_corridor_chosen_grid_is_in_the_run_config(corridor: Run) -> None:
    grid, g = corridor.info.config["grid"], corridor.info.geometry
    assert grid["resolution"] == g.resolution == 0.05
    assert grid["origin"] == [g.origin_x, g.origin_y]
    assert grid["size"] == pytest.approx([g.cols * 0.05, g.rows * 0.05])


def test_legs_fixed_laser_every_scan_makes_a_frame(legs: Run) -> None:
    check_frames(legs)
    # a square of the reach its returns show (99 % within 5.45 m; range_max 5.6 m)
    assert legs.summary.notes[0] == (
        "grid 218 rows x 218 columns of 0.05 m, from the fixed sensor's reach: "
        "x -5.45..5.45 m, y -5.45..5.45 m"
    )


def test_legs_fixed_laser_last_grid_agrees_with_the_last_scan(legs: Run) -> None:
    valid, share = agreement(legs)
    assert valid > 100
    assert share >= AGREEMENT


def test_legs_fixed_laser_world_frame_is_the_outputs_frame_id(legs: Run) -> None:
    assert legs.info.frame_id == "laser"


@pytest.fixture(scope="module")
def neato(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """A Neato: /scan, its copy /stable_scan, and /projected_stable_scan (a cloud in odom)."""
    return run(NEATO, tmp_path_factory.mktemp("neato"))


def test_neato_chooses_the_raw_scan_by_the_rule(neato: Run) -> None:
    (depth,) = [n for n in neato.summary.notes if n.startswith("depth: ")]
    assert depth.startswith("depth: /scan (of 3 depth topics, by the rule")
    assert "/stable_scan: repeats /scan's readings, published after it" in depth
    assert "/projected_stable_scan: a cloud, in 'odom'" in depth
    assert neato.info.roles["depth"] == "/scan"


def test_neato_every_scan_the_pose_covers_makes_a_frame(neato: Run) -> None:
    # the first scan comes before the first odom -> base_footprint sample: no setting helps
    (reason,) = neato.summary.skipped
    assert reason.startswith("sensor pose: before the pose's time range")
    assert reason.endswith("(no setting: the recording's pose starts after these frames)")
    assert neato.summary.frames == neato.scans - 1
    assert neato.info.frame_id == "odom"


def test_neato_last_grid_agrees_with_the_last_scan(neato: Run) -> None:
    valid, share = agreement(neato)
    assert valid > 100
    assert share >= AGREEMENT


@pytest.fixture(scope="module")
def neato_stable(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The Neato's /stable_scan, named: the copy of /scan the rule passes over."""
    folder = tmp_path_factory.mktemp("neato_stable")
    return run(NEATO, folder, "inputs.depth=/stable_scan", topic="/stable_scan")


def test_neato_named_stable_scan_is_taken_and_agrees_with_its_scans(neato_stable: Run) -> None:
    (depth,) = [n for n in neato_stable.summary.notes if n.startswith("depth: ")]
    assert depth == "depth: /stable_scan (inputs.depth)"
    assert neato_stable.info.roles["depth"] == "/stable_scan"
    # its first two scans precede the first pose sample
    assert neato_stable.summary.frames == neato_stable.scans - 2
    valid, share = agreement(neato_stable)
    assert valid > 100
    assert share >= AGREEMENT


@pytest.mark.slow
def test_neato_projected_cloud_without_a_pose_is_read_as_a_scan_and_warned_of(
    tmp_path: Path,
) -> None:
    """``inputs.pose: ""`` on the cloud in odom: a fixed sensor at odom's origin (the
    user's word). Its points at z = 0 are read as the scan they are, not dropped as
    below the band, and the bins it leaves empty (a planar cloud has no range limit)
    are warned of, naming the setting."""
    needs_folder(NEATO)
    settings = ["inputs.depth=/projected_stable_scan", 'inputs.pose=""']
    target = tmp_path / "neato_cloud_fixed.run.mcap"
    summary = process_recording(NEATO, target, load_config(overrides=settings))
    assert summary.frames == 172
    notes = summary.notes
    assert any("172 of 172 clouds planar" in n for n in notes)
    (empty,) = [n for n in notes if "hold no point in the band" in n]
    assert "free up to inputs.cloud.range_max" in empty
    assert "set it to the sensor's reach" in empty
    clouds = read_run_info(target).readings["clouds"]["/projected_stable_scan"]
    assert clouds["planar"] == clouds["clouds"] == 172
    assert clouds["empty"] > 0.5 * clouds["bins"]


RPLIDAR = REAL / "rplidar_inf_dropouts.bag"
RECENT_S = 10.0
"""Wall cells are walls over the whole recording and over its last seconds as well:
a surface whose returns have moved a cell away lately is no wall of the last grid."""


@pytest.fixture(scope="module")
def rplidar(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """A fixed RPLidar whose +inf are mostly dropouts, not open space.

    Every 11th grid is written: the last frame's (index 484) among them.
    """
    return run(RPLIDAR, tmp_path_factory.mktemp("rplidar"), "output.every=11")


def rplidar_walls(recorded: Run) -> np.ndarray[Any, Any]:
    with open_recording(RPLIDAR) as recording:
        scans = [laser_scan_beams(m.message) for m in recording.messages(["/scan"])]
    frame = last_frame(recorded.info, recorded.last_scan.stamp_ns)
    assert frame.sensor is not None
    recent = [s for s in scans if s.stamp_ns > frame.stamp_ns - RECENT_S * 1e9]
    g = recorded.info.geometry
    walls: np.ndarray[Any, Any] = wall_cells(scans, frame.sensor, g)
    walls &= wall_cells(recent, frame.sensor, g)
    return walls


def test_rplidar_every_scan_makes_a_frame(rplidar: Run) -> None:
    check_frames(rplidar)


def test_rplidar_last_grid_agrees_with_the_last_scan(rplidar: Run) -> None:
    valid, share = agreement(rplidar)
    assert valid > 100
    assert share >= AGREEMENT


def test_rplidar_walls_stay_static_and_no_ray_crosses_them(rplidar: Run) -> None:
    walls = rplidar_walls(rplidar)
    assert walls.sum() >= 20
    mobile, free = wall_labels(last_frame(rplidar.info, rplidar.last_scan.stamp_ns), walls)
    assert mobile <= 0.3
    assert free == 0


def test_rplidar_reports_the_dropouts_it_found(rplidar: Run) -> None:
    line = next(n for n in rplidar.summary.notes if "+inf or beyond range_max" in n)
    assert "video.inf_is: auto took" in line
    depth = rplidar.info.readings["depth"]["/scan"]
    assert depth["dropouts"] > 0.5 * depth["no_return"]


def test_legs_fixed_laser_keeps_its_open_space(legs: Run) -> None:
    """Around a laser standing in a hall, nearly every no-return beam is open space."""
    depth = legs.info.readings["depth"]["/scan"]
    assert depth["no_return"] == 426_298
    assert depth["dropouts"] < 0.05 * depth["no_return"]


@pytest.fixture(scope="module")
def neato_cloud(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The Neato's /projected_stable_scan: a planar cloud already in odom.

    Its last scan, for the agreement check, is the last cloud's points seen from the
    pose the run gave that frame (the robot frame's, the cloud having no sensor origin).
    """
    needs_folder(NEATO)
    target = tmp_path_factory.mktemp("neato_cloud") / "neato_cloud.run.mcap"
    settings = ["inputs.depth=/projected_stable_scan"]
    summary = process_recording(NEATO, target, load_config(overrides=settings))
    info = read_run_info(target)
    with open_recording(NEATO) as recording:
        clouds = list(recording.messages(["/projected_stable_scan"]))
    last = max(clouds, key=lambda m: stamp_ns(m.message.header.stamp)).message
    frame = last_frame(info, stamp_ns(last.header.stamp))
    assert frame.sensor is not None
    points = cloud_points(last)
    dx, dy = points.forward - frame.sensor.x, points.left - frame.sensor.y
    order = np.argsort(np.arctan2(dy, dx))
    angles = np.unwrap(np.arctan2(dy, dx)[order]) - frame.sensor.yaw
    beams = BeamReading(
        "odom", stamp_ns(last.header.stamp), angles, np.hypot(dx, dy)[order], 0.1, 30.0,
        float(angles[0]), float(angles[-1]), optical=False,
    )  # fmt: skip
    return Run(summary, info, len(clouds), beams)


def needs_folder(path: Path) -> None:
    if not path.exists():
        pytest.skip(f"{path} is absent: the real recordings are shared fixtures (EVLOG_REAL_LOGS)")


def test_neato_cloud_in_the_world_frame_is_projected_from_the_robot(neato_cloud: Run) -> None:
    notes = neato_cloud.summary.notes
    (placed,) = [n for n in notes if "are projected in" in n]
    assert "clouds in 'odom' are projected in 'base_footprint'" in placed
    assert any("171 of 171 clouds planar" in n for n in notes)
    assert neato_cloud.summary.frames == neato_cloud.scans - 1  # the first precedes the pose
    clouds = neato_cloud.info.readings["clouds"]["/projected_stable_scan"]
    assert (clouds["level"], clouds["planar"], clouds["clouds"]) == ("base_footprint", 171, 171)


def test_neato_cloud_last_grid_agrees_with_the_last_cloud(neato_cloud: Run) -> None:
    valid, share = agreement(neato_cloud)
    assert valid > 50
    assert share >= AGREEMENT


@pytest.fixture(scope="session")
def leg_benchmark(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """A robot driving a 110 m loop in a hall; a map in ``map`` with no ``map -> odom``.

    Processed once per session with no option but output.every (the grid is the same).
    """
    return run(LEG_BENCHMARK, tmp_path_factory.mktemp("leg_benchmark"), "output.every=50")


@pytest.mark.slow
def test_leg_benchmark_leaves_the_map_out_and_grids_the_trajectory(leg_benchmark: Run) -> None:
    notes = leg_benchmark.summary.notes
    (line,) = [n for n in notes if n.startswith("map: ")]
    assert line.startswith("map: none: /map is left out: its frame 'map' is not in the depth")
    assert leg_benchmark.info.frame_id == "odom"
    assert "from the trajectory: x " in notes[0]
    (margin,) = [n for n in notes if n.startswith("grid margin ")]
    assert margin.startswith("grid margin 8.0")  # the 99th percentile of its returns
    # the 3.9 M cells of the map's 100 m x 100 m, cut to the trajectory's 1.3 M at most
    g = leg_benchmark.info.geometry
    assert g.rows * g.cols < 1_300_000


@pytest.mark.slow
def test_leg_benchmark_every_scan_the_pose_covers_makes_a_frame(leg_benchmark: Run) -> None:
    # the first scans come before the first base_link -> left_laser sample: no setting helps
    (reason,) = leg_benchmark.summary.skipped
    assert reason.startswith("sensor pose: before the pose's time range")
    assert reason.endswith("(no setting: the recording's pose starts after these frames)")
    assert leg_benchmark.summary.frames == leg_benchmark.scans - 4


@pytest.mark.slow
def test_leg_benchmark_last_grid_agrees_with_its_scan(leg_benchmark: Run) -> None:
    valid, share = agreement(leg_benchmark)
    assert valid > 100
    assert share >= AGREEMENT


@pytest.mark.parametrize("name", ["corridor", "legs", "neato", "rplidar"])
def test_output_every_auto_writes_every_grid_of_the_real_bags(
    name: str, request: pytest.FixtureRequest
) -> None:
    """Their grid's cells times their scans' rate stay within auto's budget (1.5-2.1 M a
    second against 3 M): every frame's grid, as before auto existed."""
    recorded: Run = request.getfixturevalue(name)
    info = recorded.info
    assert info.rate_hz is not None
    assert info.rate_hz > 1
    assert grid_every("auto", info.geometry, info.rate_hz).every == 1
    if info.every is not None and info.every.setting == "auto":  # processed with no option
        assert info.every.every == 1
        assert info.grids == info.frames


@pytest.mark.slow
def test_output_every_auto_writes_every_4th_grid_of_the_leg_benchmark(leg_benchmark: Run) -> None:
    """1076 x 1165 cells at 7.5 Hz: 9.4 M cells a second, over the budget of 3 M."""
    info = leg_benchmark.info
    assert info.rate_hz is not None
    assert grid_every("auto", info.geometry, info.rate_hz).every == 4
