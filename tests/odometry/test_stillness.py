"""Telling a fixed sensor from a moving one by its scans alone, in simulated rooms."""

from __future__ import annotations

import math

import numpy as np

from evlog.odometry import StillnessTest, beams_agree
from evlog.odometry.stillness import AGREEING
from tests.odometry.rooms import Laser, cast, trajectory


def feed(
    poses: list[tuple[float, float, float]], *, people: bool, rate_hz: float = 10.0
) -> StillnessTest:
    laser, rng, test = Laser(), np.random.default_rng(5), StillnessTest()
    for i, pose in enumerate(poses):
        s = i / rate_hz
        # three people walking around the sensor, one of them close by
        blobs = (
            (
                (pose[0] + 0.7 * math.cos(0.5 * s), pose[1] + 0.7 * math.sin(0.5 * s), 0.25),
                (1.0 + 0.4 * s % 5.0, -1.0, 0.2),
                (4.0, 1.5 - 0.3 * s % 3.0, 0.2),
            )
            if people
            else ()
        )
        ranges = cast(pose, laser, rng, blobs=blobs)
        test.feed(round(s * 1e9), ranges, laser.range_min, laser.range_max)
    return test


def test_a_fixed_sensor_among_walking_people_agrees_with_a_fixed_sensor() -> None:
    test = feed([(1.0, 0.0, 0.3)] * 300, people=True)
    assert not test.moves
    assert test.compared > 40
    assert AGREEING < test.lowest < 0.95  # the people do move some beams


def test_a_driving_sensor_moves() -> None:
    _, poses = trajectory(18.0, 10.0)
    test = feed([tuple(p) for p in poses], people=False)
    assert test.moves


def test_a_sensor_turning_on_the_spot_moves() -> None:
    test = feed([(1.0, 0.0, 0.3 * i / 10.0) for i in range(100)], people=True)
    assert test.moves


def test_a_slow_sensor_moves_when_half_a_minute_tells() -> None:
    """10 cm/s: a second, even ten, move most ranges within the tolerance; 30 s do not."""
    test = feed([(0.01 * i, 0.0, 0.0) for i in range(600)], people=False)
    assert test.moves


def test_beams_agree_counts_only_beams_returning_in_both() -> None:
    earlier = np.array([1.0, 2.0, np.nan, np.inf, 3.0] + [1.0] * 10)
    later = np.array([1.0, 2.5, 1.0, 1.0, 3.05] + [1.0] * 10)
    assert beams_agree(earlier, later, 0.1, 8.0) == 12 / 13
    assert beams_agree(earlier[:5], later[:5], 0.1, 8.0) is None  # too few to tell
