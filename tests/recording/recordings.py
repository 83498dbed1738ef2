"""Small hand-made recordings, written with the real libraries, in every format.

A recording is described once, format-neutrally, as :class:`Spec` entries whose
message is a nested dict of field values (missing fields take defaults); the
writers turn the dicts into the right typestore's classes (ROS 1's Header has a
``seq``) and write MCAP (ros2 / ros1 profile, via mcap's Writer), ROS 2 bags (.db3
and .mcap storage, via rosbags' rosbag2 Writer) and ROS 1 bags (rosbags' rosbag1
Writer).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Nodetype
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as Bag2Writer
from rosbags.typesys.msg import denormalize_msgtype

from evlog.ros import ros1_msgdef, ros1_typestore, ros2_msgdef, ros2_typestore
from evlog.simulate.message_builder import NUMPY_TYPES

if TYPE_CHECKING:
    from collections.abc import Iterable

    from rosbags.typesys.store import Typestore

FORMATS = ("mcap", "mcap-ros1", "ros2-db3", "ros2-mcap", "ros1")

_NUMPY = NUMPY_TYPES


class Spec(NamedTuple):
    """One message of a hand-made recording."""

    topic: str
    typename: str
    log_time_ns: int
    fields: dict[str, Any]


def _default(kind: int, arg: Any) -> Any:
    if kind == Nodetype.BASE:
        name = arg[0]
        return "" if name == "string" else False if name == "bool" else 0
    if kind == Nodetype.ARRAY:
        (subkind, subarg), length = arg
        if subkind == Nodetype.BASE:
            return np.zeros(length, dtype=_NUMPY[subarg[0]])
        return None
    return None


def _fields(typestore: Typestore, typename: str) -> Sequence[tuple[str, tuple[Nodetype, Any]]]:
    """``typename``'s fields as (name, (kind, argument)): the argument's type depends on
    the kind, which rosbags' union of tuples cannot narrow by ``kind ==``, hence Any."""
    return typestore.fielddefs[typename][1]


def build(typestore: Typestore, typename: str, values: dict[str, Any]) -> Any:
    """A message of ``typename`` from nested dicts; absent fields get defaults.

    Field names match case-insensitively (ROS 1 CameraInfo's ``K`` is ROS 2's ``k``).
    """
    kwargs: dict[str, Any] = {}
    for name, (kind, arg) in _fields(typestore, typename):
        value = values.get(name, values.get(name.lower()))
        if kind == Nodetype.NAME:
            kwargs[name] = build(typestore, arg, value or {})
        elif kind == Nodetype.BASE:
            kwargs[name] = _default(kind, arg) if value is None else value
        else:
            (subkind, subarg), length = arg
            items = [] if value is None else value
            if subkind == Nodetype.BASE and subarg[0] != "string":
                array = np.asarray(items, dtype=_NUMPY[subarg[0]])
                if kind == Nodetype.ARRAY and value is None:
                    array = np.zeros(length, dtype=_NUMPY[subarg[0]])
                kwargs[name] = array
            elif subkind == Nodetype.BASE:
                kwargs[name] = list(items)
            else:
                kwargs[name] = [build(typestore, subarg, item) for item in items]
    unknown = set(values) - {name.lower() for name, _ in typestore.fielddefs[typename][1]}
    unknown -= {name for name, _ in typestore.fielddefs[typename][1]}
    assert not unknown, f"{typename} has no fields {unknown}"
    return typestore.types[typename](**kwargs)


def write(
    directory: Path,
    fmt: str,
    specs: Iterable[Spec],
    *,
    embed: bool = True,
    name: str = "rec",
    chunk_size: int = 1024 * 1024,
    compression: str = "zstd",
    empty: Sequence[tuple[str, str]] = (),
) -> Path:
    """Write ``specs`` as a recording of format ``fmt`` in ``directory``; its path.

    ``empty``: ``(topic, typename)`` of topics declared with no message (bags only).

    ``embed=False`` writes MCAP schemas without their text (to test evlog's own);
    ``chunk_size`` and ``compression`` shape MCAP chunks (``zstd``, ``lz4``, ``none``) and
    ROS 1 bag chunks (``bz2``, ``lz4``; anything else: uncompressed).
    """
    specs = sorted(specs, key=lambda s: s.log_time_ns)
    if empty and fmt not in {"ros1", "ros2-db3", "ros2-mcap"}:
        raise ValueError(f"empty topics are written in bags only, not {fmt!r}")
    if fmt in {"mcap", "mcap-ros1"}:
        path = directory / f"{name}.{fmt}.mcap"
        _write_mcap(
            path,
            specs,
            ros1=fmt == "mcap-ros1",
            embed=embed,
            chunk_size=chunk_size,
            compression=CompressionType[compression.upper()],
        )
    elif fmt in {"ros2-db3", "ros2-mcap"}:
        path = directory / f"{name}.{fmt}"
        plugin = StoragePlugin.SQLITE3 if fmt == "ros2-db3" else StoragePlugin.MCAP
        _write_bag2(path, plugin, specs, empty)
    elif fmt == "ros1":
        path = directory / f"{name}.bag"
        _write_bag1(path, specs, empty, chunk_size=chunk_size, compression=compression)
    else:
        raise ValueError(fmt)
    return path


def _write_bag2(
    path: Path, plugin: StoragePlugin, specs: list[Spec], empty: Sequence[tuple[str, str]]
) -> None:
    typestore = ros2_typestore()
    with Bag2Writer(path, version=9, storage_plugin=plugin) as writer:
        connections: dict[str, Any] = {}
        for topic, typename in empty:
            writer.add_connection(topic, typename, typestore=typestore)
        for spec in specs:
            if spec.topic not in connections:
                connections[spec.topic] = writer.add_connection(
                    spec.topic, spec.typename, typestore=typestore
                )
            message = build(typestore, spec.typename, spec.fields)
            data = typestore.serialize_cdr(message, spec.typename)
            writer.write(connections[spec.topic], spec.log_time_ns, data)


def _write_bag1(
    path: Path,
    specs: list[Spec],
    empty: Sequence[tuple[str, str]],
    *,
    chunk_size: int,
    compression: str,
) -> None:
    typestore = ros1_typestore()
    bag1 = Bag1Writer(path)
    if compression in {"bz2", "lz4"}:
        bag1.set_compression(Bag1Writer.CompressionFormat[compression.upper()])
    bag1.chunk_threshold = chunk_size
    with bag1:
        connections: dict[str, Any] = {}
        for topic, typename in empty:
            bag1.add_connection(topic, typename, typestore=typestore)
        for spec in specs:
            if spec.topic not in connections:
                connections[spec.topic] = bag1.add_connection(
                    spec.topic, spec.typename, typestore=typestore
                )
            message = build(typestore, spec.typename, spec.fields)
            data = typestore.serialize_ros1(message, spec.typename)
            bag1.write(connections[spec.topic], spec.log_time_ns, data)


def _write_mcap(
    path: Path,
    specs: list[Spec],
    *,
    ros1: bool,
    embed: bool,
    chunk_size: int,
    compression: CompressionType,
) -> None:
    typestore = ros1_typestore() if ros1 else ros2_typestore()
    with path.open("wb") as stream:
        writer = McapWriter(stream, chunk_size=chunk_size, compression=compression)
        writer.start(profile="ros1" if ros1 else "ros2", library="evlog-tests")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        for spec in specs:
            if spec.typename not in schemas:
                if ros1:
                    text, _ = ros1_msgdef(spec.typename)
                    name, encoding = denormalize_msgtype(spec.typename), SchemaEncoding.ROS1
                else:
                    text, name, encoding = ros2_msgdef(spec.typename), spec.typename, "ros2msg"
                schemas[spec.typename] = writer.register_schema(
                    name, encoding, text.encode() if embed else b""
                )
            if spec.topic not in channels:
                channels[spec.topic] = writer.register_channel(
                    spec.topic,
                    MessageEncoding.ROS1 if ros1 else MessageEncoding.CDR,
                    schemas[spec.typename],
                )
            message = build(typestore, spec.typename, spec.fields)
            if ros1:
                data = typestore.serialize_ros1(message, spec.typename)
            else:
                data = typestore.serialize_cdr(message, spec.typename)
            writer.add_message(
                channels[spec.topic], spec.log_time_ns, bytes(data), spec.log_time_ns
            )
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated


# Builders of the message dicts used across the tests.

SEC = 1_000_000_000


def stamp(ns: int) -> dict[str, int]:
    """A ``builtin_interfaces/Time`` dict."""
    return {"sec": ns // SEC, "nanosec": ns % SEC}


def header(ns: int, frame: str) -> dict[str, Any]:
    """A ``std_msgs/Header`` dict."""
    return {"stamp": stamp(ns), "frame_id": frame}


def quaternion(yaw: float) -> dict[str, float]:
    """A rotation about z by ``yaw``."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}


def transform(
    ns: int, parent: str, child: str, x: float, y: float, yaw: float, z: float = 0.0
) -> dict[str, Any]:
    """A ``geometry_msgs/TransformStamped`` dict."""
    return {
        "header": header(ns, parent),
        "child_frame_id": child,
        "transform": {"translation": {"x": x, "y": y, "z": z}, "rotation": quaternion(yaw)},
    }


def tf(*transforms: dict[str, Any]) -> dict[str, Any]:
    """A ``tf2_msgs/TFMessage`` dict."""
    return {"transforms": list(transforms)}


def scan(
    ns: int,
    frame: str,
    ranges: list[float],
    angle_min: float = -0.5,
    angle_increment: float = 0.5,
    range_min: float = 0.1,
    range_max: float = 10.0,
) -> dict[str, Any]:
    """A ``sensor_msgs/LaserScan`` dict."""
    return {
        "header": header(ns, frame),
        "angle_min": angle_min,
        "angle_max": angle_min + angle_increment * (len(ranges) - 1),
        "angle_increment": angle_increment,
        "range_min": range_min,
        "range_max": range_max,
        "ranges": ranges,
    }


def odometry(ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> dict[str, Any]:
    """A ``nav_msgs/Odometry`` dict."""
    return {
        "header": header(ns, parent),
        "child_frame_id": child,
        "pose": {"pose": {"position": {"x": x, "y": y}, "orientation": quaternion(yaw)}},
    }


def pose_stamped(ns: int, frame: str, x: float, y: float, yaw: float) -> dict[str, Any]:
    """A ``geometry_msgs/PoseStamped`` dict."""
    return {
        "header": header(ns, frame),
        "pose": {"position": {"x": x, "y": y}, "orientation": quaternion(yaw)},
    }


def detections_3d(ns: int, frame: str, points: list[tuple[float, float]]) -> dict[str, Any]:
    """A ``vision_msgs/Detection3DArray`` dict of people at ``points``."""
    return {
        "header": header(ns, frame),
        "detections": [
            {
                "header": header(ns, frame),
                "results": [{"hypothesis": {"class_id": "person", "score": 0.9}}],
                "bbox": {"center": {"position": {"x": x, "y": y}, "orientation": quaternion(0)}},
            }
            for x, y in points
        ],
    }


def detections_2d(ns: int, frame: str, centres: list[tuple[float, float]]) -> dict[str, Any]:
    """A ``vision_msgs/Detection2DArray`` dict of boxes centred at pixels ``centres``."""
    return {
        "header": header(ns, frame),
        "detections": [
            {
                "header": header(ns, frame),
                "results": [{"hypothesis": {"class_id": "person", "score": 0.8}}],
                "bbox": {"center": {"position": {"x": u, "y": v}}, "size_x": 20, "size_y": 40},
            }
            for u, v in centres
        ],
    }


def camera_info(
    ns: int, frame: str, width: int, height: int, fx: float, cx: float, cy: float
) -> dict[str, Any]:
    """A ``sensor_msgs/CameraInfo`` dict (pinhole, fy = fx)."""
    k = [fx, 0.0, cx, 0.0, fx, cy, 0.0, 0.0, 1.0]
    return {
        "header": header(ns, frame),
        "width": width,
        "height": height,
        "distortion_model": "plumb_bob",
        "k": k,
        "p": [fx, 0.0, cx, 0.0, 0.0, fx, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }


def depth_image(ns: int, frame: str, depth_m: np.ndarray, encoding: str) -> dict[str, Any]:
    """A ``sensor_msgs/Image`` dict of depths in metres, as ``16UC1`` mm or ``32FC1``."""
    height, width = depth_m.shape
    if encoding == "16UC1":
        pixels = np.where(np.isfinite(depth_m), depth_m * 1000.0, 0).astype("<u2")
    else:
        pixels = depth_m.astype("<f4")
    return {
        "header": header(ns, frame),
        "height": height,
        "width": width,
        "encoding": encoding,
        "is_bigendian": 0,
        "step": width * pixels.itemsize,
        "data": np.frombuffer(pixels.tobytes(), dtype=np.uint8),
    }


def ssl(ns: int, frame: str, sources: list[tuple[float, float, float, float]]) -> dict[str, Any]:
    """An ``odas_ros_msgs/OdasSslArrayStamped`` dict of ``(x, y, z, e)`` sources."""
    return {
        "header": header(ns, frame),
        "sources": [{"x": x, "y": y, "z": z, "e": e} for x, y, z, e in sources],
    }


def sst(ns: int, frame: str, sources: list[tuple[float, float, float, float]]) -> dict[str, Any]:
    """An ``odas_ros_msgs/OdasSstArrayStamped`` dict of ``(x, y, z, activity)`` sources."""
    return {
        "header": header(ns, frame),
        "sources": [
            {"id": i + 1, "x": x, "y": y, "z": z, "activity": a}
            for i, (x, y, z, a) in enumerate(sources)
        ],
    }


def hark(ns: int, frame: str, sources: list[tuple[float, float]]) -> dict[str, Any]:
    """A ``hark_msgs/HarkSource`` dict of ``(azimuth_deg, power)`` sources."""
    return {
        "header": header(ns, frame),
        "count": 1,
        "exist_src_num": len(sources),
        "src": [
            {
                "id": i,
                "power": p,
                "azimuth": a,
                "x": math.cos(math.radians(a)),
                "y": math.sin(math.radians(a)),
            }
            for i, (a, p) in enumerate(sources)
        ],
    }


def occupancy_grid(
    ns: int, frame: str, cells: np.ndarray, resolution: float, origin: tuple[float, float]
) -> dict[str, Any]:
    """A ``nav_msgs/OccupancyGrid`` dict of ``cells`` (rows, cols) int8 values."""
    rows, cols = cells.shape
    return {
        "header": header(ns, frame),
        "info": {
            "map_load_time": stamp(ns),
            "resolution": resolution,
            "width": cols,
            "height": rows,
            "origin": {"position": {"x": origin[0], "y": origin[1]}, "orientation": quaternion(0)},
        },
        "data": cells.astype(np.int8).ravel().tolist(),
    }


FLOAT32, FLOAT64 = 7, 8
"""``sensor_msgs/PointField`` datatypes."""


def point_cloud(
    ns: int,
    frame: str,
    points: np.ndarray,
    *,
    dtype: str = "<f4",
    point_step: int | None = None,
    offsets: tuple[int, int, int] | None = None,
    names: tuple[str, str, str] = ("x", "y", "z"),
    rows: int = 1,
    row_padding: int = 0,
) -> dict[str, Any]:
    """A ``sensor_msgs/PointCloud2`` of ``points`` ``(n, 3)``: x, y, z of type ``dtype``.

    ``offsets`` place the fields in a point of ``point_step`` bytes (default: packed
    after a 4-byte ``intensity``, as lidar drivers do); ``rows`` > 1 makes an
    organized cloud, each row padded by ``row_padding`` bytes.
    """
    kind = np.dtype(dtype)
    size = kind.itemsize
    offsets = offsets or (4, 4 + size, 4 + 2 * size)
    step = point_step or 4 + 3 * size + 4
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    cols = len(points) // rows
    row_step = cols * step + row_padding
    data = np.zeros(rows * row_step, dtype=np.uint8)
    for axis, offset in enumerate(offsets):
        for row in range(rows):
            start = row * row_step + offset
            view = np.ndarray((cols,), dtype=kind, buffer=data, offset=start, strides=(step,))
            view[:] = points[row * cols : (row + 1) * cols, axis]
    fields = [
        {"name": name, "offset": offset, "datatype": FLOAT32 if size == 4 else FLOAT64, "count": 1}
        for name, offset in zip(names, offsets, strict=True)
    ]
    fields.insert(0, {"name": "intensity", "offset": 0, "datatype": FLOAT32, "count": 1})
    return {
        "header": header(ns, frame),
        "height": rows,
        "width": cols,
        "fields": fields,
        "is_bigendian": kind.byteorder == ">",
        "point_step": step,
        "row_step": row_step,
        "data": data,
        "is_dense": bool(np.isfinite(points).all()),
    }


def people(ns: int, frame: str, points: list[tuple[float, float]]) -> dict[str, Any]:
    """A ``people_msgs/People`` with a person at each ``(x, y)`` (z = 0.9)."""
    return {
        "header": header(ns, frame),
        "people": [
            {"name": f"p{i}", "position": {"x": x, "y": y, "z": 0.9}, "reliability": 0.9}
            for i, (x, y) in enumerate(points)
        ],
    }


def position_measurements(ns: int, frame: str, points: list[tuple[float, float]]) -> dict[str, Any]:
    """A ``people_msgs/PositionMeasurementArray`` (leg_detector's) at each ``(x, y)``."""
    return {
        "header": header(ns, frame),
        "people": [
            {
                "header": header(ns, frame),
                "name": "leg_detector",
                "object_id": str(i),
                "pos": {"x": x, "y": y, "z": 0.0},
                "reliability": 0.8,
            }
            for i, (x, y) in enumerate(points)
        ],
        "cooccurrence": [],
    }
