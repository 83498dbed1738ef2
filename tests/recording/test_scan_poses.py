"""A recording with no pose source: a fixed sensor, or poses estimated from its scans.

Recordings of the simulated room (:mod:`tests.odometry.rooms`) are written with the
real writers, and read or processed as any other.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from evlog.config import load_config
from evlog.errors import RecordingError
from evlog.pipeline import RunSummary, process_recording
from evlog.recording import RecordingOptions, assign_roles, open_recording, summarize
from evlog.recording.options import InputTopics
from evlog.runs.run_reader import read_run_info, run_frames
from tests.odometry.rooms import Laser, cast, trajectory
from tests.recording.recordings import SEC, Spec, depth_image, scan, write

SCAN = "sensor_msgs/msg/LaserScan"
IMAGE = "sensor_msgs/msg/Image"


def scans(poses: np.ndarray, stamps: np.ndarray, *, people: bool = False) -> list[Spec]:
    """``/scan`` of a laser at ``poses`` (the room's frame), stamped ``stamps``."""
    laser, rng = Laser(), np.random.default_rng(11)
    specs = []
    for stamp, pose in zip(stamps, poses, strict=True):
        s = (stamp - stamps[0]) / SEC
        blobs = (
            ((1.0 + 0.3 * s % 4.0, 0.6, 0.2), (2.0, -1.0 + 0.2 * s % 2.5, 0.2)) if people else ()
        )
        ranges = np.where(np.isfinite(r := cast(tuple(pose), laser, rng, blobs=blobs)), r, np.inf)
        message = scan(
            int(stamp), "laser", ranges.tolist(), laser.angle_min, laser.increment,
            laser.range_min, laser.range_max,
        )  # fmt: skip
        specs.append(Spec("/scan", SCAN, int(stamp) + 2_000_000, message))
    return specs


@pytest.fixture(scope="module")
def driving(tmp_path_factory: pytest.TempPathFactory) -> Path:
    stamps, poses = trajectory(18.0, 10.0)
    return write(tmp_path_factory.mktemp("driving"), "mcap", scans(poses, stamps))


@pytest.fixture(scope="module")
def standing(tmp_path_factory: pytest.TempPathFactory) -> Path:
    stamps = np.arange(150) * (SEC // 10) + SEC
    poses = np.tile([1.0, 0.0, 0.3], (150, 1))
    return write(tmp_path_factory.mktemp("standing"), "ros1", scans(poses, stamps, people=True))


def options(pose: str | None = None) -> RecordingOptions:
    return RecordingOptions(topics=InputTopics(pose=pose).chosen())


def test_a_driving_sensor_without_pose_is_scan_matched_and_says_why(driving: Path) -> None:
    with open_recording(driving) as recording:
        roles = assign_roles(recording, options())
    assert roles.scan_match
    assert not roles.fixed_sensor
    assert roles.chosen["pose"].startswith(
        "scan matching of /scan: no TF, odometry or pose topic, and the sensor moves: "
    )


def test_a_standing_sensor_among_people_stays_fixed_and_says_why(standing: Path) -> None:
    with open_recording(standing) as recording:
        roles = assign_roles(recording, options())
    assert roles.fixed_sensor
    assert not roles.scan_match
    why = roles.chosen["pose"]
    assert "; fixed: its scans agree with a fixed sensor: in each of " in why
    assert "of the beams agree within 5 cm + 2%" in why


def test_an_empty_pose_topic_keeps_a_driving_sensor_fixed(driving: Path) -> None:
    with open_recording(driving) as recording:
        roles = assign_roles(recording, options(""))
    assert roles.fixed_sensor
    assert not roles.scan_match
    assert roles.chosen["pose"] == "none: a fixed sensor (inputs.pose is empty)"


def test_inputs_pose_scan_match_names_it_for_a_standing_sensor(standing: Path) -> None:
    with open_recording(standing) as recording:
        roles = assign_roles(recording, options("scan_match"))
    assert roles.scan_match
    assert roles.chosen["pose"] == "scan matching of the depth scans (named by inputs.pose)"


def test_scan_matching_a_depth_image_is_a_clear_error(tmp_path: Path) -> None:
    depth = np.full((4, 6), 2.0)
    specs = [
        Spec("/depth", IMAGE, i * SEC, depth_image(i * SEC, "cam", depth, "32FC1"))
        for i in range(3)
    ]
    source = write(tmp_path, "mcap", specs)
    with open_recording(source) as recording, pytest.raises(RecordingError) as err:
        assign_roles(recording, options("scan_match"))
    assert str(err.value) == (
        f"{source}: inputs.pose: scan_match needs planar scans on the depth topic "
        "(LaserScan or PointCloud2), and '/depth' has 'sensor_msgs/msg/Image'"
    )


@pytest.fixture(scope="module")
def processed(driving: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[RunSummary, Path]:
    target = tmp_path_factory.mktemp("run") / "driving.run.mcap"
    config = load_config(overrides=["output.every=30"])
    return process_recording(driving, target, config), target


def test_the_run_says_the_poses_are_estimated(processed: tuple[RunSummary, Path]) -> None:
    summary, _ = processed
    assert summary.frames == 180
    assert summary.problems() == []
    assert (
        "poses: estimated by scan matching (point-to-line ICP against a local map of "
        "keyframes): 180 scans, 0 not matched (placed by the motion model)"
    ) in summary.notes
    assert (
        "world frame 'scan_match': the depth sensor's frame at its first scan (poses from "
        "scan matching)"
    ) in summary.notes


def test_the_runs_metadata_records_the_estimated_poses(processed: tuple[RunSummary, Path]) -> None:
    _, target = processed
    with target.open("rb") as stream:
        records = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert records["evlog"]["poses"].startswith("estimated by scan matching")


def test_evlog_robot_carries_the_estimated_poses(processed: tuple[RunSummary, Path]) -> None:
    _, target = processed
    info = read_run_info(target)
    assert info.frame_id == "scan_match"
    found = [f.sensor for f in run_frames(info, skip=("perception", "timeline", "frame_stats"))]
    _, truth = trajectory(18.0, 10.0)
    x0, y0, yaw0 = truth[0]
    c, s = math.cos(yaw0), math.sin(yaw0)
    assert len(found) == len(truth)
    for pose, (x, y, yaw) in zip(found, truth, strict=True):
        assert pose is not None
        # the truth in the frame of the first scan
        assert pose.x == pytest.approx(c * (x - x0) + s * (y - y0), abs=0.03)
        assert pose.y == pytest.approx(-s * (x - x0) + c * (y - y0), abs=0.03)
        assert math.remainder(pose.yaw - (yaw - yaw0), math.tau) == pytest.approx(0.0, abs=0.01)


def test_info_says_a_driving_sensor_is_scan_matched(driving: Path) -> None:
    summary = summarize(driving)
    assert summary.roles.scan_match
    assert summary.roles.chosen["pose"].startswith(
        "scan matching of /scan: no TF, odometry or pose topic"
    )


def test_info_names_the_problem_of_scan_matching_a_depth_image(tmp_path: Path) -> None:
    depth = np.full((4, 6), 2.0)
    specs = [
        Spec("/depth", IMAGE, i * SEC, depth_image(i * SEC, "cam", depth, "32FC1"))
        for i in range(3)
    ]
    summary = summarize(write(tmp_path, "mcap", specs), options("scan_match"))
    assert "needs planar scans on the depth topic" in summary.roles.problems["pose"]
