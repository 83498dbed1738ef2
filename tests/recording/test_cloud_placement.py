"""Point clouds placed by TF: projected in a level frame at the sensor.

Clouds of real robots written as MCAP files with the real libraries: a lidar 2 m up
that sees the ground, a lidar mounted rotated and upside down, a camera-like cloud
that looks along +y, and a projected scan already in the world frame.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.evidence.focal_sets import OMEGA, F, H, O
from evlog.measurements import Frame, GridGeometry, HumanDetections
from evlog.output.scene import field_of_view
from evlog.recording import ReadingStats, frames, open_recording
from evlog.recording.point_cloud import CloudOptions, cloud_report, cloud_scan
from evlog.ros.typestore import ros2_typestore
from evlog.sensors import VideoDepthModel, VideoParams
from tests.recording import recordings as rec
from tests.recording.recordings import Spec, write

CLOUD = "sensor_msgs/msg/PointCloud2"
TF = "tf2_msgs/msg/TFMessage"
SEC = rec.SEC
FloatArray = NDArray[np.float64]


def wall_and_ground(height: float) -> FloatArray:
    """Points in a level frame ``height`` above the ground: a wall at x = 5 m (0.3 to
    1.5 m high, y in -1..1) and the ground all around out to 8 m."""
    ys, zs = np.meshgrid(np.linspace(-1.0, 1.0, 41), np.linspace(0.3, 1.5, 7))
    wall = np.column_stack([np.full(ys.size, 5.0), ys.ravel(), zs.ravel() - height])
    radii, bearings = np.meshgrid(np.linspace(1.0, 8.0, 15), np.radians(np.arange(0, 360, 0.2)))
    ground = np.column_stack(
        [(radii * np.cos(bearings)).ravel(), (radii * np.sin(bearings)).ravel(),
         np.full(radii.size, -height)]
    )  # fmt: skip
    shadow = (ground[:, 0] > 4.9) & (np.abs(ground[:, 1]) < 1.1)  # behind the wall
    return np.concatenate([wall, ground[~shadow]])


def rotate(points: FloatArray, yaw: float, roll: float) -> FloatArray:
    """``points`` of a frame expressed in one turned by ``roll`` about x, then ``yaw``."""
    c, s = math.cos(roll), math.sin(roll)
    about_x = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    c, s = math.cos(yaw), math.sin(yaw)
    about_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    # p_parent = Rz Rx p_child, so p_child = (Rz Rx)^T p_parent
    turned: FloatArray = points @ (about_z @ about_x)
    return turned


def mount(ns: int, yaw: float = 0.0, roll: float = 0.0, z: float = 2.0) -> dict[str, Any]:
    """base_footprint -> lidar, ``z`` metres up, turned by ``roll`` then ``yaw``."""
    link = rec.transform(ns, "base_footprint", "lidar", 0.0, 0.0, 0.0, z=z)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    link["transform"]["rotation"] = {"x": cy * sr, "y": sy * sr, "z": sy * cr, "w": cy * cr}
    return link


def robot_at(ns: int, x: float) -> Spec:
    """odom -> base_footprint: the robot at ``x`` on the x axis."""
    return Spec("/tf", TF, ns, rec.tf(rec.transform(ns, "odom", "base_footprint", x, 0.0, 0.0)))


def recording(tmp_path: Path, clouds: list[FloatArray], frame: str, *, static: Any) -> Path:
    """``clouds`` 0.1 s apart in ``frame``, the robot moving 0.1 m between them."""
    specs = [Spec("/tf_static", TF, 0, rec.tf(static))] if static is not None else []
    for k, points in enumerate(clouds):
        ns = SEC + k * SEC // 10
        specs.append(robot_at(ns, 0.1 * k))
        specs.append(Spec("/points", CLOUD, ns + 1, rec.point_cloud(ns, frame, points)))
    specs.append(robot_at(SEC + len(clouds) * SEC // 10, 0.1 * len(clouds)))
    return write(tmp_path, "mcap", specs, name=frame)


def read(path: Path) -> tuple[list[Frame], ReadingStats]:
    with open_recording(path) as opened:
        stream = frames(opened)
        return list(stream), stream.stats


def world_hits(frame: Frame) -> FloatArray:
    depth = frame.depth
    hit = np.isfinite(depth.ranges)
    local = np.column_stack([np.cos(depth.angles[hit]), np.sin(depth.angles[hit])])
    return depth.pose.to_parent(local * depth.ranges[hit, None])


@pytest.mark.parametrize(
    ("yaw", "roll"),
    [(0.0, 0.0), (math.pi / 2, 0.0), (0.7, math.pi)],
    ids=["level", "turned", "upside-down"],
)
def test_a_lidar_2_m_up_keeps_the_wall_and_leaves_the_ground_out(
    tmp_path: Path, yaw: float, roll: float
) -> None:
    points = rotate(wall_and_ground(2.0), yaw, roll)
    made, stats = read(recording(tmp_path, [points] * 3, "lidar", static=mount(0, yaw, roll)))
    assert len(made) == 3
    frame = made[-1]
    hits = world_hits(frame)
    # the wall, 5 m ahead of the robot (at x = 0.2 by then), and nothing else
    assert hits[:, 0] == pytest.approx(np.full(len(hits), 5.2), abs=0.05)
    assert np.abs(hits[:, 1]).max() <= 1.05
    # the bins holding only ground points: counted as out of the band
    tally = stats.cloud_bins["/points"]
    assert tally.out_of_band > 0.9 * tally.bins
    assert any("projected in 'base_footprint' from the sensor's position" in n for n in stats.notes)


@pytest.mark.parametrize(
    ("height", "yaw", "roll"),
    [(2.0, 0.0, 0.0), (0.5, 0.0, 0.0), (1.2, 0.7, math.pi)],
    ids=["2 m up", "0.5 m up", "1.2 m up, turned, upside-down"],
)
def test_bins_seeing_only_the_ground_are_free_up_to_it_and_unknown_beyond(
    tmp_path: Path, height: float, yaw: float, roll: float
) -> None:
    """The ground, 1 m out at the nearest, proves the view clear that far and says
    nothing past it: free up to 1 m, not up to inputs.cloud.range_max (30 m)."""
    points = rotate(wall_and_ground(height), yaw, roll)
    static = mount(0, yaw, roll, z=height)
    made, _ = read(recording(tmp_path, [points] * 2, "lidar", static=static))
    depth = made[-1].depth
    assert depth.clear_to is not None
    ground_only = np.isposinf(depth.ranges) & np.isfinite(depth.clear_to)
    assert ground_only.mean() > 0.9
    assert depth.clear_to[ground_only] == pytest.approx(np.ones(int(ground_only.sum())), abs=0.01)
    geometry = GridGeometry(160, 160, 0.1, depth.pose.x - 8.0, depth.pose.y - 8.0)
    focal = VideoDepthModel(geometry, VideoParams()).grid(depth, HumanDetections()).grid.focal

    def seen(x: float, y: float) -> int:
        cell = geometry.cell_of(depth.pose.x + x, depth.pose.y + y)
        assert cell is not None
        return int(focal[cell])

    assert seen(0.0, 0.75) == F  # before the ground's nearest point: free
    assert seen(0.0, 3.0) == OMEGA  # past it: unknown, not free to range_max
    assert seen(-3.0, 0.0) == OMEGA
    assert seen(4.0, 0.0) == F  # before the wall, 5 m ahead
    assert seen(5.0, 0.0) == H | O


def test_without_the_height_the_band_misses_the_wall(tmp_path: Path) -> None:
    """Measured in the sensor's frame (TF not used: a fixed sensor), the wall is below
    the band and every bin holds points only outside it: no return, and said."""
    points = wall_and_ground(2.0)
    made, stats = read(recording(tmp_path, [points] * 3, "lidar", static=None))
    ranges = made[-1].depth.ranges
    assert np.isposinf(ranges).all()
    lines = cloud_report("/points", stats.cloud_bins["/points"])
    (line,) = [n for n in lines if "no point in the band" in n]
    assert "only above or below it, free up to the nearest of them, unknown beyond" in line
    assert "inputs.cloud.min_height" in line


def test_a_camera_cloud_looking_along_y_has_its_view_along_y(tmp_path: Path) -> None:
    """Points between 60 and 120 degrees of the robot's heading, a wall 3 m away."""
    bearings = np.radians(np.linspace(60.0, 120.0, 121))
    wall = np.column_stack([3 * np.cos(bearings), 3 * np.sin(bearings), np.full(121, -1.0)])
    made, _ = read(recording(tmp_path, [wall] * 2, "lidar", static=mount(0, z=2.0)))
    depth = made[-1].depth
    corners = field_of_view(depth, 5.0)
    arc = corners[1:] - corners[0]
    heading = math.atan2(float(arc[:, 1].mean()), float(arc[:, 0].mean()))
    assert math.degrees(heading) == pytest.approx(90.0, abs=3.0)


def test_a_projected_scan_in_the_world_frame_starts_at_the_robot(tmp_path: Path) -> None:
    """A planar cloud in odom (as the Neato's /projected_stable_scan): its beams start at
    base_footprint's origin, and its points are read whatever the band."""
    bearings = np.radians(np.arange(0.0, 360.0, 1.0))
    clouds = []
    for k in range(3):
        x = 0.1 * k
        ring = np.column_stack([x + 2 * np.cos(bearings), 2 * np.sin(bearings), np.full(360, 0.09)])
        clouds.append(ring)
    made, stats = read(recording(tmp_path, clouds, "odom", static=None))
    frame = made[-1]
    assert (frame.depth.pose.x, frame.depth.pose.y) == pytest.approx((0.2, 0.0))
    hits = world_hits(frame)
    assert np.hypot(hits[:, 0] - 0.2, hits[:, 1]) == pytest.approx(
        np.full(len(hits), 2.0), abs=0.02
    )
    assert np.isfinite(frame.depth.ranges).mean() > 0.95  # one bin a beam, no gaps
    assert any("clouds in 'odom' are projected in 'base_footprint'" in n for n in stats.notes)
    tally = stats.cloud_bins["/points"]
    assert tally.planar == tally.clouds == 3


def test_a_cloud_with_most_bins_empty_is_warned_of() -> None:
    points = np.array([[3.0, 0.0, 0.5], [0.0, 3.0, 1.0]])  # not planar
    msg = rec.build(ros2_typestore(), CLOUD, rec.point_cloud(0, "lidar", points))
    _, bins = cloud_scan(msg, CloudOptions())
    stats = ReadingStats()
    stats.cloud_bins["/points"] += bins
    (line,) = [n for n in cloud_report("/points", stats.cloud_bins["/points"]) if "no point" in n]
    assert "inputs.cloud.min_height" in line


def test_a_cloud_with_a_few_bins_out_of_the_band_says_how_they_are_read() -> None:
    """A ring of wall 0.5 m high over 300 degrees, the ground 1 m out in the other 60."""
    bearings = np.radians(np.arange(0.125, 360.0, 0.25))
    wall = bearings < math.radians(300.0)
    radius = np.where(wall, 3.0, 1.0)
    height = np.where(wall, 0.5, -1.0)
    points = np.column_stack([radius * np.cos(bearings), radius * np.sin(bearings), height])
    msg = rec.build(ros2_typestore(), CLOUD, rec.point_cloud(0, "lidar", points))
    beams, bins = cloud_scan(msg, CloudOptions())
    assert bins.out_of_band == bins.empty == 240
    assert beams.clear_to is not None
    assert np.isfinite(beams.clear_to).sum() == 240
    stats = ReadingStats()
    stats.cloud_bins["/points"] += bins
    (line,) = cloud_report("/points", stats.cloud_bins["/points"])
    assert line.startswith("/points: 16.7 % of the clouds' bins hold points only above or below")
    assert "free up to the nearest of them, unknown beyond" in line
