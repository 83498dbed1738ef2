"""Ray casting, paths, staticity, rasterization, footprints and run lengths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from evlog.cell_classes import CellClass, decode_runs, encode_runs, footprint
from evlog.measurements import GridGeometry
from evlog.simulate.raycast import Disc, cast_rays
from evlog.simulate.scenario import AgentSpec, Interval, Pose2DKey, Rect, RobotSpec, Waypoint
from evlog.simulate.scene_truth import class_grid
from evlog.simulate.world import agent_position, agent_state, is_static, rasterize, robot_pose


def test_rays_stop_at_the_nearest_face_or_disc() -> None:
    wall = Rect(2.0, -1.0, 2.5, 1.0)
    person = Disc(1.0, 0.0, 0.25)
    angles = np.array([0.0, math.pi / 2, math.atan2(0.9, 2.0), math.pi])
    hits = cast_rays((0.0, 0.0), angles, [wall], [person])
    assert hits.ranges[0] == pytest.approx(0.75)  # the disc, in front of the wall
    assert hits.shape[0] == 1
    assert math.isinf(hits.ranges[1])  # nothing to the north
    assert hits.shape[1] == -1
    assert hits.ranges[2] == pytest.approx(math.hypot(2.0, 0.9))  # the wall's face
    assert hits.shape[2] == 0
    assert math.isinf(hits.ranges[3])


def test_a_ray_starting_inside_a_shape_stops_at_once() -> None:
    hits = cast_rays((1.0, 0.0), np.array([0.3]), [], [Disc(1.0, 0.1, 0.5)])
    assert hits.ranges[0] == 0.0
    hits = cast_rays((0.5, 0.5), np.array([0.3]), [Rect(0.0, 0.0, 1.0, 1.0)], [])
    assert hits.ranges[0] == 0.0


def test_axis_aligned_rays_hit_axis_aligned_faces() -> None:
    wall = Rect(-1.0, 3.0, 1.0, 3.2)
    hits = cast_rays((0.0, 0.0), np.array([math.pi / 2, -math.pi / 2]), [wall], [])
    assert hits.ranges[0] == pytest.approx(3.0)
    assert math.isinf(hits.ranges[1])


def test_paths_interpolate_and_hold_at_both_ends() -> None:
    path = (Waypoint(1.0, 0.0, 0.0), Waypoint(3.0, 2.0, 0.0))
    assert agent_position(path, 0.0) == (0.0, 0.0)
    assert agent_position(path, 2.0) == pytest.approx((1.0, 0.0))
    assert agent_position(path, 9.0) == (2.0, 0.0)


def test_the_robot_turns_the_short_way_round() -> None:
    robot = RobotSpec(
        "base_link",
        None,
        Pose2DKey(0, 0, 0, 0),
        (Pose2DKey(0.0, 0.0, 0.0, math.radians(170)), Pose2DKey(2.0, 2.0, 0.0, math.radians(-170))),
        10.0,
    )
    pose = robot_pose(robot, 1.0)
    assert pose.x == pytest.approx(1.0)
    assert abs(pose.yaw) == pytest.approx(math.pi)


def test_static_means_no_motion_during_the_whole_window() -> None:
    path = (Waypoint(0.0, 0.0, 0.0), Waypoint(4.0, 4.0, 0.0), Waypoint(20.0, 4.0, 0.0))
    assert is_static(path, 0.0, 6.0, 0.01)  # standing at its start since before t = 0
    assert not is_static(path, 2.0, 6.0, 0.01)
    assert not is_static(path, 9.9, 6.0, 0.01)  # it still moved at t = 3.9
    assert is_static(path, 10.0, 6.0, 0.01)
    # A waypoint inside the window that went away and came back counts.
    there_and_back = (Waypoint(0.0, 0.0, 0.0), Waypoint(1.0, 1.0, 0.0), Waypoint(2.0, 0.0, 0.0))
    assert not is_static(there_and_back, 2.5, 6.0, 0.01)


def test_rasterize_takes_the_cells_whose_centre_is_inside() -> None:
    geometry = GridGeometry(4, 4, 1.0)
    occupied = rasterize(geometry, [Rect(1.0, 0.0, 2.0, 1.0), Rect(2.4, 2.4, 2.6, 3.6)])
    expected = np.zeros((4, 4), dtype=bool)
    expected[0, 1] = True  # a rectangle on cell edges takes exactly its cell
    expected[2:4, 2] = True  # a thin one takes the cells whose centres it covers
    np.testing.assert_array_equal(occupied, expected)


def test_footprint_of_a_small_disc_is_its_centre_cell() -> None:
    geometry = GridGeometry(50, 50, 0.2, -5.1, -5.1)
    assert footprint(geometry, 0.6, 2.2, 0.05) == [(36, 28)]
    big = footprint(GridGeometry(100, 100, 0.05), 2.5, 2.5, 0.25)
    assert len(big) == pytest.approx(math.pi * 25, abs=6)


def _human(name: str, path: tuple[Waypoint, ...]) -> AgentSpec:
    return AgentSpec(name, "human", 0.05, 1.7, path, (Interval(0.0, 1.0),))


def test_class_grid_paints_map_objects_then_humans() -> None:
    geometry = GridGeometry(5, 5, 1.0)
    walls = np.zeros((5, 5), dtype=bool)
    walls[4, :] = True
    walker = _human("walker", (Waypoint(0.0, 0.5, 0.5), Waypoint(10.0, 4.5, 0.5)))
    sitter = _human("sitter", (Waypoint(0.0, 2.5, 4.5),))
    cart = AgentSpec("cart", "object", 0.1, 1.0, (Waypoint(0.0, 2.5, 4.5),), ())
    states = [agent_state(agent, 5.0, 2.0, 0.01) for agent in (sitter, walker, cart)]
    classes = class_grid(geometry, walls, states)
    assert classes[0, 2] == CellClass.MOBILE_HUMAN
    assert classes[4, 2] == CellClass.STATIC_HUMAN  # on top of the wall and the cart
    assert classes[4, 0] == CellClass.STATIC_OBJECT
    assert classes[2, 2] == CellClass.FREE
    assert states[1].talking is False


SHAPES = st.tuples(st.integers(1, 6), st.integers(1, 6))


@given(arrays(np.uint8, SHAPES, elements=st.integers(0, 4)))
def test_run_lengths_round_trip(classes: np.ndarray) -> None:
    starts, lengths, values = encode_runs(classes)
    assert np.all(np.diff(starts.astype(np.int64)) > 0)
    assert np.all(values != CellClass.FREE)
    assert int(lengths.sum()) == int(np.count_nonzero(classes))
    np.testing.assert_array_equal(decode_runs(classes.shape, starts, lengths, values), classes)


def test_run_lengths_of_a_wall_row_are_one_run() -> None:
    classes = np.zeros((400, 400), dtype=np.uint8)
    classes[200, :] = CellClass.STATIC_OBJECT
    starts, lengths, values = encode_runs(classes)
    assert starts.tolist() == [80000]
    assert lengths.tolist() == [400]
    assert values.tolist() == [CellClass.STATIC_OBJECT]
