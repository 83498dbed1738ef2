"""The scene a run stores beside its grids: the sensor's pose, its field of view, the walls."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evlog.measurements import DepthScan, GridGeometry, Pose2D, StaticMap
from evlog.output.run_messages import OCCUPANCY_TYPE
from evlog.output.scene import (
    POLYGON_TYPE,
    POSE_TYPE,
    field_of_view,
    field_of_view_message,
    map_message,
    polygon_points,
    pose_message,
    sensor_pose,
    static_map_of,
)
from tests.output.records import round_trip


def scan(pose: Pose2D, first: float, last: float, beams: int) -> DepthScan:
    angles = np.linspace(first, last, beams)
    return DepthScan(pose, angles, np.full(beams, 2.0), 0.1, 8.0, first, last)


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5, math.pi])
def test_a_pose_round_trips_with_its_yaw(yaw: float) -> None:
    back = sensor_pose(round_trip(pose_message(Pose2D(1.5, -2.0, yaw), "map", 5), POSE_TYPE))
    assert (back.x, back.y) == (1.5, -2.0)
    assert math.remainder(back.yaw - yaw, math.tau) == pytest.approx(0.0, abs=1e-12)


def test_the_field_of_view_is_the_sensor_then_its_arc() -> None:
    pose = Pose2D(1.0, 2.0, math.pi / 2)
    increment = math.radians(1.0)
    corners = field_of_view(scan(pose, -math.pi / 4, math.pi / 4, 91), 3.0)
    np.testing.assert_allclose(corners[0], (1.0, 2.0))
    arc = corners[1:] - (1.0, 2.0)
    np.testing.assert_allclose(np.hypot(*arc.T), 3.0)
    bearings = np.arctan2(arc[:, 1], arc[:, 0])
    # half an increment beyond the first and last beams, turned by the pose's yaw
    assert bearings[0] == pytest.approx(math.pi / 4 - increment / 2)
    assert bearings[-1] == pytest.approx(3 * math.pi / 4 + increment / 2)
    assert np.diff(bearings).max() <= math.radians(2.0) + 1e-12


def test_a_full_turn_is_the_circle_alone() -> None:
    beams = 360
    step = math.tau / beams
    corners = field_of_view(scan(Pose2D(0.0, 0.0, 0.0), 0.0, math.tau - step, beams), 2.0)
    np.testing.assert_allclose(np.hypot(*corners.T), 2.0)


def test_the_field_of_view_round_trips_in_float32() -> None:
    corners = np.array([[0.0, 0.0], [1.25, 0.5], [1.25, -0.5]])
    back = round_trip(field_of_view_message(corners, "map", 9), POLYGON_TYPE)
    assert back.header.frame_id == "map"
    np.testing.assert_array_equal(polygon_points(back), corners)


def test_the_walls_round_trip_as_100_and_0() -> None:
    # OccupancyGrid's resolution is a float32: 0.125 is one exactly
    geometry = GridGeometry(rows=3, cols=5, resolution=0.125, origin_x=-0.2, origin_y=0.3)
    walls = StaticMap(geometry, np.arange(15).reshape(3, 5) % 4 == 0)
    message = round_trip(map_message(walls, "map", 0), OCCUPANCY_TYPE)
    assert set(np.asarray(message.data).tolist()) == {0, 100}
    back = static_map_of(message, "run.mcap: /evlog/map")
    assert back.geometry == geometry
    np.testing.assert_array_equal(back.occupied, walls.occupied)
