"""Message adapters: depth, detections, sound and maps, worked out by hand."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace as Ns
from typing import Any

import numpy as np
import pytest

from evlog.errors import RecordingError
from evlog.recording import InvalidMessageError, load_map_yaml
from evlog.recording.depth import PinholeCamera, depth_image_beams, laser_scan_beams
from evlog.recording.detections import detections_2d, detections_3d, range_along
from evlog.recording.sound import hark_sources, odas_ssl_sources, odas_sst_sources
from evlog.ros import occupancy_grid_map, ros1_typestore, ros2_typestore
from tests.recording import recordings as rec


def msg(typename: str, fields: dict[str, Any], *, ros1: bool = False) -> Any:
    return rec.build(ros1_typestore() if ros1 else ros2_typestore(), typename, fields)


def test_laser_scan_beams() -> None:
    beams = laser_scan_beams(msg("sensor_msgs/msg/LaserScan", rec.scan(7, "laser", [1, 2, 3])))
    assert beams.angles == pytest.approx([-0.5, 0.0, 0.5])
    assert beams.ranges.tolist() == [1, 2, 3]
    assert (beams.angle_min, beams.angle_max, beams.stamp_ns) == (-0.5, 0.5, 7)
    assert not beams.optical


def test_clockwise_scan_is_presented_counter_clockwise() -> None:
    fields = rec.scan(0, "laser", [1, 2, 3], angle_min=0.5, angle_increment=-0.5)
    beams = laser_scan_beams(msg("sensor_msgs/msg/LaserScan", fields))
    assert beams.angles == pytest.approx([-0.5, 0.0, 0.5])
    assert beams.ranges.tolist() == [3, 2, 1]


@pytest.mark.parametrize(
    ("ranges", "increment", "reason"),
    [([], 0.1, "empty scan"), ([1, 2], 0.0, "bad angle_increment"), ([1], math.nan, "bad")],
)
def test_bad_scans(ranges: list[float], increment: float, reason: str) -> None:
    fields = rec.scan(0, "laser", ranges, angle_increment=increment)
    with pytest.raises(InvalidMessageError, match=reason):
        laser_scan_beams(msg("sensor_msgs/msg/LaserScan", fields))


CAMERA = PinholeCamera("cam", width=5, height=4, fx=2.0, fy=2.0, cx=2.0, cy=2.0)


@pytest.mark.parametrize("encoding", ["16UC1", "32FC1"])
def test_depth_image_beams(encoding: str) -> None:
    depth = np.full((4, 5), 3.0)
    depth[1, 0] = 9.0  # outside the band of rows 1..3? rows = 3 around cy=2: rows 1, 2, 3
    depth[2, 0] = 2.0  # the nearest of the band wins
    depth[:, 4] = np.nan  # no valid reading: invalid
    fields = rec.depth_image(11, "cam", depth, encoding)
    beams = depth_image_beams(msg("sensor_msgs/msg/Image", fields), CAMERA, 3, 0.1, 10.0)
    assert beams.optical
    assert beams.stamp_ns == 11
    # columns u = 4..0 after reversal; bearing atan2(-(u - cx), fx)
    assert beams.angles == pytest.approx(np.arctan2(-(np.arange(4, -1, -1) - 2.0), 2.0))
    scale = np.sqrt(1 + ((np.arange(4, -1, -1) - 2.0) / 2.0) ** 2)
    expected = np.array([np.nan, 3.0, 3.0, 3.0, 2.0]) * scale
    assert np.allclose(beams.ranges, expected, equal_nan=True)
    assert beams.angle_min == pytest.approx(math.atan2(-2.5, 2.0))
    assert beams.angle_max == pytest.approx(math.atan2(2.5, 2.0))


def test_depth_image_band_of_one_row_and_no_return() -> None:
    depth = np.full((4, 5), 1.0)
    depth[2] = [np.inf, 1.0, 1.0, 1.0, 1.0]
    fields = rec.depth_image(0, "cam", depth, "32FC1")
    beams = depth_image_beams(msg("sensor_msgs/msg/Image", fields), CAMERA, 1, 0.1, 10.0)
    assert np.isposinf(beams.ranges[-1])


def test_non_depth_image_is_refused() -> None:
    fields = rec.depth_image(0, "cam", np.ones((4, 5)), "32FC1")
    fields["encoding"] = "rgb8"
    with pytest.raises(InvalidMessageError, match="not a depth image"):
        depth_image_beams(msg("sensor_msgs/msg/Image", fields), CAMERA, 1, 0.1, 10.0)


def test_camera_info_intrinsics() -> None:
    fields = rec.camera_info(0, "cam", 640, 480, 500.0, 320.0, 240.0)
    camera = PinholeCamera.from_msg(msg("sensor_msgs/msg/CameraInfo", fields))
    assert (camera.fx, camera.cx, camera.cy, camera.width) == (500.0, 320.0, 240.0, 640)
    assert float(camera.bearing(320.0)) == 0.0
    assert float(camera.bearing(820.0)) == pytest.approx(-math.pi / 4)


def test_detections_3d() -> None:
    fields = rec.detections_3d(5, "laser", [(1.0, 2.0), (math.nan, 0.0)])
    found = detections_3d(msg("vision_msgs/msg/Detection3DArray", fields))
    assert found.points.tolist() == [[1.0, 2.0, 0.0]]
    assert (found.frame_id, found.stamp_ns, found.dropped) == ("laser", 5, 1)
    assert detections_3d(msg("vision_msgs/msg/Detection3DArray", fields), ["dog"]).points.shape == (
        0,
        3,
    )


def test_detections_2d_both_layouts() -> None:
    fields = rec.detections_2d(5, "cam", [(100.0, 50.0)])
    assert detections_2d(msg("vision_msgs/msg/Detection2DArray", fields)).pixels.tolist() == [
        [100, 50]
    ]
    noetic = Ns(
        header=Ns(frame_id="cam", stamp=Ns(sec=0, nanosec=5)),
        detections=[Ns(results=[Ns(id=3, score=0.9)], bbox=Ns(center=Ns(x=7.0, y=8.0, theta=0.0)))],
    )
    found = detections_2d(noetic, ["3"])
    assert found.pixels.tolist() == [[7.0, 8.0]]


def test_range_along_picks_the_hit_nearest_in_bearing() -> None:
    hits = np.array([[2.0, 0.0], [0.0, 3.0], [np.nan, np.nan]])
    assert range_along((0.0, 0.0), 0.01, hits, 0.1) == pytest.approx(2.0)
    assert range_along((0.0, 1.0), math.pi / 2, hits, 0.1) == pytest.approx(2.0)
    assert range_along((0.0, 0.0), math.pi, hits, 0.1) is None


def test_odas_ssl_and_sst() -> None:
    fields = rec.ssl(1, "mic", [(0, 1, 0, 0.5), (0, 0, 1, 0.9), (1, 0, 0, 1.5)])
    heard = odas_ssl_sources(msg("odas_ros_msgs/msg/OdasSslArrayStamped", fields))
    assert heard.bearings == pytest.approx([math.pi / 2, 0.0])
    assert heard.energies.tolist() == [0.5, 1.0]
    assert heard.dropped == 1  # straight up: no azimuth
    tracked = odas_sst_sources(
        msg("odas_ros_msgs/msg/OdasSstArrayStamped", rec.sst(1, "mic", [(-1, 0, 0, 0.3)]))
    )
    assert tracked.bearings == pytest.approx([math.pi])
    assert tracked.energies.tolist() == [0.3]


def test_odas_ros1_energy_field_is_upper_case() -> None:
    ros1 = Ns(
        header=Ns(frame_id="mic", stamp=Ns(sec=1, nanosec=0)),
        sources=[Ns(x=1.0, y=1.0, z=0.0, E=0.25)],
    )
    heard = odas_ssl_sources(ros1)
    assert heard.bearings == pytest.approx([math.pi / 4])
    assert heard.energies.tolist() == [0.25]


def test_hark_power_is_normalised() -> None:
    fields = rec.hark(1, "mic", [(90.0, 15.0), (-45.0, 60.0)])
    heard = hark_sources(msg("hark_msgs/msg/HarkSource", fields), power_full=30.0)
    assert heard.bearings == pytest.approx([math.pi / 2, -math.pi / 4])
    assert heard.energies.tolist() == [0.5, 1.0]


def test_occupancy_grid_map() -> None:
    cells = np.array([[0, 100, -1], [65, 64, 0]])
    fields = rec.occupancy_grid(0, "map", cells, 0.5, (-1.0, 2.0))
    static = occupancy_grid_map(msg("nav_msgs/msg/OccupancyGrid", fields), "test")
    assert static.geometry.shape == (2, 3)
    assert (static.geometry.origin_x, static.geometry.origin_y, static.geometry.resolution) == (
        -1.0,
        2.0,
        0.5,
    )
    assert static.occupied.tolist() == [[False, True, False], [True, False, False]]


def test_rotated_occupancy_grid_is_refused() -> None:
    fields = rec.occupancy_grid(0, "map", np.zeros((2, 2)), 0.5, (0.0, 0.0))
    fields["info"]["origin"]["orientation"] = rec.quaternion(0.3)
    with pytest.raises(RecordingError, match="rotated"):
        occupancy_grid_map(msg("nav_msgs/msg/OccupancyGrid", fields), "test")


@pytest.mark.parametrize("binary", [True, False])
def test_map_yaml_with_pgm(tmp_path: Path, binary: bool) -> None:
    # top row of the image is the top (largest y) of the map: black = occupied
    pixels = np.array([[0, 254, 254], [254, 254, 0]], dtype=np.uint8)
    if binary:
        (tmp_path / "map.pgm").write_bytes(b"P5\n# a comment\n3 2\n255\n" + pixels.tobytes())
    else:
        text = "P2\n3 2\n255\n" + "\n".join(" ".join(map(str, row)) for row in pixels) + "\n"
        (tmp_path / "map.pgm").write_text(text)
    (tmp_path / "map.yaml").write_text(
        "image: map.pgm\nresolution: 0.1\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    static = load_map_yaml(tmp_path / "map.yaml")
    assert static.geometry.shape == (2, 3)
    assert (static.geometry.origin_x, static.geometry.origin_y) == (1.0, -2.0)
    assert static.occupied.tolist() == [[False, False, True], [True, False, False]]


def test_map_yaml_errors(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("image: map.png\nresolution: 0.1\norigin: [0, 0, 0]\n")
    (tmp_path / "map.png").write_bytes(b"\x89PNG....")
    with pytest.raises(RecordingError, match="not a PGM image"):
        load_map_yaml(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text("image: map.pgm\norigin: [0, 0, 0]\n")
    with pytest.raises(RecordingError, match="lacks resolution"):
        load_map_yaml(tmp_path / "b.yaml")
    (tmp_path / "c.yaml").write_text("image: map.pgm\nresolution: 0.1\norigin: [0, 0, 1.0]\n")
    with pytest.raises(RecordingError, match="rotated"):
        load_map_yaml(tmp_path / "c.yaml")
