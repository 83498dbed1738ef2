"""The recording as a timeline: which message is logged when, with which stamp."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from evlog.measurements import Pose2D
from evlog.simulate import recording_messages
from evlog.simulate.message_builder import MessageBuilder
from evlog.simulate.recording_messages import OPTICAL_ROTATION, Transform, yaw_quaternion
from evlog.simulate.scenario import (
    DepthCameraSpec,
    DetectorSpec,
    Interval,
    LaserSpec,
    PointCloudSpec,
    Scenario,
)
from evlog.simulate.scene_truth import class_grid
from evlog.simulate.sensing import FrameReadings, SensorSimulator
from evlog.simulate.world import mount_pose, rasterize, robot_pose

__all__ = ["Event", "TopicSpec", "recording_events", "recording_topics"]

_NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class TopicSpec:
    """One topic of the recording."""

    topic: str
    typename: str
    latched: bool = False


@dataclass(frozen=True, slots=True)
class Event:
    """One message to write."""

    log_time_ns: int
    order: int
    topic: str
    message: object


DETECTOR_TYPES = {
    "detection3d": "vision_msgs/msg/Detection3DArray",
    "detection2d": "vision_msgs/msg/Detection2DArray",
    "people": "people_msgs/msg/People",
    "position_measurements": "people_msgs/msg/PositionMeasurementArray",
}
"""The message type each kind of detector publishes."""


def recording_topics(scenario: Scenario) -> list[TopicSpec]:
    """The recording's topics, in the order their connections are written."""
    topics = [
        TopicSpec("/tf_static", "tf2_msgs/msg/TFMessage", latched=True),
        TopicSpec(scenario.map.topic, "nav_msgs/msg/OccupancyGrid", latched=True),
        TopicSpec("/tf", "tf2_msgs/msg/TFMessage"),
    ]
    depth = scenario.depth
    if isinstance(depth, LaserSpec):
        topics.append(TopicSpec(depth.topic, "sensor_msgs/msg/LaserScan"))
    elif isinstance(depth, PointCloudSpec):
        topics.append(TopicSpec(depth.topic, "sensor_msgs/msg/PointCloud2"))
    else:
        topics.append(TopicSpec(depth.topic, "sensor_msgs/msg/Image"))
        topics.append(TopicSpec(depth.info_topic, "sensor_msgs/msg/CameraInfo"))
    if scenario.detector is not None:
        topics.append(TopicSpec(scenario.detector.topic, DETECTOR_TYPES[scenario.detector.kind]))
    if scenario.sound is not None:
        topics.append(TopicSpec(scenario.sound.topic, "odas_ros_msgs/msg/OdasSslArrayStamped"))
    topics.append(TopicSpec(scenario.ground_truth.topic, "evlog_msgs/msg/GroundTruth"))
    return topics


class _Clock:
    """The timing draws: stamp jitter and latencies, from their own random stream."""

    def __init__(self, scenario: Scenario) -> None:
        self._rng = np.random.default_rng([scenario.seed, 4])
        self._jitter = scenario.timing.stamp_jitter

    def stamp(self, true_ns: int) -> int:
        draw = float(np.clip(self._rng.normal(0.0, 1.0), -3.0, 3.0))
        return true_ns + round(draw * self._jitter * _NS)

    def logged(self, stamp_ns: int, latency: Interval) -> int:
        return stamp_ns + round(float(self._rng.uniform(latency.low, latency.high)) * _NS)


def _static_transforms(scenario: Scenario, stamp_ns: int) -> list[Transform]:
    body = scenario.robot.frame_id
    mounts = []
    depth = scenario.depth
    mounts.append((depth.frame_id, depth.mount))
    if scenario.sound is not None:
        mounts.append((scenario.sound.frame_id, scenario.sound.mount))
    items = [
        Transform(stamp_ns, body, frame, (m.x, m.y, m.z), yaw_quaternion(m.yaw))
        for frame, m in mounts
    ]
    if isinstance(depth, DepthCameraSpec):
        items.append(
            Transform(
                stamp_ns, depth.frame_id, depth.optical_frame_id, (0.0, 0.0, 0.0), OPTICAL_ROTATION
            )
        )
    return items


def _pose_transforms(scenario: Scenario, stamp_ns: int) -> list[Transform]:
    robot = scenario.robot
    t = (stamp_ns - scenario.timing.start_ns) / _NS
    pose = robot_pose(robot, t)
    map_frame = scenario.map.frame_id
    if robot.odom_frame_id is None:
        return [
            Transform(
                stamp_ns, map_frame, robot.frame_id, (pose.x, pose.y, 0.0), yaw_quaternion(pose.yaw)
            )
        ]
    offset = robot.odom_offset
    odom_pose = Pose2D(offset.x, offset.y, offset.yaw).inverse().compose(pose)
    return [
        Transform(
            stamp_ns,
            map_frame,
            robot.odom_frame_id,
            (offset.x, offset.y, 0.0),
            yaw_quaternion(offset.yaw),
        ),
        Transform(
            stamp_ns,
            robot.odom_frame_id,
            robot.frame_id,
            (odom_pose.x, odom_pose.y, 0.0),
            yaw_quaternion(odom_pose.yaw),
        ),
    ]


def _spatial_detections(
    scenario: Scenario,
    detector: DetectorSpec,
    build: MessageBuilder,
    stamp: int,
    readings: FrameReadings,
) -> object:
    """The detector's message of positions: vision_msgs 3D or people_msgs."""
    depth = scenario.depth
    found = readings.detections
    if detector.kind == "people":
        return recording_messages.people(build, detector, stamp, depth.frame_id, found)
    if detector.kind == "position_measurements":
        sensor = mount_pose(readings.body, depth.mount)
        frame = scenario.map.frame_id
        return recording_messages.position_measurements(
            build, detector, stamp, frame, sensor, found
        )
    return recording_messages.detections_3d(build, detector, stamp, depth.frame_id, found)


def recording_events(scenario: Scenario, build: MessageBuilder) -> Iterator[Event]:
    """Every message of the recording, in the order it is made (not yet log order).

    Frame ``k``'s measurements are taken at its true time ``T_k``. Each sensor stamps its
    message at ``T_k`` plus a jitter (Gaussian, the scenario's ``stamp_jitter``, clipped to
    three deviations), but a Detection2DArray copies its image's stamp; the message is
    logged ``latency`` later (drawn per message, per sensor). The ground truth is stamped
    and logged at ``T_k``. ``/tf`` runs at the robot's ``tf_rate`` from one period before
    frame 0 to one after the last, stamped exactly and logged 1-3 ms later; ``/tf_static``
    and the map are logged first, latched, one second before frame 0. Events come in log
    order (ties in the order they were made), so log order differs from stamp order across
    topics, as in a real recording.
    """
    timing = scenario.timing
    clock = _Clock(scenario)
    order = itertools.count()
    first_ns = timing.start_ns - _NS
    static_map = rasterize(scenario.map.geometry, scenario.map.obstacles)
    yield Event(
        first_ns,
        next(order),
        "/tf_static",
        recording_messages.transforms(build, _static_transforms(scenario, first_ns)),
    )
    yield Event(
        first_ns,
        next(order),
        scenario.map.topic,
        recording_messages.occupancy_grid(build, scenario.map, first_ns, static_map),
    )
    tf_period = 1.0 / scenario.robot.tf_rate
    tf_count = math.floor(timing.duration / tf_period + 1e-9) + 3
    for tick in range(tf_count):
        stamp = timing.start_ns + round((tick - 1) * tf_period * _NS)
        logged = clock.logged(stamp, Interval(0.001, 0.003))
        yield Event(
            logged,
            next(order),
            "/tf",
            recording_messages.transforms(build, _pose_transforms(scenario, stamp)),
        )
    sensors = SensorSimulator(scenario)
    scan_time = 1.0 / timing.rate
    for index in range(timing.frames):
        readings = sensors.frame(index)
        true_ns = timing.frame_stamp_ns(index)
        depth = scenario.depth
        depth_stamp = clock.stamp(true_ns)
        depth_logged = clock.logged(depth_stamp, depth.latency)
        if isinstance(depth, LaserSpec):
            message = recording_messages.laser_scan(
                build, depth, depth_stamp, readings.ranges, scan_time
            )
            yield Event(depth_logged, next(order), depth.topic, message)
        elif isinstance(depth, PointCloudSpec):
            message = recording_messages.point_cloud(build, depth, depth_stamp, readings.ranges)
            yield Event(depth_logged, next(order), depth.topic, message)
        else:
            message = recording_messages.depth_image(build, depth, depth_stamp, readings.ranges)
            yield Event(depth_logged, next(order), depth.topic, message)
            info = recording_messages.camera_info(build, depth, depth_stamp)
            yield Event(depth_logged + 200_000, next(order), depth.info_topic, info)
        detector = scenario.detector
        if detector is not None:
            if detector.kind == "detection2d" and isinstance(depth, DepthCameraSpec):
                stamp = depth_stamp
                message = recording_messages.detections_2d(
                    build, detector, depth, stamp, readings.detections
                )
            else:
                stamp = clock.stamp(true_ns)
                message = _spatial_detections(scenario, detector, build, stamp, readings)
            yield Event(clock.logged(stamp, detector.latency), next(order), detector.topic, message)
        sound = scenario.sound
        if sound is not None:
            stamp = clock.stamp(true_ns)
            message = recording_messages.sound_sources(build, sound, stamp, readings.sound)
            yield Event(clock.logged(stamp, sound.latency), next(order), sound.topic, message)
        classes = class_grid(scenario.map.geometry, static_map, readings.agents)
        truth = recording_messages.ground_truth(
            build, scenario.ground_truth, scenario.map, true_ns, readings, classes
        )
        yield Event(true_ns, next(order), scenario.ground_truth.topic, truth)
