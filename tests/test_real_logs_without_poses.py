"""Real recordings without a pose source: a moving laser's poses come from its scans.

The corridor bag (``../shared/real``, see tests/test_real_logs.py) is copied with
rosbags without its ``/tf`` and ``/odom``: evlog finds the laser moves and estimates
its poses by scan matching. The copy's poses are checked against the bag's own
odometry over 1 s windows, and its last grid against its last scan. Variants made
from it: half the scan rate, a person-like blob walking through the scans, the laser
mounted turned. The fixed lasers stay fixed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from numpy.typing import NDArray
from rosbags.rosbag1 import Reader, Writer
from rosbags.typesys import Stores, get_typestore

from evlog.config import load_config
from evlog.evidence.focal_sets import THETA_F
from evlog.pipeline import RunSummary, process_recording
from evlog.recording import RecordingOptions, assign_roles, open_recording
from evlog.recording.depth import laser_scan_beams
from evlog.recording.scan_poses import scan_trajectory
from evlog.runs.run_reader import read_run_info, run_frames
from tests.odometry.motion_errors import motion_errors
from tests.test_real_logs import CORRIDOR, LEGS, REAL, needs

RPLIDAR = REAL / "rplidar_inf_dropouts.bag"
FloatArray = NDArray[np.float64]
Scan = Any  # a rosbags sensor_msgs/msg/LaserScan
STORE = get_typestore(Stores.ROS1_NOETIC)


def copy_without_poses(
    source: Path,
    target: Path,
    change: Callable[[int, Scan], Scan | None] = lambda _, scan: scan,
) -> Path:
    """``source`` without its ``/tf`` and ``/odom``; ``change`` each scan (None: drop it)."""
    with Reader(source) as reader, Writer(target) as writer:
        out = {
            c.id: writer.add_connection(c.topic, c.msgtype, typestore=STORE)
            for c in reader.connections
            if c.topic not in {"/tf", "/odom"}
        }
        count = 0
        for connection, log_time, raw in reader.messages():
            if connection.id not in out:
                continue
            data: bytes | memoryview = raw
            if connection.topic == "/scan":
                scan = change(count, STORE.deserialize_ros1(raw, connection.msgtype))
                count += 1
                if scan is None:
                    continue
                data = STORE.serialize_ros1(scan, connection.msgtype)
            writer.write(out[connection.id], log_time, data)
    return target


def odometry(source: Path) -> tuple[NDArray[np.int64], FloatArray]:
    """The bag's ``/odom``: header stamps and ``(x, y, yaw)`` of base_link in odom."""
    stamps, poses = [], []
    with open_recording(source) as recording:
        for recorded in recording.messages(["/odom"]):
            m = recorded.message
            q = m.pose.pose.orientation
            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            stamps.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)
            poses.append((m.pose.pose.position.x, m.pose.pose.position.y, yaw))
    return np.asarray(stamps), np.asarray(poses)


def pose_errors(
    stamps: NDArray[np.int64], found: FloatArray, mount_yaw: float = 0.0
) -> tuple[float, float]:
    """Median translation (m) and rotation (deg) error against the corridor's odometry
    of the motions over 1 s windows; ``found``: the laser's poses, mounted turned by
    ``mount_yaw`` on base_link (the bag's scans are in base_link)."""
    odom_stamps, odom = odometry(CORRIDOR)
    inside = (stamps >= odom_stamps[0]) & (stamps <= odom_stamps[-1])
    stamps, found = stamps[inside], found[inside]
    truth = np.stack(
        [np.interp(stamps, odom_stamps, odom[:, k]) for k in (0, 1)]
        + [np.interp(stamps, odom_stamps, np.unwrap(odom[:, 2]))],
        axis=1,
    )
    truth[:, 2] += mount_yaw
    return motion_errors(stamps, found, truth)


@pytest.fixture(scope="module")
def poseless(tmp_path_factory: pytest.TempPathFactory) -> Path:
    needs(CORRIDOR)
    return copy_without_poses(CORRIDOR, tmp_path_factory.mktemp("poseless") / "corridor.bag")


@pytest.fixture(scope="module")
def processed(poseless: Path) -> tuple[RunSummary, Path]:
    target = poseless.with_suffix(".run.mcap")
    # the last frame's grid (frame 610) is written, and every 61st before it
    config = load_config(overrides=["output.every=61"])
    return process_recording(poseless, target, config), target


def test_the_poseless_corridor_is_scan_matched(processed: tuple[RunSummary, Path]) -> None:
    summary, target = processed
    assert summary.frames == 611
    assert summary.reading.roles is not None
    assert summary.reading.roles.scan_match
    assert summary.reading.world_frame == "scan_match"
    with target.open("rb") as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert records["evlog"]["poses"] == (
        "estimated by scan matching (point-to-line ICP against a local map of keyframes): "
        "611 scans, 0 not matched (placed by the motion model)"
    )


def test_the_estimated_poses_follow_the_odometry(processed: tuple[RunSummary, Path]) -> None:
    _, target = processed
    info = read_run_info(target)
    frames = list(run_frames(info, skip=("perception", "timeline", "frame_stats")))
    stamps = np.array([f.stamp_ns for f in frames])
    found = np.array([(f.sensor.x, f.sensor.y, f.sensor.yaw) for f in frames if f.sensor])
    found[:, 2] = np.unwrap(found[:, 2])
    moved, turned = pose_errors(stamps, found)
    assert moved <= 0.05
    assert turned <= 2.0


def test_the_last_grid_agrees_with_the_last_scan(
    poseless: Path, processed: tuple[RunSummary, Path]
) -> None:
    _, target = processed
    info = read_run_info(target)
    last = None
    for frame in run_frames(info, skip=("perception", "timeline", "frame_stats")):
        if frame.label is not None:
            last = frame
    with open_recording(poseless) as recording:
        beams = max(
            (laser_scan_beams(m.message) for m in recording.messages(["/scan"])),
            key=lambda b: b.stamp_ns,
        )
    assert last is not None
    assert last.label is not None
    assert last.sensor is not None
    assert last.stamp_ns == beams.stamp_ns
    g, pose, label = info.geometry, last.sensor, last.label
    with np.errstate(invalid="ignore"):
        valid = (beams.ranges >= beams.range_min) & (beams.ranges <= beams.range_max)
    bearings, ranges = pose.yaw + beams.angles[valid], beams.ranges[valid]

    def cells(distance: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        rows = np.floor((pose.y + distance * np.sin(bearings) - g.origin_y) / g.resolution)
        cols = np.floor((pose.x + distance * np.cos(bearings) - g.origin_x) / g.resolution)
        return (
            np.clip(rows.astype(np.intp), 0, g.rows - 1),
            np.clip(cols.astype(np.intp), 0, g.cols - 1),
        )

    occupied = (label != 0) & ((label & THETA_F) == 0)
    rows, cols = cells(ranges)
    near = np.zeros(ranges.shape, dtype=bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            near |= occupied[np.clip(rows + dr, 0, g.rows - 1), np.clip(cols + dc, 0, g.cols - 1)]
    free = label[cells(0.6 * ranges)] == THETA_F
    assert valid.sum() > 400
    assert near.mean() >= 0.7
    assert free.mean() >= 0.7


def matched(source: Path) -> tuple[NDArray[np.int64], FloatArray]:
    """The scan-matched trajectory of ``source``'s ``/scan``: stamps and poses."""
    with open_recording(source) as recording:
        trajectory = scan_trajectory(recording, "/scan", RecordingOptions())
    assert trajectory.held.all()
    return trajectory.stamps, trajectory.poses


def test_half_the_scan_rate_matches_as_well(poseless: Path) -> None:
    half = copy_without_poses(poseless, poseless.with_name("half.bag"), _every_other)
    moved, turned = pose_errors(*matched(half))
    assert moved <= 0.05
    assert turned <= 2.0


def _every_other(index: int, scan: Scan) -> Scan | None:
    return scan if index % 2 == 0 else None


def test_a_person_walking_through_the_scans_does_not_pull_them(poseless: Path) -> None:
    """A blob 40 cm wide, 1 m in front of the laser, sweeping 90 degrees a second."""

    def person(index: int, scan: Scan) -> Scan:
        ranges = np.asarray(scan.ranges, dtype=np.float32).copy()
        angles = scan.angle_min + scan.angle_increment * np.arange(ranges.size)
        bearing = math.remainder(-2.0 + 0.157 * index, 4.0) if index % 200 < 100 else 0.3
        ahead = np.abs(angles - bearing) < math.atan(0.2 / 1.0)
        ranges[ahead] = np.minimum(np.nan_to_num(ranges[ahead], nan=np.inf), 1.0)
        scan.ranges = ranges
        return scan

    walked = copy_without_poses(poseless, poseless.with_name("person.bag"), person)
    moved, turned = pose_errors(*matched(walked))
    assert moved <= 0.05
    assert turned <= 2.0


def test_a_laser_mounted_turned_matches_its_own_motion(poseless: Path) -> None:
    """The same scans, from a laser turned 90 degrees left on base_link: its beams'
    bearings are 90 degrees less in its own frame."""

    def turned(_: int, scan: Scan) -> Scan:
        scan.angle_min -= math.pi / 2
        scan.angle_max -= math.pi / 2
        return scan

    source = copy_without_poses(poseless, poseless.with_name("turned.bag"), turned)
    moved, turned_deg = pose_errors(*matched(source), mount_yaw=math.pi / 2)
    assert moved <= 0.05
    assert turned_deg <= 2.0


@pytest.mark.parametrize("name", ["legs_fixed_laser.bag", "rplidar_inf_dropouts.bag"])
def test_the_fixed_lasers_stay_fixed_and_say_why(name: str) -> None:
    needs(REAL / name)
    with open_recording(REAL / name) as recording:
        roles = assign_roles(recording, RecordingOptions())
    assert roles.fixed_sensor
    assert not roles.scan_match
    assert "; fixed: its scans agree with a fixed sensor: in each of " in roles.chosen["pose"]


def test_the_fixed_lasers_figures() -> None:
    """The lowest shares of agreeing beams, as docs/recordings.md gives them."""
    for path, lowest in ((LEGS, "58%"), (RPLIDAR, "77%")):
        needs(path)
        with open_recording(path) as recording:
            why = assign_roles(recording, RecordingOptions()).chosen["pose"]
        assert f"at least {lowest} of the beams agree" in why
