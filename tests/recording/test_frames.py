"""Frames: synchronization, TF chains, interpolation, skips, and the same in every format."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from evlog.errors import RecordingError
from evlog.measurements import Frame
from evlog.recording import (
    ReadingStats,
    RecordingOptions,
    assign_roles,
    frames,
    open_recording,
    recording_map,
)
from evlog.recording.frames import FrameAssembler
from evlog.recording.roles import RoleAssignment
from tests.recording.recordings import (
    FORMATS,
    SEC,
    Spec,
    camera_info,
    depth_image,
    detections_2d,
    detections_3d,
    occupancy_grid,
    odometry,
    pose_stamped,
    scan,
    ssl,
    tf,
    transform,
    write,
)

MS = SEC // 1000
SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"
PEOPLE = "vision_msgs/msg/Detection3DArray"


def robot() -> list[Spec]:
    """A robot driving along x at 1 m/s while turning at 1 rad/s, seen from 0.1 s."""
    specs = [
        Spec(
            "/tf_static",
            TF,
            0,
            tf(
                transform(0, "map", "odom", 1.0, 0.0, 0.0),
                transform(0, "base_link", "laser", 0.5, 0.0, 0.0),
                transform(0, "base_link", "mic", 0.0, 0.0, math.pi / 2),
            ),
        )
    ]
    for i in range(1, 11):
        t = i * 100 * MS
        specs.append(Spec("/tf", TF, t, tf(transform(t, "odom", "base_link", t / SEC, 0, t / SEC))))
    for t_ms in (50, 150, 250, 350, 550, 950, 1500):
        t = t_ms * MS
        specs.append(Spec("/scan", SCAN, t + 2 * MS, scan(t, "laser", [1.0, -1.0, math.nan])))
    # within the tolerance of the scan at 0.25 s; 0.2 s away from the one at 0.55 s
    specs.append(Spec("/people", PEOPLE, 270 * MS, detections_3d(260 * MS, "laser", [(2.0, 0.0)])))
    specs.append(Spec("/people", PEOPLE, 750 * MS, detections_3d(750 * MS, "laser", [(2.0, 0.0)])))
    specs.append(
        Spec(
            "/ssl",
            "odas_ros_msgs/msg/OdasSslArrayStamped",
            360 * MS,
            ssl(340 * MS, "mic", [(1.0, 0.0, 0.0, 0.8)]),
        )
    )
    return specs


def read(path: Path, options: RecordingOptions | None = None) -> tuple[list[Frame], ReadingStats]:
    with open_recording(path) as recording:
        stream = frames(recording, options)
        return list(stream), stream.stats


def base_pose(t: float) -> tuple[float, float, float]:
    """The robot's pose in map at ``t`` seconds: map->odom is (1, 0), odom->base (t, 0, t)."""
    return 1.0 + t, 0.0, t


def as_tuple(frame: Frame) -> tuple[Any, ...]:
    d, s = frame.depth, frame.sound
    return (
        frame.index,
        frame.stamp_ns,
        d.pose,
        d.angles.tolist(),
        ["nan" if math.isnan(r) else r for r in d.ranges.tolist()],
        (d.range_min, d.range_max, d.angle_min, d.angle_max),
        frame.humans.positions.tolist(),
        None if s is None else (s.pose, s.bearings.tolist(), s.energies.tolist()),
    )


@pytest.mark.parametrize("fmt", FORMATS)
def test_frames_of_a_moving_robot(tmp_path: Path, fmt: str) -> None:
    found, stats = read(write(tmp_path, fmt, robot()))
    assert [f.stamp_ns // MS for f in found] == [150, 250, 350, 550, 950]
    assert [f.index for f in found] == [0, 1, 2, 3, 4]
    # refused for a timing reason: both time ranges, and what would change it
    assert stats.skipped == {
        "sensor pose: before the pose's time range: frames at 0.050 s, pose odom -> base_link "
        "sampled at 0.100..0.700 s (no setting: the recording's pose starts after these "
        "frames)": 1,
        "sensor pose: after the pose's time range: frames at 1.500 s, pose odom -> base_link "
        "sampled at 0.100..1.000 s (no setting: the recording's pose ends before these "
        "frames)": 1,
    }
    assert stats.world_frame == "map"
    assert stats.world_why == "the TF tree holds 'map'"
    # the laser: a static link on a moving, interpolated one
    for frame in found:
        x, y, yaw = base_pose(frame.stamp)
        assert frame.depth.pose.x == pytest.approx(x + 0.5 * math.cos(yaw))
        assert frame.depth.pose.y == pytest.approx(y + 0.5 * math.sin(yaw))
        assert frame.depth.pose.yaw == pytest.approx(yaw)
    # detections: only the one within the tolerance, placed with the pose at its own stamp
    x, y, yaw = base_pose(0.26)
    assert found[1].humans.positions == pytest.approx(
        np.array([[x + 2.5 * math.cos(yaw), y + 2.5 * math.sin(yaw)]])
    )
    assert [f.humans.positions.shape[0] for f in found] == [0, 1, 0, 0, 0]
    # sound: in the frame at 0.35 s only, the array's pose at the frame's stamp
    assert [f.sound is not None for f in found] == [False, False, True, False, False]
    sound = found[2].sound
    assert sound is not None
    assert sound.pose.yaw == pytest.approx(0.35 + math.pi / 2)
    assert sound.bearings.tolist() == [0.0]
    assert sound.energies.tolist() == [0.8]
    # bad readings are counted, and kept raw for the sensor model
    assert stats.invalid[("/scan", "NaN range")] == 5
    assert stats.invalid[("/scan", "negative range")] == 5
    assert math.isnan(found[0].depth.ranges[2])


def test_every_format_gives_the_same_frames(tmp_path: Path) -> None:
    reference = [as_tuple(f) for f in read(write(tmp_path, "mcap", robot()))[0]]
    for fmt in FORMATS[1:]:
        assert [as_tuple(f) for f in read(write(tmp_path, fmt, robot()))[0]] == reference, fmt


def test_a_wider_tolerance_takes_the_nearest_message(tmp_path: Path) -> None:
    found, _ = read(write(tmp_path, "mcap", robot()), RecordingOptions(sync_tolerance_s=0.25))
    assert [f.humans.positions.shape[0] for f in found] == [1, 1, 1, 1, 1]
    assert [f.sound is not None for f in found] == [True, True, True, True, False]


@pytest.mark.parametrize("typename", ["nav_msgs/msg/Odometry", "geometry_msgs/msg/PoseStamped"])
def test_pose_topics_with_a_static_tf_link(tmp_path: Path, typename: str) -> None:
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.5, 0, 0)))]
    for i in range(5):
        t = i * 100 * MS
        if typename.endswith("Odometry"):
            fields = odometry(t, "map", "base_link", i * 1.0, 0, math.pi / 2)
        else:
            fields = pose_stamped(t, "map", i * 1.0, 0, math.pi / 2)
        specs.append(Spec("/pose", typename, t, fields))
    specs.append(Spec("/scan", SCAN, 150 * MS, scan(150 * MS, "laser", [1.0])))
    found, _ = read(write(tmp_path, "ros1", specs))
    assert len(found) == 1
    assert (found[0].depth.pose.x, found[0].depth.pose.y) == pytest.approx((1.5, 0.5))


def test_fixed_sensor(tmp_path: Path) -> None:
    specs = [Spec("/scan", SCAN, t * MS, scan(t * MS, "laser", [1.0])) for t in (10, 20)]
    found, stats = read(write(tmp_path, "mcap", specs), RecordingOptions(topics={"pose": ""}))
    assert [(f.depth.pose.x, f.depth.pose.y, f.depth.pose.yaw) for f in found] == [(0, 0, 0)] * 2
    assert stats.frames == 2


def test_detection_2d_with_a_depth_image(tmp_path: Path) -> None:
    # camera 1 m above base_link, looking along base_link's +x (optical: z forward)
    optical = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "base_link"},
        "child_frame_id": "camera_optical",
        "transform": {
            "translation": {"x": 0.0, "y": 0.0, "z": 1.0},
            "rotation": {"x": -0.5, "y": 0.5, "z": -0.5, "w": 0.5},
        },
    }
    width, height, fx, cx, cy = 9, 5, 4.0, 4.0, 2.0
    depth = np.full((height, width), np.inf)
    depth[:, 6] = 2.0  # a person 2 m ahead, two columns right of the centre
    t = 100 * MS
    specs = [
        Spec("/tf_static", TF, 0, tf(optical)),
        Spec("/tf", TF, 0, tf(transform(0, "map", "base_link", 1.0, 0.0, 0.0))),
        Spec("/tf", TF, 200 * MS, tf(transform(200 * MS, "map", "base_link", 1.0, 0.0, 0.0))),
        Spec(
            "/camera/depth/camera_info",
            "sensor_msgs/msg/CameraInfo",
            t,
            camera_info(t, "camera_optical", width, height, fx, cx, cy),
        ),
        Spec(
            "/camera/depth/image",
            "sensor_msgs/msg/Image",
            t,
            depth_image(t, "camera_optical", depth, "32FC1"),
        ),
        Spec(
            "/detections",
            "vision_msgs/msg/Detection2DArray",
            t,
            detections_2d(t, "camera_optical", [(6.0, 2.0)]),
        ),
    ]
    for fmt in ("mcap", "ros1"):
        found, stats = read(write(tmp_path, fmt, specs))
        assert len(found) == 1, stats.lines()
        frame = found[0]
        assert (frame.depth.pose.x, frame.depth.pose.y, frame.depth.pose.yaw) == pytest.approx(
            (1, 0, 0)
        )
        assert frame.depth.angles[0] < frame.depth.angles[-1]
        bearing = math.atan2(-(6.0 - cx), fx)
        distance = 2.0 * math.hypot(1.0, (6.0 - cx) / fx)
        assert frame.humans.positions == pytest.approx(
            np.array([[1.0 + distance * math.cos(bearing), distance * math.sin(bearing)]])
        )


def test_missing_depth_topic_is_a_clear_error(tmp_path: Path) -> None:
    specs = [Spec("/tf", TF, 1, tf(transform(1, "map", "laser", 0, 0, 0)))]
    with (
        open_recording(write(tmp_path, "mcap", specs)) as recording,
        pytest.raises(RecordingError, match="no depth topic"),
    ):
        list(frames(recording))


def test_late_and_duplicate_depth_messages_are_counted(tmp_path: Path) -> None:
    specs = [
        Spec("/tf", TF, t * MS, tf(transform(t * MS, "map", "laser", 0, 0, 0)))
        for t in range(0, 3001, 100)
    ]
    specs += [Spec("/scan", SCAN, t * MS, scan(t * MS, "laser", [1.0])) for t in (500, 1000)]
    specs.append(Spec("/scan", SCAN, 1001 * MS, scan(1000 * MS, "laser", [1.0])))  # duplicate
    specs.append(Spec("/scan", SCAN, 2500 * MS, scan(400 * MS, "laser", [1.0])))  # 2 s late
    found, stats = read(write(tmp_path, "mcap", specs))
    assert [f.stamp_ns // MS for f in found] == [500, 1000]
    assert stats.skipped == {
        "duplicate depth stamp": 1,
        "stamp older than an emitted frame (beyond the reorder window): frames at 0.400 s, "
        "frames already emitted at 0.500..1.000 s (sync.reorder_window: how much later than "
        "its topic's usual delay a message may arrive)": 1,
    }


class _Msg:
    """A minimal stand-in for decoded messages in the memory test."""

    def __init__(self, **fields: Any) -> None:
        self.__dict__.update(fields)


def test_memory_does_not_grow_with_the_recording() -> None:
    roles = RoleAssignment("/scan", "/people", None, None, ("/tf",), None, ())

    types = {"/scan": SCAN, "/people": PEOPLE, "/tf": TF}
    stats = ReadingStats()
    options = RecordingOptions()
    assembler = FrameAssembler(options, roles, types, stats, None)

    def stamp(t: int) -> _Msg:
        return _Msg(sec=t // SEC, nanosec=t % SEC)

    biggest = 0
    emitted = 0
    for i in range(3000):  # 300 s at 10 Hz
        t = i * 100 * MS
        q = _Msg(x=0.0, y=0.0, z=0.0, w=1.0)
        link = _Msg(
            header=_Msg(frame_id="map", stamp=stamp(t)),
            child_frame_id="laser",
            transform=_Msg(translation=_Msg(x=i * 0.01, y=0.0, z=0.0), rotation=q),
        )
        emitted += len(list(assembler.feed("/tf", TF, t, _Msg(transforms=[link]))))
        laser = _Msg(
            header=_Msg(frame_id="laser", stamp=stamp(t)),
            ranges=[1.0],
            angle_min=0.0,
            angle_increment=0.1,
            range_min=0.1,
            range_max=5.0,
        )
        emitted += len(list(assembler.feed("/scan", SCAN, t + MS, laser)))
        people = _Msg(header=_Msg(frame_id="laser", stamp=stamp(t)), detections=[])
        emitted += len(list(assembler.feed("/people", PEOPLE, t + 2 * MS, people)))
        biggest = max(biggest, assembler.held())
    assert emitted > 2900
    assert biggest < 40


def test_the_static_map_of_a_recording(tmp_path: Path) -> None:
    cells = np.zeros((3, 4))
    cells[1, 2] = 100
    specs = [
        *robot(),
        Spec(
            "/map", "nav_msgs/msg/OccupancyGrid", 0, occupancy_grid(0, "map", cells, 0.5, (-1, -1))
        ),
    ]
    for fmt in ("mcap", "ros1"):
        with open_recording(write(tmp_path, fmt, specs)) as recording:
            static = recording_map(recording, assign_roles(recording, RecordingOptions()))
        assert static is not None
        assert static.geometry.shape == (3, 4)
        assert static.occupied.sum() == 1
        assert static.occupied[1, 2]
