"""Rigid transforms and the TF buffer: chains, interpolation, no extrapolation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from evlog.recording.transforms import PoseAvailability, Transform, TransformBuffer, interpolate


def planar(x: float, y: float, yaw: float, z: float = 0.0) -> Transform:
    return Transform((x, y, z), (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))


def test_compose_and_inverse() -> None:
    a = planar(1, 2, math.pi / 2)
    b = planar(3, 0, 0)
    ab = a.compose(b)
    assert ab.translation == pytest.approx((1, 5, 0))
    assert ab.planar().yaw == pytest.approx(math.pi / 2)
    identity = a.compose(a.inverse())
    assert identity.translation == pytest.approx((0, 0, 0), abs=1e-12)
    assert abs(identity.rotation[3]) == pytest.approx(1)


def test_apply_moves_points() -> None:
    t = planar(1, 0, math.pi / 2)
    assert t.apply(np.array([[1.0, 0.0, 0.0]])) == pytest.approx(np.array([[1.0, 1.0, 0.0]]))


def test_optical_frame_heading_is_its_z_axis() -> None:
    # camera_optical: z forward, x right, y down; mounted looking along the parent's +y
    optical_in_base = Transform((0, 0, 1), (-0.5, 0.5, -0.5, 0.5))  # z -> +x of base
    assert optical_in_base.planar(optical=True).yaw == pytest.approx(0.0, abs=1e-12)
    turned = planar(0, 0, math.pi / 2).compose(optical_in_base)
    assert turned.planar(optical=True).yaw == pytest.approx(math.pi / 2)


def test_interpolation_is_linear_and_slerp() -> None:
    middle = interpolate(planar(0, 0, 0), planar(2, 4, math.pi / 2), 0.25)
    assert middle.translation == pytest.approx((0.5, 1.0, 0.0))
    assert middle.planar().yaw == pytest.approx(math.pi / 8)


def test_chain_with_a_static_and_a_moving_link() -> None:
    buffer = TransformBuffer()
    buffer.add("base", "laser", 0, planar(0.5, 0, math.pi / 2), static=True)
    buffer.add("map", "base", 100, planar(0, 0, 0))
    buffer.add("map", "base", 200, planar(2, 0, math.pi / 2))
    found = buffer.lookup("map", "laser", 150)
    assert isinstance(found, Transform)
    pose = found.planar()
    # base at (1, 0) turned pi/4; the laser 0.5 ahead of it, turned a further pi/2
    assert (pose.x, pose.y) == pytest.approx(
        (1 + 0.5 * math.cos(math.pi / 4), 0.5 * math.sin(math.pi / 4))
    )
    assert pose.yaw == pytest.approx(3 * math.pi / 4)


def test_lookup_between_branches_of_the_tree() -> None:
    buffer = TransformBuffer()
    buffer.add("base", "laser", 0, planar(1, 0, 0), static=True)
    buffer.add("base", "camera", 0, planar(0, 1, 0), static=True)
    found = buffer.lookup("laser", "camera", 5)
    assert isinstance(found, Transform)
    assert found.translation == pytest.approx((-1, 1, 0))


def test_no_extrapolation() -> None:
    buffer = TransformBuffer()
    buffer.add("map", "base", 100, planar(0, 0, 0))
    buffer.add("map", "base", 200, planar(1, 0, 0))
    assert buffer.status("map", "base", 50) is PoseAvailability.BEFORE
    assert buffer.status("map", "base", 250) is PoseAvailability.WAIT
    assert buffer.lookup("map", "base", 250) is PoseAvailability.AFTER
    assert buffer.lookup("map", "base", 50) is PoseAvailability.BEFORE
    assert buffer.status("map", "elsewhere", 150) is PoseAvailability.UNCONNECTED
    exact = buffer.lookup("map", "base", 200)
    assert isinstance(exact, Transform)
    assert exact.translation == pytest.approx((1, 0, 0))


def test_pose_topics_take_precedence_over_tf() -> None:
    buffer = TransformBuffer()
    buffer.add("odom", "base", 100, planar(5, 5, 0))
    buffer.add("map", "base", 100, planar(1, 0, 0), authority=1)
    buffer.add("odom", "base", 200, planar(6, 6, 0))
    buffer.add("map", "base", 200, planar(2, 0, 0), authority=1)
    assert buffer.ignored == 1
    found = buffer.lookup("map", "base", 150)
    assert isinstance(found, Transform)
    assert found.translation == pytest.approx((1.5, 0, 0))


def test_forget_before_keeps_what_interpolation_needs() -> None:
    buffer = TransformBuffer()
    for t in range(10):
        buffer.add("map", "base", t * 100, planar(t, 0, 0))
    buffer.forget_before(550)
    assert buffer.status("map", "base", 520) is PoseAvailability.READY
    assert buffer.status("map", "base", 450) is PoseAvailability.BEFORE


def test_bad_quaternion_is_refused() -> None:
    class V:
        x = y = z = 0.0
        w = 0.0

    with pytest.raises(ValueError, match="not a rigid transform"):
        Transform.from_msg(V(), V())
