"""Consistency checks over the message stream: stamp order, duplicates, gaps, jumps.

Each is counted, none stops a run: docs/robustness.md#bad-messages.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from evlog.measurements import Pose2D
from evlog.recording.options import POSE_JUMP_SLACK_M, RecordingOptions

__all__ = ["FrameMotion", "MotionChecks", "StampChecks"]

_RECENT = 64
"""Stamps remembered per topic to recognise duplicates."""


@dataclass(frozen=True, slots=True)
class FrameMotion:
    """How a frame follows the previous one."""

    time_gap: bool = False
    pose_jump: bool = False


class StampChecks:
    """Stamp order and duplicates per topic: the synchronizer's checks.

    The state kept is a few stamps per topic.
    """

    def __init__(self) -> None:
        self._last: dict[str, int] = {}
        self._recent: dict[str, deque[int]] = {}

    def stamp(self, topic: str, stamp_ns: int) -> list[str]:
        """Check a header stamp of ``topic``; the reasons it is odd (empty: none).

        ``duplicate stamp`` means the message should be skipped.
        """
        reasons = []
        recent = self._recent.setdefault(topic, deque(maxlen=_RECENT))
        if stamp_ns in recent:
            reasons.append("duplicate stamp")
        elif stamp_ns < self._last.get(topic, stamp_ns):
            reasons.append("stamp went backwards")
        recent.append(stamp_ns)
        self._last[topic] = stamp_ns
        return reasons


class MotionChecks:
    """Time gaps and pose jumps between consecutive frames: the placer's checks."""

    def __init__(self, options: RecordingOptions) -> None:
        self.max_gap_ns = options.max_gap_s * 1e9
        self.max_speed = options.max_speed_mps
        self._previous: tuple[int, Pose2D] | None = None

    def motion(self, stamp_ns: int, pose: Pose2D) -> FrameMotion:
        """Check a frame against the previous one (frames come in stamp order)."""
        previous, self._previous = self._previous, (stamp_ns, pose)
        if previous is None:
            return FrameMotion()
        dt_ns = stamp_ns - previous[0]
        if dt_ns > self.max_gap_ns:
            return FrameMotion(time_gap=True)
        distance = math.hypot(pose.x - previous[1].x, pose.y - previous[1].y)
        allowed = self.max_speed * dt_ns * 1e-9 + POSE_JUMP_SLACK_M
        return FrameMotion(pose_jump=distance > allowed)
