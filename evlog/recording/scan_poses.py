"""A pose source for recordings without one: the depth sensor's motion from its scans.

docs/recordings.md#a-moving-sensor-with-no-pose.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final, TypeVar

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import Pose2D
from evlog.odometry import stillness as rule
from evlog.recording._common import InvalidMessageError
from evlog.recording.depth import BeamReading, laser_scan_beams
from evlog.recording.point_cloud import point_cloud_beams

if TYPE_CHECKING:
    from collections.abc import Iterator

    from evlog.recording.options import RecordingOptions
    from evlog.recording.reader import Recording

__all__ = [
    "SCAN_MATCH",
    "ScanTrajectory",
    "SensorMotion",
    "forget",
    "matchable",
    "scan_trajectory",
    "sensor_motion",
]

_log = logging.getLogger(__name__)

SCAN_MATCH: Final = "scan_match"
"""``inputs.pose: scan_match`` names the pose source; the world frame's name too."""
_REORDER: Final = 64
"""Scans held to put the log's order into header-stamp order."""
_CACHED: Final = 4
"""Recordings whose motion and trajectory are kept (one run asks several times)."""


def matchable(typename: str) -> bool:
    """Whether depth messages of ``typename`` can be scan-matched (planar scans)."""
    return typename.endswith(("/LaserScan", "/PointCloud2"))


def _beams(recording: Recording, topic: str, options: RecordingOptions) -> Iterator[BeamReading]:
    """The depth topic's scans in header-stamp order (within a window); bad ones skipped."""
    cloud = recording.topics[topic].typename.endswith("/PointCloud2")
    held: list[tuple[int, int, BeamReading]] = []
    order = itertools.count()
    for recorded in recording.messages([topic], undecodable=Counter()):
        try:
            beams = (
                point_cloud_beams(recorded.message, options.cloud)
                if cloud
                else laser_scan_beams(recorded.message)
            )
        except InvalidMessageError:
            continue  # the frame assembler counts it
        heapq.heappush(held, (beams.stamp_ns, next(order), beams))
        if len(held) > _REORDER:
            yield heapq.heappop(held)[2]
    while held:
        yield heapq.heappop(held)[2]


def _key(recording: Recording, topic: str, options: RecordingOptions) -> tuple[object, ...]:
    path = recording.path
    try:
        stat = path.stat()
        stamp: tuple[int, int] = (stat.st_mtime_ns, stat.st_size)
    except OSError:
        stamp = (0, 0)
    return (str(path.resolve()), *stamp, topic, options.cloud)


_T = TypeVar("_T")

_motions: dict[tuple[object, ...], SensorMotion] = {}
_trajectories: dict[tuple[object, ...], ScanTrajectory] = {}


def forget() -> None:
    """Forget every recording's motion and trajectory (for benchmarks: measure afresh)."""
    _motions.clear()
    _trajectories.clear()


def _remember(cache: dict[tuple[object, ...], _T], key: tuple[object, ...], value: _T) -> _T:
    cache[key] = value
    while len(cache) > _CACHED:
        del cache[next(iter(cache))]
    return value


@dataclass(frozen=True, slots=True)
class SensorMotion:
    """Whether the depth sensor's scans agree with a fixed sensor, with the figures."""

    moves: bool
    compared: int
    """Comparisons of two scans made (each second's scan, 1, 10 and 30 s back)."""
    disagreed: int
    """Comparisons in which fewer than 40 % of the beams agreed."""
    lowest: float
    """The lowest share of agreeing beams (``inf``: no comparison)."""

    def line(self) -> str:
        """Why the sensor is taken as fixed or moving, with the measured figure."""
        share = f"{rule.AGREEING:.0%}"
        if self.moves:
            return (
                f"{self.disagreed} comparisons of scans 1, 10 or 30 s apart agree on fewer "
                f"than {share} of their beams (lowest {self.lowest:.0%})"
            )
        if self.compared == 0:
            return f"no two scans a second apart share {rule.MIN_BEAMS} returning beams to compare"
        return (
            f"its scans agree with a fixed sensor: in each of {self.compared} comparisons of "
            f"scans 1, 10 or 30 s apart, at least {self.lowest:.0%} of the beams agree within "
            f"{rule.TOLERANCE_M * 100:g} cm + {rule.TOLERANCE_SHARE:.0%} (people move a few "
            f"beams; a moving sensor, most)"
        )


def sensor_motion(recording: Recording, topic: str, options: RecordingOptions) -> SensorMotion:
    """Whether the scans of ``topic`` agree with a fixed sensor (read until they do not)."""
    key = _key(recording, topic, options)
    if key in _motions:
        return _motions[key]
    test = rule.StillnessTest()
    for beams in _beams(recording, topic, options):
        disagreed = test.disagreed
        test.feed(beams.stamp_ns, beams.ranges, beams.range_min, beams.range_max)
        if test.disagreed > disagreed:
            _log.debug(
                "%s: the scan at %.3f s disagrees with a fixed sensor (%d comparisons so far; "
                "%d make it move)",
                topic, beams.stamp_ns * 1e-9, test.disagreed, rule.DISAGREEING,
            )  # fmt: skip
        if test.moves:
            break
    found = SensorMotion(test.moves, test.compared, test.disagreed, test.lowest)
    _log.debug("%s: %s", topic, ("moves: " if found.moves else "fixed: ") + found.line())
    return _remember(_motions, key, found)


@dataclass(frozen=True, slots=True)
class ScanTrajectory:
    """The depth sensor's estimated poses in the frame of its first scan."""

    stamps: NDArray[np.int64]
    """``(n,)`` the scans' header stamps, increasing."""
    poses: NDArray[np.float64]
    """``(n, 3)`` the sensor's ``(x, y, yaw)`` at each stamp (yaw unwrapped)."""
    held: NDArray[np.bool_]
    """``(n,)`` whether the scan's match held (else: the motion model's guess)."""
    seconds: float
    """Wall time spent matching (for the benchmark)."""
    cpu_seconds: float
    """CPU time of the matching thread spent matching (for the benchmark)."""

    def at(self, stamp_ns: int) -> Pose2D | None:
        """The pose at ``stamp_ns``, interpolated between scans; None outside them."""
        if self.stamps.size == 0 or not self.stamps[0] <= stamp_ns <= self.stamps[-1]:
            return None
        i = int(np.searchsorted(self.stamps, stamp_ns))
        if self.stamps[i] == stamp_ns:
            x, y, yaw = self.poses[i]
        else:
            a, b = self.stamps[i - 1], self.stamps[i]
            f = (stamp_ns - a) / (b - a)
            x, y, yaw = self.poses[i - 1] + f * (self.poses[i] - self.poses[i - 1])
        return Pose2D(float(x), float(y), math.remainder(float(yaw), math.tau))

    def line(self) -> str:
        """What the trajectory is, for the run's report and metadata."""
        failed = int((~self.held).sum())
        return (
            f"estimated by scan matching (point-to-line ICP against a local map of "
            f"keyframes): {self.stamps.size} scans, {failed} not matched (placed by the "
            f"motion model)"
        )


def scan_trajectory(recording: Recording, topic: str, options: RecordingOptions) -> ScanTrajectory:
    """The poses of the scans of ``topic``, matched in stamp order (once per recording)."""
    key = _key(recording, topic, options)
    if key in _trajectories:
        return _trajectories[key]
    from evlog.odometry.scan_matching import ScanMatcher  # noqa: PLC0415 (matching only)

    matcher = ScanMatcher()
    stamps: list[int] = []
    poses: list[tuple[float, float, float]] = []
    held: list[bool] = []
    spent = spent_cpu = 0.0
    for beams in _beams(recording, topic, options):
        if stamps and beams.stamp_ns <= stamps[-1]:
            continue  # a repeated stamp: the first scan's pose stands
        started, started_cpu = time.perf_counter(), time.thread_time()
        result = matcher.match(
            beams.stamp_ns, beams.angles, beams.ranges, beams.range_min, beams.range_max
        )
        spent += time.perf_counter() - started
        spent_cpu += time.thread_time() - started_cpu
        if not result.held:
            _log.debug(
                "%s: the scan at %.3f s does not match (%.0f %% of its points paired): "
                "placed by the motion model",
                topic, beams.stamp_ns * 1e-9, 100 * result.matched,
            )  # fmt: skip
        last = poses[-1][2] if poses else 0.0
        yaw = last + math.remainder(result.pose.yaw - last, math.tau)
        stamps.append(beams.stamp_ns)
        poses.append((result.pose.x, result.pose.y, yaw))
        held.append(result.held)
    _log.debug(
        "%s: %d scans matched in %.2f s CPU, %d keyframes; the last pose x %.2f m, y %.2f m, "
        "yaw %.1f deg",
        topic, len(stamps), spent_cpu, matcher.keyframes_made, matcher.pose.x, matcher.pose.y,
        math.degrees(matcher.pose.yaw),
    )  # fmt: skip
    found = ScanTrajectory(
        np.asarray(stamps, dtype=np.int64),
        np.asarray(poses, dtype=np.float64).reshape(-1, 3),
        np.asarray(held, dtype=np.bool_),
        spent,
        spent_cpu,
    )
    return _remember(_trajectories, key, found)
