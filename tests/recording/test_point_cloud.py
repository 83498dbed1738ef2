"""PointCloud2 depth: the virtual scan against a plain per-point reference, and by hand."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from evlog.errors import ConfigError
from evlog.recording import InvalidMessageError
from evlog.recording.point_cloud import (
    FULL_TURN_GAP_DEG,
    CloudOptions,
    is_optical_frame,
    point_cloud_beams,
)
from evlog.ros.typestore import ros1_typestore, ros2_typestore
from tests.recording import recordings as rec

CLOUD = "sensor_msgs/msg/PointCloud2"


def msg(fields: dict[str, Any], *, ros1: bool = False) -> Any:
    return rec.build(ros1_typestore() if ros1 else ros2_typestore(), CLOUD, fields)


def reference_scan(
    points: np.ndarray, options: CloudOptions, *, optical: bool = False
) -> tuple[list[float], list[float], list[float], float, float]:
    """The virtual scan, one point at a time: obviously right, slow.

    ``(angles, ranges, clear_to, angle_min, angle_max)``; ``clear_to``: a bin with no
    point in the band is clear up to its nearest point in range (outside the band),
    ``+inf`` when it has none. The cloud must not be planar (heights spread over more
    than PLANAR_SPREAD_M).
    """
    bins = round(360.0 / options.angle_increment_deg)
    width = 2 * math.pi / bins
    nearest = [math.inf] * bins
    outside = [math.inf] * bins
    occupied = [False] * bins
    seen = [False] * bins
    for x, y, z in points.tolist():
        forward, left, up = (z, -x, -y) if optical else (x, y, z)
        if not all(map(math.isfinite, (forward, left, up))):
            continue
        distance = math.hypot(forward, left)
        index = min(max(int((math.atan2(left, forward) + math.pi) / width), 0), bins - 1)
        occupied[index] = True
        in_band = options.min_height <= up <= options.max_height
        in_range = options.range_min <= distance <= options.range_max
        seen[index] = seen[index] or in_range
        if in_band and in_range:
            nearest[index] = min(nearest[index], distance)
        elif in_range:
            outside[index] = min(outside[index], distance)
    full = [i for i in range(bins) if occupied[i]]
    gaps = [(full[(k + 1) % len(full)] - full[k] - 1) % bins for k in range(len(full))]
    if len(full) == 1:
        gaps = [bins - 1]
    widest = max(range(len(full)), key=lambda k: (gaps[k], -k))
    if gaps[widest] <= math.floor(math.radians(FULL_TURN_GAP_DEG) / width):
        first, count = 0, bins
    else:
        first, count = full[(widest + 1) % len(full)], bins - gaps[widest]
    angles = [-math.pi + (first + k + 0.5) * width for k in range(count)]
    ranges = [nearest[(first + k) % bins] for k in range(count)]
    clear_to = [
        outside[(first + k) % bins] if math.isinf(ranges[k]) else math.inf for k in range(count)
    ]
    start = -math.pi + first * width
    return angles, ranges, clear_to, start, start + count * width


def random_cloud(rng: np.random.Generator, n: int, spread: float) -> np.ndarray:
    bearings = rng.uniform(-spread / 2, spread / 2, n) + rng.uniform(-math.pi, math.pi)
    distance = rng.uniform(0.0, 12.0, n)
    points = np.stack(
        [distance * np.cos(bearings), distance * np.sin(bearings), rng.uniform(-1, 3, n)], axis=1
    )
    points[rng.random((n, 3)) < 0.05] = np.nan
    return points


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(
    ("dtype", "step", "rows"), [("<f4", None, 1), (">f4", 24, 4), ("<f8", None, 2), (">f8", 40, 1)]
)
def test_the_virtual_scan_agrees_with_the_per_point_reference(
    seed: int, dtype: str, step: int | None, rows: int
) -> None:
    rng = np.random.default_rng(seed)
    spread = [math.tau, math.radians(90), math.radians(200)][seed % 3]
    points = random_cloud(rng, 400, spread)
    options = CloudOptions(angle_increment_deg=[0.25, 1.0, 5.0][seed % 3])
    fields = rec.point_cloud(5, "lidar", points, dtype=dtype, point_step=step, rows=rows)
    beams = point_cloud_beams(msg(fields), options)
    stored = points.astype(np.dtype(dtype).newbyteorder("=")).astype(np.float64)
    angles, ranges, clear_to, low, high = reference_scan(stored, options)
    assert beams.angles.tolist() == pytest.approx(angles, abs=1e-12)
    assert beams.ranges.tolist() == pytest.approx(ranges, rel=1e-12, nan_ok=True)
    got = beams.clear_to if beams.clear_to is not None else np.full(len(angles), np.inf)
    assert got.tolist() == pytest.approx(clear_to, rel=1e-12)
    assert (beams.angle_min, beams.angle_max) == pytest.approx((low, high))
    assert np.all(np.diff(beams.angles) > 0)
    assert (beams.range_min, beams.range_max) == (options.range_min, options.range_max)


def test_a_wall_ahead_a_floor_and_a_ceiling_by_hand() -> None:
    """A 360-degree lidar: a wall 2 m ahead, the floor and the ceiling out of the band."""
    bearings = np.radians(np.arange(-180.0, 180.0, 0.5) + 0.125)  # bins' centres
    wall = np.stack([np.full(801, 2.0), np.linspace(-0.5, 0.5, 801), np.full(801, 0.5)], axis=1)
    floor = np.stack([np.cos(bearings), np.sin(bearings), np.full(bearings.size, -0.3)], axis=1)
    ceiling = 0.8 * floor + [0.0, 0.0, 2.7]
    nan = np.full((7, 3), np.nan)
    cloud = np.concatenate([wall, floor, ceiling, nan])
    beams = point_cloud_beams(msg(rec.point_cloud(9, "velodyne", cloud)), CloudOptions())
    assert beams.angles.size == 1440  # a full turn of 0.25 degrees
    assert (beams.angle_min, beams.angle_max) == pytest.approx((-math.pi, math.pi))
    ahead = np.abs(beams.angles) < math.atan2(0.45, 2.0)
    expected = np.hypot(2.0, 2.0 * np.tan(beams.angles[ahead]))
    assert beams.ranges[ahead] == pytest.approx(expected, rel=2e-3)
    # elsewhere only floor and ceiling: out of the band, so no return, clear only to
    # the nearest of them (the ceiling's points, 0.8 m out), unknown beyond; the bins
    # between their bearings (0.5 degrees apart) hold no point: no return, clear
    beside = np.abs(beams.angles) > math.atan2(0.55, 2.0)
    assert np.isposinf(beams.ranges[beside]).all()
    assert beams.clear_to is not None
    clear = beams.clear_to[beside]
    ceiling_seen = np.abs(clear - 0.8) < 1e-6
    assert ceiling_seen.sum() > 0.49 * beside.sum()  # every other bin
    assert np.isposinf(clear[~ceiling_seen]).all()
    assert np.isposinf(beams.clear_to[ahead]).all()
    assert beams.stamp_ns == 9
    assert beams.frame_id == "velodyne"
    assert not beams.optical


def test_a_camera_cloud_keeps_its_own_span_in_the_optical_frame() -> None:
    """An RGB-D cloud: z forward, x right, y down; 60 degrees of view."""
    u = np.linspace(-math.tan(math.radians(30)), math.tan(math.radians(30)), 121)
    depth = 3.0
    rows = [
        np.stack([u * depth, np.full(u.size, y), np.full(u.size, depth)], axis=1)
        for y in (-0.5, 0.0, 0.5)
    ]
    cloud = np.concatenate(rows)  # heights 0.5, 0 and -0.5 in the optical frame
    options = CloudOptions(min_height=0.1, max_height=1.8, angle_increment_deg=1.0)
    frame = "camera_depth_optical_frame"
    beams = point_cloud_beams(msg(rec.point_cloud(3, frame, cloud, rows=3)), options)
    assert is_optical_frame(frame)
    assert beams.optical
    assert beams.angle_max - beams.angle_min == pytest.approx(
        math.radians(60), abs=math.radians(1.01)
    )
    assert beams.angles.size == round(math.degrees(beams.angle_max - beams.angle_min))
    # x right is bearing to the right (negative), only the row above the camera is kept
    expected = depth / np.cos(beams.angles)
    assert beams.ranges == pytest.approx(expected, rel=0.02)


def test_padding_rows_and_other_fields_are_skipped() -> None:
    cloud = np.array([[1.0, 0.0, 0.5], [0.0, 2.0, 0.6], [-3.0, 0.0, 0.7], [0.0, -4.0, 0.8]])
    padded = rec.point_cloud(
        0, "lidar", cloud, point_step=48, offsets=(20, 8, 36), rows=2, row_padding=13
    )
    beams = point_cloud_beams(msg(padded, ros1=True), CloudOptions(angle_increment_deg=10.0))
    hits = beams.ranges[np.isfinite(beams.ranges)]
    assert sorted(hits.tolist()) == pytest.approx([1.0, 2.0, 3.0, 4.0])
    assert beams.angles[np.isfinite(beams.ranges)] == pytest.approx(
        np.radians([-85.0, 5.0, 95.0, 175.0])
    )


def test_points_nearer_than_range_min_or_beyond_range_max_are_dropped() -> None:
    cloud = np.array([[0.05, 0.0, 0.5], [3.0, 0.0, 0.5], [0.0, 50.0, 0.5], [0.0, 2.0, 0.5]])
    beams = point_cloud_beams(msg(rec.point_cloud(0, "lidar", cloud)), CloudOptions())
    finite = np.isfinite(beams.ranges)
    assert beams.ranges[finite].tolist() == pytest.approx([3.0, 2.0])


def base_cloud() -> dict[str, Any]:
    return rec.point_cloud(0, "lidar", np.array([[1.0, 0.0, 0.5], [2.0, 1.0, 0.5]]))


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ({"point_step": 0}, "zero point_step"),
        ({"width": 0}, "empty cloud"),
        ({"data": np.zeros(20, np.uint8)}, "data shorter than width x height x point_step"),
        ({"width": 3}, "data shorter than width x height x point_step"),
        ({"height": 2, "width": 1, "row_step": 4}, "row_step shorter than a row"),
        (
            {"fields": [{"name": "x", "offset": 0, "datatype": 7, "count": 1}]},
            "missing x/y/z field",
        ),
        ({"fields": []}, "missing x/y/z field"),
        (
            {
                "fields": [
                    {"name": n, "offset": 4 * i, "datatype": 5, "count": 1}
                    for i, n in enumerate("xyz")
                ]
            },
            "x/y/z not FLOAT32 or FLOAT64",
        ),
        (
            {"fields": [{"name": n, "offset": 16, "datatype": 8, "count": 1} for n in "xyz"]},
            "field beyond point_step",
        ),
    ],
)
def test_unreadable_clouds_say_why(change: dict[str, Any], reason: str) -> None:
    fields = {**base_cloud(), **change}
    with pytest.raises(InvalidMessageError) as caught:
        point_cloud_beams(msg(fields), CloudOptions())
    assert caught.value.reason == reason


def test_a_cloud_of_nan_points_only() -> None:
    fields = rec.point_cloud(0, "lidar", np.full((5, 3), np.nan))
    with pytest.raises(InvalidMessageError, match="no finite point"):
        point_cloud_beams(msg(fields), CloudOptions())


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"min_height": 2.0}, r"inputs\.cloud\.max_height must be above inputs\.cloud\.min_height"),
        ({"max_height": math.nan}, r"inputs\.cloud\.max_height must be finite metres, got nan"),
        ({"angle_increment_deg": 0.0}, r"inputs\.cloud\.angle_increment must be in \(0, 10\]"),
        ({"angle_increment_deg": 11.0}, r"inputs\.cloud\.angle_increment must be in \(0, 10\]"),
        ({"range_min": -1.0}, r"inputs\.cloud\.range_min must be a finite number >= 0"),
        ({"range_max": 0.05}, r"inputs\.cloud\.range_max must be finite metres above"),
    ],
)
def test_cloud_options_are_checked(values: dict[str, float], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        CloudOptions(**values)
