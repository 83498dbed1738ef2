"""PointCloud2 depth and people_msgs humans through roles, frames and ``evlog info``.

The small drive of :mod:`tests.recording.damage`, with its scans turned into point
clouds (each beam's hit at three heights, one of them in the band) and its
detections into ``people_msgs`` messages, written with the real libraries in every
format evlog reads.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.measurements import Frame, FrameIssues
from evlog.recording import (
    ReadingStats,
    RecordingOptions,
    detect_roles,
    frames,
    open_recording,
)
from evlog.recording import people as ppl
from evlog.recording.point_cloud import CloudOptions
from evlog.ros.typestore import ros1_typestore, ros2_typestore
from tests.recording import recordings as rec
from tests.recording.damage import drive
from tests.recording.recordings import FORMATS, Spec, write

CLOUD = "sensor_msgs/msg/PointCloud2"
PEOPLE = "people_msgs/msg/People"
MEASUREMENTS = "people_msgs/msg/PositionMeasurementArray"


def scan_points(fields: dict[str, Any]) -> np.ndarray:
    """A scan's hits as ``(3n, 3)`` points: on the floor, at 0.5 m and above the band."""
    ranges = np.asarray(fields["ranges"], dtype=np.float64)
    angles = fields["angle_min"] + fields["angle_increment"] * np.arange(ranges.size)
    planar = np.stack([ranges * np.cos(angles), ranges * np.sin(angles)], axis=1)
    layers = [np.column_stack([planar, np.full(ranges.size, z)]) for z in (-0.2, 0.5, 2.5)]
    return np.concatenate(layers)


def cloud_drive(frames: int = 6, humans: str = PEOPLE) -> list[Spec]:
    """The drive with ``/points`` clouds for its scans and people_msgs for ``/people``."""
    out = []
    for spec in drive(frames=frames):
        stamp = rec_stamp(spec.fields)
        if spec.topic == "/scan":
            points = scan_points(spec.fields)
            out.append(
                Spec("/points", CLOUD, spec.log_time_ns, rec.point_cloud(stamp, "laser", points))
            )
        elif spec.topic == "/people":
            make = rec.people if humans == PEOPLE else rec.position_measurements
            out.append(
                Spec("/people", humans, spec.log_time_ns, make(stamp, "laser", [(1.0, 0.2)]))
            )
        else:
            out.append(spec)
    return out


def rec_stamp(fields: dict[str, Any]) -> int:
    header = fields.get("header")
    if header is None:
        return 0
    return int(header["stamp"]["sec"]) * rec.SEC + int(header["stamp"]["nanosec"])


def read(
    tmp_path: Path, specs: list[Spec], fmt: str = "mcap", options: RecordingOptions | None = None
) -> tuple[list[Frame], ReadingStats]:
    name = f"rec{len(list(tmp_path.iterdir()))}"
    with open_recording(write(tmp_path, fmt, specs, name=name)) as recording:
        stream = frames(recording, options)
        return list(stream), stream.stats


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("humans", [PEOPLE, MEASUREMENTS])
def test_clouds_and_people_make_the_frames_scans_and_detections_make(
    tmp_path: Path, fmt: str, humans: str
) -> None:
    clouds, clouds_stats = read(tmp_path, cloud_drive(6, humans), fmt)
    scans, _ = read(tmp_path, drive(frames=6), fmt)
    assert clouds_stats.problems == 0
    assert clouds_stats.roles is not None
    assert (clouds_stats.roles.depth, clouds_stats.roles.humans) == ("/points", "/people")
    assert [f.stamp_ns for f in clouds] == [f.stamp_ns for f in scans]
    for cloud, scan in zip(clouds, scans, strict=True):
        assert cloud.depth.pose == scan.depth.pose
        assert cloud.humans.positions == pytest.approx(scan.humans.positions)
        # every beam's hit lands in the bin of its bearing, at its range
        hits = np.isfinite(cloud.depth.ranges)
        for angle, distance in zip(scan.depth.angles, scan.depth.ranges, strict=True):
            near = np.abs(cloud.depth.angles - angle) <= math.radians(0.25)
            found = cloud.depth.ranges[near & hits].tolist()
            assert found == pytest.approx([distance], rel=1e-5)
        assert hits.sum() == scan.depth.ranges.size


def changed(specs: list[Spec], index: int, **fields: Any) -> list[Spec]:
    out = copy.deepcopy(specs)
    at = [i for i, spec in enumerate(out) if spec.topic == "/points"][index]
    out[at] = out[at]._replace(fields={**out[at].fields, **fields})
    return out


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({"point_step": 0}, "zero point_step"),
        ({"data": np.zeros(64, np.uint8)}, "data shorter than width x height x point_step"),
        (
            {"fields": [{"name": "x", "offset": 4, "datatype": 7, "count": 1}]},
            "missing x/y/z field",
        ),
    ],
)
@pytest.mark.parametrize("fmt", ["mcap", "ros1"])
def test_unusable_clouds_are_skipped_with_their_reason(
    tmp_path: Path, fields: dict[str, Any], reason: str, fmt: str
) -> None:
    found, stats = read(tmp_path, changed(cloud_drive(6), 3, **fields), fmt)
    assert len(found) == 5
    assert stats.invalid == {("/points", reason): 1}
    assert stats.skipped == {f"unusable depth message ({reason})": 1}
    assert found[3].issues == FrameIssues(skipped_before=1)


def test_people_with_nan_positions_are_counted(tmp_path: Path) -> None:
    specs = cloud_drive(4)
    at = [i for i, spec in enumerate(specs) if spec.topic == "/people"][1]
    stamp = rec_stamp(specs[at].fields)
    specs[at] = specs[at]._replace(fields=rec.people(stamp, "laser", [(math.nan, 1.0), (1.0, 0.5)]))
    found, stats = read(tmp_path, specs)
    assert stats.invalid == {("/people", "non-finite detection position"): 1}
    assert found[1].humans.positions.shape == (1, 2)
    assert found[1].issues == FrameIssues(detections_dropped=1)


def test_the_cloud_options_shape_the_scan(tmp_path: Path) -> None:
    wide = RecordingOptions(cloud=CloudOptions(angle_increment_deg=2.0))
    found, _ = read(tmp_path, cloud_drive(3), options=wide)
    # the drive's beams go from -90 to +90 degrees, both ends included: 91 bins of 2
    assert {f.depth.angles.size for f in found} == {91}
    assert [f.depth.angle_min for f in found] == pytest.approx([-math.pi / 2] * 3)
    low = RecordingOptions(cloud=CloudOptions(min_height=-0.5, max_height=0.0))
    floor, _ = read(tmp_path, cloud_drive(3), options=low)
    assert all(np.isfinite(f.depth.ranges).sum() > 0 for f in floor)  # the floor layer


def test_roles_and_info_name_the_new_types(tmp_path: Path) -> None:
    specs = cloud_drive(3, MEASUREMENTS)
    path = write(tmp_path, "ros2-db3", specs)
    with open_recording(path) as recording:
        roles = detect_roles(recording, RecordingOptions())
    assert roles.chosen["depth"] == f"/points (the only {CLOUD} topic for depth)"
    assert roles.chosen["humans"] == f"/people (the only {MEASUREMENTS} topic for humans)"
    result = CliRunner().invoke(cli, ["info", str(path)])
    assert result.exit_code == 0, result.output
    assert CLOUD in result.output
    assert MEASUREMENTS in result.output
    assert "/points (the only" in result.output


def test_position_measurements_take_their_own_frame_when_the_array_names_none() -> None:
    fields = rec.position_measurements(7, "odom", [(1.0, 2.0), (math.inf, 0.0)])
    fields["header"]["frame_id"] = ""
    msg = rec.build(ros1_typestore(), MEASUREMENTS, fields)
    found = ppl.position_measurements(msg)
    assert (found.frame_id, found.stamp_ns, found.dropped) == ("odom", 7, 1)
    assert found.points.tolist() == [[1.0, 2.0, 0.0]]
    people = ppl.people(rec.build(ros2_typestore(), PEOPLE, rec.people(9, "base_link", [])))
    assert (people.frame_id, people.stamp_ns, people.points.shape) == ("base_link", 9, (0, 3))
