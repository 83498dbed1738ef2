"""The scan matcher against simulated rooms: known poses, people, rates and mounts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.measurements import Pose2D, wrap_angle
from evlog.odometry import ScanMatcher, scan_points
from evlog.odometry._icp import scan_normals
from tests.odometry.motion_errors import motion_errors
from tests.odometry.rooms import Laser, cast, trajectory

FloatArray = NDArray[np.float64]

AT_THE_CENTRE = Pose2D(0.0, 0.0, 0.0)


def match_all(
    laser: Laser,
    rate_hz: float,
    *,
    mount: Pose2D = AT_THE_CENTRE,
    people: bool = False,
) -> tuple[NDArray[np.int64], FloatArray, FloatArray, ScanMatcher]:
    """Drive through the room; the sensor's true and matched poses (first scan's frame)."""
    rng = np.random.default_rng(7)
    stamps, robot = trajectory(18.0, rate_hz)
    sensor = np.array([_compose(Pose2D(*p), mount) for p in robot])
    matcher = ScanMatcher()
    found = []
    for stamp, pose in zip(stamps, sensor, strict=True):
        s = (stamp - stamps[0]) * 1e-9
        # one person walking across the robot's way, one walking along beside it
        # (the worst case: seen from the robot, they stand still)
        blobs = (
            ((1.5 + 0.2 * s, -1.6 + 0.3 * s, 0.2), (pose[0] + 0.8, pose[1] + 0.6, 0.25))
            if people
            else ()
        )
        ranges = cast(tuple(pose), laser, rng, blobs=blobs)
        result = matcher.match(int(stamp), laser.angles, ranges, laser.range_min, laser.range_max)
        found.append((result.pose.x, result.pose.y, result.pose.yaw))
    start = Pose2D(*sensor[0]).inverse()
    truth = np.array([_compose(start, Pose2D(*p)) for p in sensor])
    return stamps, np.array(found), truth, matcher


def _compose(a: Pose2D, b: Pose2D) -> tuple[float, float, float]:
    c = a.compose(b)
    return c.x, c.y, c.yaw


def test_matched_motion_follows_the_true_one() -> None:
    stamps, found, truth, matcher = match_all(Laser(), 10.0)
    moved, turned = motion_errors(stamps, found, truth)
    assert moved < 0.01
    assert turned < 0.2
    assert matcher.failed == 0
    end = Pose2D(*found[-1]).inverse().compose(Pose2D(*truth[-1]))
    assert math.hypot(end.x, end.y) < 0.02  # 10 m driven: the drift stays small


def test_half_the_scan_rate_still_matches() -> None:
    stamps, found, truth, matcher = match_all(Laser(), 5.0)
    moved, turned = motion_errors(stamps, found, truth)
    assert moved < 0.01
    assert turned < 0.2
    assert matcher.failed == 0


def test_people_walking_by_do_not_pull_the_match() -> None:
    stamps, found, truth, _ = match_all(Laser(), 10.0, people=True)
    moved, turned = motion_errors(stamps, found, truth)
    assert moved < 0.01
    assert turned < 0.2
    end = Pose2D(*found[-1]).inverse().compose(Pose2D(*truth[-1]))
    assert math.hypot(end.x, end.y) < 0.02


@pytest.mark.parametrize("yaw_deg", [90.0, 180.0, -30.0])
def test_a_sensor_mounted_turned_and_off_centre_matches_its_own_motion(yaw_deg: float) -> None:
    mount = Pose2D(0.3, -0.1, math.radians(yaw_deg))
    stamps, found, truth, _ = match_all(Laser(), 10.0, mount=mount)
    moved, turned = motion_errors(stamps, found, truth)
    assert moved < 0.01
    assert turned < 0.2


def test_an_upside_down_laser_clockwise_beams_match() -> None:
    """Beams listed clockwise (a laser mounted upside down) are points all the same."""
    laser = Laser()
    rng = np.random.default_rng(3)
    ranges = cast((1.0, 0.0, 0.2), laser, rng)
    ccw = scan_points(laser.angles, ranges, laser.range_min, laser.range_max)
    cw = scan_points(laser.angles[::-1], ranges[::-1], laser.range_min, laser.range_max)
    assert np.allclose(np.sort(ccw, axis=0), np.sort(cw, axis=0))


def test_no_returns_and_error_codes_are_no_points() -> None:
    angles = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    ranges = np.array([1.0, np.nan, np.inf, 0.01, 8.0])
    points = scan_points(angles, ranges, 0.02, 8.0)
    assert points.shape == (1, 2)
    assert np.allclose(points[0], (1.0, 0.0))


def test_normals_are_those_of_the_wall_and_none_at_a_leg() -> None:
    wall = np.stack([np.full(20, 2.0), np.linspace(-1.0, 1.0, 20)], axis=1)
    normals = scan_normals(wall, 3, 0.5)
    assert np.allclose(np.abs(normals[:, 0]), 1.0, atol=1e-6)
    angles = np.linspace(0.0, math.tau, 12, endpoint=False)
    leg = np.stack([0.05 * np.cos(angles), 0.05 * np.sin(angles)], axis=1)
    assert np.isnan(scan_normals(leg, 6, 0.5)[:, 0]).all()


def test_a_scan_with_nothing_to_match_keeps_the_motion_model() -> None:
    laser = Laser()
    rng = np.random.default_rng(1)
    matcher = ScanMatcher()
    for k in range(3):
        ranges = cast((0.1 * k, 0.0, 0.0), laser, rng)
        matcher.match(k * 100_000_000, laser.angles, ranges, laser.range_min, laser.range_max)
    empty = np.full(laser.beams, np.inf)
    result = matcher.match(300_000_000, laser.angles, empty, laser.range_min, laser.range_max)
    assert not result.held
    assert matcher.failed == 1
    assert result.pose.x == pytest.approx(0.3, abs=0.02)  # 1 m/s carried on
    assert abs(wrap_angle(result.pose.yaw)) < 0.01
