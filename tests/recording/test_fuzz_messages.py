"""Fuzzing the adapters and the frame assembler with random, well-typed messages.

Every message is built, serialized and decoded with the real typestores (so it has
exactly the shape a reader gives), then handed to its adapter; whole random
recordings are written with the real libraries and read into frames. Either the
result is usable or the error is evlog's own (an :class:`EvlogError`): anything
else is a crash to fix where it happens.
"""

from __future__ import annotations

import contextlib
import math
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from evlog.errors import EvlogError
from evlog.measurements import Frame
from evlog.recording import ReadingStats, frames, open_recording
from evlog.recording import detections as det
from evlog.recording import people as ppl
from evlog.recording import sound as snd
from evlog.recording.depth import PinholeCamera, depth_image_beams, laser_scan_beams
from evlog.recording.point_cloud import CloudOptions, point_cloud_beams
from evlog.recording.poses import add_pose, add_tf
from evlog.recording.transforms import PoseAvailability, Transform, TransformBuffer
from evlog.ros import occupancy_grid_map, ros1_typestore, ros2_typestore
from tests.fuzzing import budget
from tests.recording.recordings import Spec, build, write
from tests.recording.strategies import MESSAGE_TYPES, camera_infos, messages, recordings

pytestmark = [pytest.mark.fuzz, pytest.mark.filterwarnings("error::RuntimeWarning")]
"""numpy's warnings on NaN and inf would reach users' stderr: adapters silence the
ones they expect (the values are counted), so any other is a failure."""


def decoded(typename: str, fields: dict[str, Any], *, ros1: bool) -> Any:
    """The message as a reader would give it: built, serialized, decoded."""
    typestore = ros1_typestore() if ros1 else ros2_typestore()
    message = build(typestore, typename, fields)
    if ros1:
        return typestore.deserialize_ros1(typestore.serialize_ros1(message, typename), typename)
    return typestore.deserialize_cdr(typestore.serialize_cdr(message, typename), typename)


def _scan(msg: Any) -> object:
    beams = laser_scan_beams(msg)
    assert beams.angles.shape == beams.ranges.shape
    assert np.all(np.isfinite(beams.angles))
    assert np.all(np.diff(beams.angles) >= 0)
    return beams


def _detections(msg: Any) -> object:
    found = det.detections_3d(msg, ("person",))
    assert np.all(np.isfinite(found.points))
    return found


def _cloud(msg: Any) -> object:
    beams = point_cloud_beams(msg, CloudOptions())
    assert beams.angles.shape == beams.ranges.shape
    assert np.all(np.isfinite(beams.angles))
    assert np.all(np.diff(beams.angles) > 0)
    assert np.all(beams.ranges >= 0.1)  # no NaN: a kept point or no return (+inf)
    assert beams.angle_min < beams.angle_max
    return beams


def _people(found: det.SpatialDetections) -> object:
    assert found.points.shape[1] == 3
    assert np.all(np.isfinite(found.points))
    return found


def _tf(msg: Any) -> object:
    buffer = TransformBuffer()
    add_tf(buffer, msg, static=False)
    for frame in buffer.frames():
        assert isinstance(buffer.lookup("map", frame, 1), PoseAvailability | Transform)
    return buffer


def _pose(msg: Any, typename: str) -> object:
    buffer = TransformBuffer()
    add_pose(buffer, msg, typename, "base_link")
    return buffer


ADAPTERS: dict[str, Any] = {
    "LaserScan": lambda msg, camera, typename: _scan(msg),
    "Image": lambda msg, camera, typename: depth_image_beams(
        msg, PinholeCamera.from_msg(camera), 5, 0.1, 10.0
    ),
    "CameraInfo": lambda msg, camera, typename: PinholeCamera.from_msg(msg),
    "Detection3DArray": lambda msg, camera, typename: _detections(msg),
    "Detection2DArray": lambda msg, camera, typename: det.detections_2d(msg),
    "OdasSslArrayStamped": lambda msg, camera, typename: _sound(snd.odas_ssl_sources(msg)),
    "OdasSstArrayStamped": lambda msg, camera, typename: _sound(snd.odas_sst_sources(msg)),
    "HarkSource": lambda msg, camera, typename: _sound(snd.hark_sources(msg, 30.0)),
    "TFMessage": lambda msg, camera, typename: _tf(msg),
    "Odometry": lambda msg, camera, typename: _pose(msg, typename),
    "PoseStamped": lambda msg, camera, typename: _pose(msg, typename),
    "OccupancyGrid": lambda msg, camera, typename: occupancy_grid_map(msg, "fuzz"),
    "PointCloud2": lambda msg, camera, typename: _cloud(msg),
    "People": lambda msg, camera, typename: _people(ppl.people(msg)),
    "PositionMeasurementArray": lambda msg, camera, typename: _people(
        ppl.position_measurements(msg)
    ),
}
"""Message type's short name -> its adapter, run on a message and a camera info."""


def _sound(reading: snd.SoundReading) -> snd.SoundReading:
    assert np.all(np.isfinite(reading.bearings))
    assert np.all((reading.energies >= 0) & (reading.energies <= 1))
    assert reading.bearings.shape == reading.energies.shape
    return reading


@budget(quick=100)
@given(message=messages(), camera=camera_infos(), ros1=st.booleans())
def test_adapters_make_readings_or_raise_evlogs_errors(
    message: tuple[str, dict[str, Any]], camera: dict[str, Any], ros1: bool
) -> None:
    typename, fields = message
    msg = decoded(typename, fields, ros1=ros1)
    info = decoded("sensor_msgs/msg/CameraInfo", camera, ros1=ros1)
    with contextlib.suppress(EvlogError):
        ADAPTERS[typename.rsplit("/", 1)[1]](msg, info, typename)


def test_every_type_evlog_reads_has_a_strategy() -> None:
    from evlog.recording.roles import ROLE_TYPES  # noqa: PLC0415

    read = {t for types in ROLE_TYPES.values() for t in types if "/msg/" in t}
    read -= {"tf/msg/tfMessage", "odas_ros/msg/OdasSslArrayStamped"}  # ROS 1 aliases
    read -= {"odas_ros/msg/OdasSstArrayStamped"}
    assert read <= set(MESSAGE_TYPES)


def read_frames(specs: list[Spec], fmt: str) -> tuple[list[Frame], ReadingStats]:
    with tempfile.TemporaryDirectory() as folder:
        path = write(Path(folder), fmt, specs)
        with open_recording(path) as recording:
            stream = frames(recording)
            return list(stream), stream.stats


def test_random_recordings_give_frames_or_evlogs_errors() -> None:
    outcomes: Counter[str] = Counter()

    @budget(quick=15)
    @given(specs=recordings(), fmt=st.sampled_from(["mcap", "ros1"]))
    def random_recording(specs: list[Spec], fmt: str) -> None:
        try:
            found, stats = read_frames(specs, fmt)
        except EvlogError:
            outcomes["evlog's error"] += 1
            return
        outcomes["frames" if found else "no frame"] += 1
        assert [f.index for f in found] == list(range(len(found)))
        assert [f.stamp_ns for f in found] == sorted(f.stamp_ns for f in found)
        assert stats.frames == len(found)
        for frame in found:
            pose = frame.depth.pose
            assert all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw))
            assert np.all(np.isfinite(frame.depth.angles))
            assert np.all(np.isfinite(frame.humans.positions))
            if frame.sound is not None:
                assert np.all(np.isfinite(frame.sound.bearings))

    random_recording()
    # the examples reach the reader's success path, and also recordings with no usable
    # frame; the reader counts a damaged message as a problem rather than raising, so
    # evlog's error is rare here (none in the first 60 fixed examples) and not required
    assert outcomes["frames"] > 0, outcomes
    assert outcomes["no frame"] > 0, outcomes
