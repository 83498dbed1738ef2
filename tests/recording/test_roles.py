"""Roles: auto-detection by type, ambiguity, missing topics, configured topics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from evlog.errors import RecordingError
from evlog.recording import RecordingOptions, assign_roles, detect_roles, open_recording
from tests.recording.recordings import (
    Spec,
    camera_info,
    depth_image,
    detections_3d,
    odometry,
    scan,
    ssl,
    tf,
    transform,
    write,
)

SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"


def recording(tmp_path: Path, *specs: Spec, fmt: str = "mcap") -> Path:
    return write(tmp_path, fmt, specs)


def base(*extra: Spec) -> list[Spec]:
    return [
        Spec("/scan", SCAN, 1, scan(1, "laser", [1.0])),
        Spec("/tf", TF, 1, tf(transform(1, "map", "laser", 0, 0, 0))),
        *extra,
    ]


def test_auto_detection_says_what_it_chose(tmp_path: Path) -> None:
    path = recording(
        tmp_path,
        *base(
            Spec("/people", "vision_msgs/msg/Detection3DArray", 2, detections_3d(2, "laser", [])),
            Spec("/ssl", "odas_ros_msgs/msg/OdasSslArrayStamped", 2, ssl(2, "mic", [])),
            Spec("/chatter", "std_msgs/msg/String", 2, {"data": "hi"}),
        ),
    )
    with open_recording(path) as rec:
        roles = assign_roles(rec, RecordingOptions())
    assert (roles.depth, roles.humans, roles.sound, roles.pose, roles.tf, roles.map) == (
        "/scan",
        "/people",
        "/ssl",
        None,
        ("/tf",),
        None,
    )
    assert "only sensor_msgs/msg/LaserScan" in roles.chosen["depth"]
    assert roles.chosen["pose"] == "TF (/tf)"
    assert roles.ignored == {"/chatter": "type 'std_msgs/msg/String' plays no role in evlog"}
    assert roles.role_of("/tf") == "pose (TF)"


def test_several_candidates_name_them_and_the_config_key(tmp_path: Path) -> None:
    people = "vision_msgs/msg/Detection3DArray"
    path = recording(
        tmp_path,
        *base(
            Spec("/scan2", SCAN, 2, scan(2, "laser2", [1.0])),
            Spec("/people", people, 2, detections_3d(2, "laser", [])),
            Spec("/people2", people, 3, detections_3d(3, "laser", [])),
        ),
    )
    with open_recording(path) as rec:
        with pytest.raises(RecordingError, match=r"/people, /people2.*inputs\.humans") as err:
            assign_roles(rec, RecordingOptions())
        assert str(path) in str(err.value)
        roles = assign_roles(rec, RecordingOptions(topics={"humans": "/people2"}))
        named = assign_roles(rec, RecordingOptions(topics={"depth": "/scan2", "humans": ""}))
    assert roles.depth == "/scan"  # several depth topics: chosen by the rule
    assert roles.chosen["depth"].startswith("/scan (of 2 depth topics, by the rule")
    assert named.depth == "/scan2"
    assert named.chosen["depth"] == "/scan2 (inputs.depth)"
    assert "/scan" in named.ignored


def test_missing_depth_topic(tmp_path: Path) -> None:
    path = recording(tmp_path, Spec("/tf", TF, 1, tf(transform(1, "map", "laser", 0, 0, 0))))
    with (
        open_recording(path) as rec,
        pytest.raises(RecordingError, match=r"no depth topic.*inputs\.depth"),
    ):
        assign_roles(rec, RecordingOptions())


def test_no_pose_source_is_a_fixed_sensor_said_on_one_line(tmp_path: Path) -> None:
    path = recording(tmp_path, Spec("/scan", SCAN, 1, scan(1, "laser", [1.0])))
    with open_recording(path) as rec:
        found = assign_roles(rec, RecordingOptions())  # no error
        explicit = assign_roles(rec, RecordingOptions(topics={"pose": ""}))
    assert found.fixed_sensor
    assert (found.pose, found.tf) == (None, ())
    assert found.chosen["pose"].startswith("none: no TF, odometry or pose topic, so a fixed sensor")
    assert "\n" not in found.chosen["pose"]
    assert explicit.fixed_sensor
    assert explicit.chosen["pose"] == "none: a fixed sensor (inputs.pose is empty)"


def test_only_static_tf_places_the_sensors_by_their_static_links(tmp_path: Path) -> None:
    static = tf(transform(0, "base_link", "laser", 0.3, 0, 0))
    path = recording(
        tmp_path,
        Spec("/scan", SCAN, 1, scan(1, "laser", [1.0])),
        Spec("/tf_static", TF, 0, static),
    )
    with open_recording(path) as rec:
        roles = assign_roles(rec, RecordingOptions())
    assert not roles.fixed_sensor
    assert roles.tf == ("/tf_static",)
    assert roles.chosen["pose"].startswith("static TF only (/tf_static)")


def test_a_named_pose_topic_that_is_missing_is_still_an_error(tmp_path: Path) -> None:
    path = recording(tmp_path, Spec("/scan", SCAN, 1, scan(1, "laser", [1.0])))
    with (
        open_recording(path) as rec,
        pytest.raises(RecordingError, match=r"inputs\.pose names topic '/odom'"),
    ):
        assign_roles(rec, RecordingOptions(topics={"pose": "/odom"}))


def test_configured_topic_of_the_wrong_type_or_absent(tmp_path: Path) -> None:
    path = recording(tmp_path, *base())
    with open_recording(path) as rec:
        with pytest.raises(RecordingError, match=r"inputs\.depth names topic '/tf' of type"):
            assign_roles(rec, RecordingOptions(topics={"depth": "/tf"}))
        with pytest.raises(RecordingError, match=r"inputs\.humans names topic '/nobody'"):
            assign_roles(rec, RecordingOptions(topics={"humans": "/nobody"}))


def test_odometry_is_the_pose_only_without_tf(tmp_path: Path) -> None:
    odom = Spec("/odom", "nav_msgs/msg/Odometry", 1, odometry(1, "odom", "base_link", 0, 0, 0))
    with open_recording(recording(tmp_path, *base(odom))) as rec:
        roles = detect_roles(rec, RecordingOptions())
        assert roles.pose is None
        assert "TF gives the poses" in roles.ignored["/odom"]
        chosen = assign_roles(rec, RecordingOptions(topics={"pose": "/odom"}))
        assert chosen.pose == "/odom"
        assert chosen.tf == ("/tf",)
    only = [Spec("/scan", SCAN, 1, scan(1, "laser", [1.0])), odom]
    with open_recording(write(tmp_path, "mcap", only, name="odom")) as rec:
        assert assign_roles(rec, RecordingOptions()).pose == "/odom"


def test_images_are_depth_candidates_by_encoding(tmp_path: Path) -> None:
    depth = depth_image(1, "cam", np.ones((2, 3)), "32FC1")
    colour = dict(depth, encoding="rgb8")
    specs = [
        Spec("/tf", TF, 1, tf(transform(1, "map", "cam", 0, 0, 0))),
        Spec("/camera/depth", "sensor_msgs/msg/Image", 1, depth),
        Spec("/camera/color", "sensor_msgs/msg/Image", 1, colour),
        Spec("/camera/info", "sensor_msgs/msg/CameraInfo", 1, camera_info(1, "cam", 3, 2, 1, 1, 1)),
    ]
    with open_recording(write(tmp_path, "ros2-db3", specs)) as rec:
        roles = assign_roles(rec, RecordingOptions())
    assert roles.depth == "/camera/depth"
    assert roles.camera_info == ("/camera/info",)
    assert "not the depth input" in roles.ignored["/camera/color"]


def test_optional_roles_can_be_disabled(tmp_path: Path) -> None:
    people = Spec("/people", "vision_msgs/msg/Detection3DArray", 2, detections_3d(2, "laser", []))
    with open_recording(recording(tmp_path, *base(people))) as rec:
        roles = assign_roles(rec, RecordingOptions(topics={"humans": ""}))
    assert roles.humans is None
    assert roles.chosen["humans"] == "disabled by inputs.humans"
