"""A 100,000-point cloud projected to a virtual scan, against a copy of its buffer.

The cloud: a 16-ring 360 degree lidar (6250 points a ring, as a Velodyne VLP-16 at
10 Hz gives), organized, ``point_step`` 32 (x, y, z, intensity FLOAT32, ring
UINT16, time FLOAT32, padding, as velodyne_pointcloud writes them), in a room
whose walls lie 3 to 9 m away, rings from -15 to +15 degrees of elevation, 5 % of
the points NaN (no return). Figures, in milliseconds (median):

- :func:`~evlog.recording.point_cloud.point_cloud_beams` with the default options
  (a height band of 0.1 to 1.8 m, bins of 0.25 degree over a full turn): the issue
  asks for at most 5 ms;
- ``bytearray`` of the cloud's data: one memcpy of its 3.2 MB, the floor of any
  pass over the points; the ratio of the two says how many such passes the
  projection costs.

Both are given as wall time (median) and as CPU time (``time.process_time``, the
mean over the repeats): on a machine shared with other jobs the wall time of a
10 ms computation includes the time others had the core, its CPU time does not.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from evlog.recording.point_cloud import CloudOptions, point_cloud_beams
from evlog.ros.message_types import RosMessage
from evlog.ros.typestore import ros2_typestore

RINGS = 16
PER_RING = 6250
POINT_STEP = 32
LIMIT_MS = 5.0


def _median_ms(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def lidar_cloud(seed: int = 0) -> RosMessage:
    """The benchmark's ``sensor_msgs/msg/PointCloud2`` (a rosbags message object)."""
    rng = np.random.default_rng(seed)
    azimuth = np.linspace(-math.pi, math.pi, PER_RING, endpoint=False)
    elevation = np.radians(np.linspace(-15.0, 15.0, RINGS))
    walls = 6.0 + 3.0 * np.cos(3.0 * azimuth)
    distance = walls[np.newaxis, :] / np.cos(elevation)[:, np.newaxis]
    planar = distance * np.cos(elevation)[:, np.newaxis]
    points = np.zeros(
        (RINGS, PER_RING),
        dtype=np.dtype(
            {
                "names": ["x", "y", "z", "intensity", "ring", "time"],
                "formats": ["<f4", "<f4", "<f4", "<f4", "<u2", "<f4"],
                "offsets": [0, 4, 8, 12, 16, 20],
                "itemsize": POINT_STEP,
            }
        ),
    )
    points["x"] = planar * np.cos(azimuth)
    points["y"] = planar * np.sin(azimuth)
    points["z"] = 0.4 + distance * np.sin(elevation)[:, np.newaxis]
    points["ring"] = np.arange(RINGS)[:, np.newaxis]
    lost = rng.random((RINGS, PER_RING)) < 0.05
    for name in ("x", "y", "z"):
        points[name][lost] = np.nan
    typestore = ros2_typestore()
    types = typestore.types
    field = types["sensor_msgs/msg/PointField"]
    fields = [
        field(name=name, offset=offset, datatype=datatype, count=1)
        for name, offset, datatype in [
            ("x", 0, 7),
            ("y", 4, 7),
            ("z", 8, 7),
            ("intensity", 12, 7),
            ("ring", 16, 4),
            ("time", 20, 7),
        ]
    ]
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=1, nanosec=0), frame_id="velodyne"
    )
    return types["sensor_msgs/msg/PointCloud2"](
        header=header,
        height=RINGS,
        width=PER_RING,
        fields=fields,
        is_bigendian=False,
        point_step=POINT_STEP,
        row_step=POINT_STEP * PER_RING,
        data=np.frombuffer(points.tobytes(), dtype=np.uint8),
        is_dense=False,
    )


def _cpu_ms(run: Callable[[], object], repeats: int) -> float:
    start = time.process_time()
    for _ in range(repeats):
        run()
    return 1e3 * (time.process_time() - start) / repeats


def main(repeats: int = 30) -> dict[str, float]:
    """Measure and print; return the figures (milliseconds)."""
    cloud = lidar_cloud()
    options = CloudOptions()
    point_cloud_beams(cloud, options)  # warm up

    def project() -> object:
        return point_cloud_beams(cloud, options)

    def copy() -> object:
        return bytearray(cloud.data)

    figures = {
        "cloud_projection_ms": _median_ms(project, repeats),
        "cloud_projection_cpu_ms": _cpu_ms(project, repeats),
        "cloud_memcpy_ms": _median_ms(copy, repeats),
        "cloud_memcpy_cpu_ms": _cpu_ms(copy, repeats),
    }
    points = RINGS * PER_RING
    print(f"point cloud, {points:,} points of {POINT_STEP} bytes ({RINGS} rings):")
    for name, label in [
        ("cloud_projection", "projection to a virtual scan (0.25 deg bins)"),
        ("cloud_memcpy", "memcpy of the cloud buffer (reference)"),
    ]:
        wall, cpu = figures[f"{name}_ms"], figures[f"{name}_cpu_ms"]
        print(f"  {label:<54} {wall:7.2f} ms wall, {cpu:7.2f} ms CPU")
    ratio = figures["cloud_projection_cpu_ms"] / max(figures["cloud_memcpy_cpu_ms"], 1e-9)
    verdict = "within" if figures["cloud_projection_cpu_ms"] <= LIMIT_MS else "OVER"
    print(f"  {'ratio projection / memcpy (CPU)':<54} {ratio:7.1f}")
    print(f"  {verdict} the {LIMIT_MS:g} ms asked for a 100,000-point cloud (CPU time)")
    return figures


if __name__ == "__main__":
    main()
