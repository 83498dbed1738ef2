"""The simulated readings as ROS messages (ROS 2 or ROS 1 layouts), one function per type.

The ROS conventions: REP 103 frames, REP 117 ranges (+inf: no return), REP 118 depth images.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.cell_classes import CellClass, encode_runs
from evlog.measurements import Pose2D
from evlog.simulate.message_builder import MessageBuilder, Values
from evlog.simulate.raycast import elementwise
from evlog.simulate.scenario import (
    DepthCameraSpec,
    DetectorSpec,
    GroundTruthSpec,
    LaserSpec,
    MapSpec,
    PointCloudSpec,
    SoundSpec,
)
from evlog.simulate.sensing import Detection, FrameReadings, SoundSource

__all__ = [
    "OPTICAL_ROTATION",
    "Transform",
    "camera_info",
    "depth_image",
    "detections_2d",
    "detections_3d",
    "ground_truth",
    "laser_scan",
    "occupancy_grid",
    "people",
    "point_cloud",
    "position_measurements",
    "sound_sources",
    "transforms",
    "yaw_quaternion",
]

OPTICAL_ROTATION = (-0.5, 0.5, -0.5, 0.5)
"""Quaternion ``(x, y, z, w)`` of an optical frame in its camera's body frame."""


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """The quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` about z."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


@dataclass(frozen=True, slots=True)
class Transform:
    """One ``geometry_msgs/TransformStamped``: ``child``'s pose in ``parent``."""

    stamp_ns: int
    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]


def transforms(build: MessageBuilder, items: list[Transform]) -> object:
    """A ``tf2_msgs/msg/TFMessage`` holding ``items``."""
    return build.build(
        "tf2_msgs/msg/TFMessage",
        {
            "transforms": [
                {
                    "header": build.header(item.stamp_ns, item.parent, counter="/tf"),
                    "child_frame_id": item.child,
                    "transform": {
                        "translation": dict(zip("xyz", item.translation, strict=True)),
                        "rotation": dict(zip("xyzw", item.rotation, strict=True)),
                    },
                }
                for item in items
            ]
        },
    )


def laser_scan(
    build: MessageBuilder,
    spec: LaserSpec,
    stamp_ns: int,
    ranges: NDArray[np.float64],
    scan_time: float,
) -> object:
    """A ``sensor_msgs/msg/LaserScan`` of ``ranges`` ``(beams,)``."""
    return build.build(
        "sensor_msgs/msg/LaserScan",
        {
            "header": build.header(stamp_ns, spec.frame_id, counter=spec.topic),
            "angle_min": -spec.fov / 2,
            "angle_max": spec.fov / 2,
            "angle_increment": spec.angle_increment,
            "time_increment": 0.0,
            "scan_time": scan_time,
            "range_min": spec.range_min,
            "range_max": spec.range_max,
            "ranges": ranges.astype(np.float32),
        },
    )


def depth_image(
    build: MessageBuilder, spec: DepthCameraSpec, stamp_ns: int, depth: NDArray[np.float64]
) -> object:
    """A depth ``sensor_msgs/msg/Image``: every row is ``depth`` ``(width,)``."""
    if spec.encoding == "16UC1":
        valid = np.isfinite(depth)
        millimetres = np.where(valid, np.round(np.where(valid, depth, 0.0) * 1000.0), 0.0)
        row = np.clip(millimetres, 0, 65535).astype("<u2")
    else:
        row = depth.astype("<f4")
    image = np.tile(row, (spec.height, 1))
    return build.build(
        "sensor_msgs/msg/Image",
        {
            "header": build.header(stamp_ns, spec.optical_frame_id, counter=spec.topic),
            "height": spec.height,
            "width": spec.width,
            "encoding": spec.encoding,
            "is_bigendian": 0,
            "step": spec.width * image.itemsize,
            "data": np.frombuffer(image.tobytes(), dtype=np.uint8),
        },
    )


_FLOAT32 = 7
"""``sensor_msgs/PointField`` FLOAT32."""
_FLOOR_DISTANCE = 1.5
"""How far out (m) a point cloud's floor points lie."""


def point_cloud(
    build: MessageBuilder, spec: PointCloudSpec, stamp_ns: int, ranges: NDArray[np.float64]
) -> object:
    """A ``sensor_msgs/msg/PointCloud2`` of the hits ``ranges`` ``(beams,)`` (see the spec).

    Rows: one per layer height, then the floor; ``+inf`` ranges are NaN points.
    """
    bearings = np.array(spec.bearings, dtype=np.float64)
    cos, sin = elementwise(math.cos, bearings), elementwise(math.sin, bearings)
    hit = np.isfinite(ranges)
    distance = np.where(hit, ranges, np.nan)
    rows = [(distance, np.full(spec.beams, height)) for height in spec.layers]
    if spec.floor:
        seen = ~(distance <= _FLOOR_DISTANCE)  # no hit (NaN) compares False: floor seen
        far = np.where(seen, _FLOOR_DISTANCE, np.nan)
        rows.append((far, np.full(spec.beams, -spec.mount.z)))
    points = np.zeros((len(rows), spec.beams, 4), dtype="<f4")
    for row, (reach, height) in enumerate(rows):
        points[row, :, 0] = reach * cos
        points[row, :, 1] = reach * sin
        points[row, :, 2] = np.where(np.isfinite(reach), height, np.nan)
        points[row, :, 3] = np.where(np.isfinite(reach), 100.0, 0.0)
    fields = [
        {"name": name, "offset": 4 * index, "datatype": _FLOAT32, "count": 1}
        for index, name in enumerate(("x", "y", "z", "intensity"))
    ]
    return build.build(
        "sensor_msgs/msg/PointCloud2",
        {
            "header": build.header(stamp_ns, spec.frame_id, counter=spec.topic),
            "height": len(rows),
            "width": spec.beams,
            "fields": fields,
            "is_bigendian": False,
            "point_step": 16,
            "row_step": 16 * spec.beams,
            "data": np.frombuffer(points.tobytes(), dtype=np.uint8),
            "is_dense": False,
        },
    )


def people(
    build: MessageBuilder,
    spec: DetectorSpec,
    stamp_ns: int,
    frame_id: str,
    found: tuple[Detection, ...],
) -> object:
    """A ``people_msgs/msg/People`` (a people tracker's), in the depth sensor's ``frame_id``."""
    return build.build(
        "people_msgs/msg/People",
        {
            "header": build.header(stamp_ns, frame_id, counter=spec.topic),
            "people": [
                {
                    "name": str(index),
                    "position": {"x": detection.x, "y": detection.y, "z": detection.z},
                    "reliability": detection.score,
                }
                for index, detection in enumerate(found)
            ],
        },
    )


def position_measurements(
    build: MessageBuilder,
    spec: DetectorSpec,
    stamp_ns: int,
    frame_id: str,
    sensor: Pose2D,
    found: tuple[Detection, ...],
) -> object:
    """A leg_detector's ``people_msgs/msg/PositionMeasurementArray``, in the fixed ``frame_id``.

    The detections (in the depth sensor's frame, whose pose in ``frame_id`` is
    ``sensor``) are given in ``frame_id``, as leg_detector gives them in its fixed
    frame.
    """
    local = np.array([[d.x, d.y] for d in found], dtype=np.float64).reshape(-1, 2)
    placed = sensor.to_parent(local)
    variance = max(spec.position_noise, 0.05) ** 2
    measurements = [
        {
            "header": build.header(stamp_ns, frame_id, counter=f"{spec.topic}#{index}"),
            "name": "leg_detector",
            "object_id": str(index),
            "pos": {"x": float(x), "y": float(y), "z": detection.z},
            "reliability": detection.score,
            "covariance": [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, 1e3],
            "initialization": 0,
        }
        for index, (detection, (x, y)) in enumerate(zip(found, placed, strict=True))
    ]
    return build.build(
        "people_msgs/msg/PositionMeasurementArray",
        {
            "header": build.header(stamp_ns, frame_id, counter=spec.topic),
            "people": measurements,
            "cooccurrence": [],
        },
    )


def _intrinsics(spec: DepthCameraSpec) -> tuple[float, float, float]:
    """``(f, cx, cy)`` in pixels."""
    return spec.focal_length, (spec.width - 1) / 2, (spec.height - 1) / 2


def camera_info(build: MessageBuilder, spec: DepthCameraSpec, stamp_ns: int) -> object:
    """The ``sensor_msgs/msg/CameraInfo`` of the depth camera: a pinhole, no distortion."""
    f, cx, cy = _intrinsics(spec)
    return build.build(
        "sensor_msgs/msg/CameraInfo",
        {
            "header": build.header(stamp_ns, spec.optical_frame_id, counter=spec.info_topic),
            "height": spec.height,
            "width": spec.width,
            "distortion_model": "plumb_bob",
            "d": [0.0] * 5,
            "k": [f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
            "r": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "p": [f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
        },
    )


def _hypothesis(spec: DetectorSpec, detection: Detection, position: Values) -> Values:
    variance = max(spec.position_noise, 0.05) ** 2
    covariance = np.zeros(36)
    covariance[[0, 7, 14]] = variance
    covariance[[21, 28, 35]] = 1e3
    return {
        "hypothesis": {"class_id": spec.class_id, "score": detection.score},
        "pose": {
            "pose": {"position": position, "orientation": {"w": 1.0}},
            "covariance": covariance,
        },
    }


def detections_3d(
    build: MessageBuilder,
    spec: DetectorSpec,
    stamp_ns: int,
    frame_id: str,
    found: tuple[Detection, ...],
) -> object:
    """A ``vision_msgs/msg/Detection3DArray``, positions in the depth sensor's ``frame_id``."""
    detections = []
    for index, detection in enumerate(found):
        position = {"x": detection.x, "y": detection.y, "z": detection.z}
        detections.append(
            {
                "header": build.header(stamp_ns, frame_id, counter=f"{spec.topic}#{index}"),
                "results": [_hypothesis(spec, detection, position)],
                "bbox": {
                    "center": {"position": position, "orientation": {"w": 1.0}},
                    "size": {"x": detection.width, "y": detection.width, "z": detection.height},
                },
                "id": str(index),
            }
        )
    return build.build(
        "vision_msgs/msg/Detection3DArray",
        {"header": build.header(stamp_ns, frame_id, counter=spec.topic), "detections": detections},
    )


def detections_2d(
    build: MessageBuilder,
    spec: DetectorSpec,
    camera: DepthCameraSpec,
    stamp_ns: int,
    found: tuple[Detection, ...],
) -> object:
    """A ``vision_msgs/msg/Detection2DArray``: boxes in the depth camera's pixels."""
    f, cx, cy = _intrinsics(camera)
    detections = []
    for index, detection in enumerate(found):
        depth = max(detection.x, 1e-3)
        # Optical frame: x right (-y of the body), y down (-z), z forward (x).
        u = f * -detection.y / depth + cx
        v = f * -detection.z / depth + cy
        position = {"x": -detection.y, "y": -detection.z, "z": detection.x}
        detections.append(
            {
                "header": build.header(
                    stamp_ns, camera.optical_frame_id, counter=f"{spec.topic}#{index}"
                ),
                "results": [_hypothesis(spec, detection, position)],
                "bbox": {
                    "center": {"position": {"x": u, "y": v}, "theta": 0.0},
                    "size_x": f * detection.width / depth,
                    "size_y": f * detection.height / depth,
                },
                "id": str(index),
            }
        )
    return build.build(
        "vision_msgs/msg/Detection2DArray",
        {
            "header": build.header(stamp_ns, camera.optical_frame_id, counter=spec.topic),
            "detections": detections,
        },
    )


def sound_sources(
    build: MessageBuilder, spec: SoundSpec, stamp_ns: int, sources: tuple[SoundSource, ...]
) -> object:
    """An ``odas_ros_msgs/msg/OdasSslArrayStamped`` of ``sources``."""
    return build.build(
        "odas_ros_msgs/msg/OdasSslArrayStamped",
        {
            "header": build.header(stamp_ns, spec.frame_id, counter=spec.topic),
            "sources": [
                {"x": source.x, "y": source.y, "z": source.z, "e": source.energy}
                for source in sources
            ],
        },
    )


def occupancy_grid(
    build: MessageBuilder, spec: MapSpec, stamp_ns: int, occupied: NDArray[np.bool_]
) -> object:
    """The static map as a ``nav_msgs/msg/OccupancyGrid``: 100 on obstacles, 0 elsewhere."""
    geometry = spec.geometry
    return build.build(
        "nav_msgs/msg/OccupancyGrid",
        {
            "header": build.header(stamp_ns, spec.frame_id, counter=spec.topic),
            "info": {
                "map_load_time": build.time(stamp_ns),
                "resolution": geometry.resolution,
                "width": geometry.cols,
                "height": geometry.rows,
                "origin": {
                    "position": {"x": geometry.origin_x, "y": geometry.origin_y},
                    "orientation": {"w": 1.0},
                },
            },
            "data": np.where(occupied, 100, 0).astype(np.int8).ravel(),
        },
    )


def ground_truth(
    build: MessageBuilder,
    spec: GroundTruthSpec,
    map_spec: MapSpec,
    stamp_ns: int,
    readings: FrameReadings,
    classes: NDArray[np.uint8],
) -> object:
    """An ``evlog_msgs/msg/GroundTruth`` of ``classes`` ``(rows, cols)`` uint8."""
    geometry = map_spec.geometry
    starts, lengths, values = encode_runs(classes)
    agents = []
    for agent, in_view in zip(readings.agents, readings.in_view, strict=True):
        human = agent.spec.kind == "human"
        if human:
            cell_class = CellClass.STATIC_HUMAN if agent.static else CellClass.MOBILE_HUMAN
        else:
            cell_class = CellClass.STATIC_OBJECT if agent.static else CellClass.MOBILE_OBJECT
        agents.append(
            {
                "name": agent.spec.name,
                "kind": 0 if human else 1,
                "cell_class": int(cell_class),
                "x": agent.x,
                "y": agent.y,
                "radius": agent.spec.radius,
                "talking": agent.talking,
                "in_view": in_view,
            }
        )
    return build.build(
        "evlog_msgs/msg/GroundTruth",
        {
            "header": build.header(stamp_ns, map_spec.frame_id, counter=spec.topic),
            "frame": readings.index,
            "rows": geometry.rows,
            "cols": geometry.cols,
            "resolution": geometry.resolution,
            "origin_x": geometry.origin_x,
            "origin_y": geometry.origin_y,
            "static_after": spec.static_after,
            "motion_tolerance": spec.motion_tolerance,
            "run_starts": starts,
            "run_lengths": lengths,
            "run_classes": values,
            "agents": agents,
        },
    )
