"""The composer: synchronized frames from a recording, streamed with a bounded reorder window.

How its parts fit: docs/architecture.md, "The recording layer".
"""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import replace
from typing import TYPE_CHECKING

from evlog.measurements import Frame
from evlog.recording._common import InvalidMessageError
from evlog.recording.clocks import Clocks
from evlog.recording.dropouts import log_dropouts
from evlog.recording.options import RecordingOptions
from evlog.recording.placer import Placer
from evlog.recording.point_cloud import log_clouds
from evlog.recording.poses import frame_name
from evlog.recording.reading_stats import ReadingStats
from evlog.recording.roles import POINT_CLOUD, assign_roles
from evlog.recording.scan_poses import scan_trajectory
from evlog.recording.synchronizer import Synchronizer, at_stamp

if TYPE_CHECKING:
    from collections.abc import Iterator, Mapping

    from evlog.recording.pairing import Pairing
    from evlog.recording.reader import Recording
    from evlog.recording.roles import RoleAssignment
    from evlog.recording.scan_poses import ScanTrajectory
    from evlog.ros.message_types import RosMessage

__all__ = ["FrameAssembler", "FrameStream", "ReadingStats", "frames"]

_log = logging.getLogger(__name__)


class FrameAssembler:
    """The composer: messages in, in log order; frames out, in stamp order.

    ``types``: topic -> type name; ``map_frame``: the frame of the map topic;
    ``trajectory``: the depth sensor's poses from its scans (``roles.scan_match``).
    """

    def __init__(
        self,
        options: RecordingOptions,
        roles: RoleAssignment,
        types: Mapping[str, str],
        stats: ReadingStats,
        map_frame: str | None,
        trajectory: ScanTrajectory | None = None,
    ) -> None:
        self.roles = roles
        self.stats = stats
        clocks = Clocks(options, roles.depth)
        self.placer = Placer(options, roles, stats, map_frame, clocks, trajectory)
        self.placer.cloud_depth = roles.depth is not None and types.get(roles.depth) == POINT_CLOUD
        self.synchronizer = Synchronizer(
            options,
            roles,
            types,
            stats,
            clocks,
            pose_ready=self.placer.pose_ready,
            forget=self.placer.forget,
        )
        self._placed = set(self.placer.topics())
        self._paired = set(self.synchronizer.topics())
        self.index = 0
        """The number of the next frame."""

    def topics(self) -> list[str]:
        """The topics to read, in role order."""
        wanted = [*self.synchronizer.topics(), *self.placer.topics()]
        return list(dict.fromkeys(wanted))

    def waiting(self) -> int:
        """Depth messages waiting to become frames."""
        return self.synchronizer.waiting()

    def held(self) -> int:
        """Messages and pose samples held (depth, detections, sound, TF): for memory checks."""
        return self.synchronizer.held() + self.placer.buffer.sample_count()

    def feed(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> Iterator[Frame]:
        """Take one message; the frames it makes ready."""
        self.stats.messages[topic] += 1
        for part, topics in ((self.placer, self._placed), (self.synchronizer, self._paired)):
            if topic in topics:
                try:
                    part.add(topic, typename, log_time, msg)
                except InvalidMessageError as err:
                    self.stats.bad(topic, err.reason)
        yield from self._frames(self.synchronizer.ready(log_time))

    def finish(self) -> Iterator[Frame]:
        """The frames still waiting at the end of the recording."""
        yield from self._frames(self.synchronizer.finish())

    def _frames(self, pairings: Iterator[Pairing]) -> Iterator[Frame]:
        for pairing in pairings:
            frame = self._frame(pairing)
            if frame is not None:
                yield frame

    def _frame(self, pairing: Pairing) -> Frame | None:
        """The frame of ``pairing``; None (counted) when its readings cannot be placed."""
        placed = self.placer.place(pairing)
        if _log.isEnabledFor(logging.DEBUG):
            self._log_pairing(pairing, made=placed is not None)
        if placed is None:
            return None
        issues = replace(placed.issues, skipped_before=self.stats.frame_made())
        frame = Frame(
            self.index, pairing.stamp_ns, placed.depth, placed.humans, placed.sound, issues
        )
        self.index += 1
        return frame

    def _log_pairing(self, pairing: Pairing, *, made: bool) -> None:
        """A debug line: the frame's stamp, and the stamps that joined it (or why none)."""
        roles, at = self.roles, pairing.stamp_ns
        tolerance = self.synchronizer.tolerance
        humans = None if pairing.humans is None else pairing.humans.stamp_ns
        sound = None if pairing.sound is None else pairing.sound.stamp_ns
        _log.debug(
            "%s at %s: %s; humans %s; sound %s%s",
            f"frame {self.index}" if made else "no frame",
            at_stamp(at), pairing.depth_topic,
            _joined(humans, at, roles.humans, tolerance),
            _joined(sound, at, roles.sound, tolerance),
            " (at the end of the recording)" if pairing.final else "",
        )  # fmt: skip


def _joined(near_ns: int | None, stamp_ns: int, topic: str | None, tolerance: int) -> str:
    """``/people at 1.2 s (-3.0 ms)`` (the stamp that joined), or why none did: a debug line."""
    if topic is None:
        return "no topic"
    if near_ns is None:
        return f"{topic}: none within {tolerance * 1e-6:g} ms"
    return f"{topic} at {at_stamp(near_ns)} ({(near_ns - stamp_ns) * 1e-6:+.1f} ms)"


class FrameStream:
    """The synchronized frames of a recording (iterate once), and what reading them found."""

    def __init__(
        self, recording: Recording, options: RecordingOptions, roles: RoleAssignment | None
    ) -> None:
        self.stats = ReadingStats()
        """Filled as the frames are read: the counts of skipped frames and bad readings,
        the world frame and the notes; complete once the iteration ends."""
        self.roles = roles if roles is not None else assign_roles(recording, options)
        """The topic of each role, and why."""
        _log_roles(recording, self.roles)
        self.stats.roles = self.roles
        self.stats.nan_is = options.nan_is
        self.stats.inf_is = options.inf_is
        trajectory = None
        if self.roles.scan_match:
            assert self.roles.depth is not None  # assign_roles guarantees a depth topic
            trajectory = scan_trajectory(recording, self.roles.depth, options)
            self.stats.notes.append(f"poses: {trajectory.line()}")
            self.stats.estimated_poses = trajectory.line()
        types = {name: info.typename for name, info in recording.topics.items()}
        map_frame = _map_frame(recording, self.roles)
        self._assembler = FrameAssembler(
            options, self.roles, types, self.stats, map_frame, trajectory
        )
        self._frames = self._read(recording)

    @property
    def world_frame(self) -> str:
        """The frame the readings are placed in, named or chosen.

        Raises:
            RuntimeError: asked before the first frame, which chooses it.

        """
        world = self._assembler.placer.world
        if world is None:
            raise RuntimeError("the world frame is chosen when the first frame is made")
        return world

    def __iter__(self) -> Iterator[Frame]:
        return self._frames

    def _read(self, recording: Recording) -> Iterator[Frame]:
        assembler, stats = self._assembler, self.stats
        topics = assembler.topics()
        undecodable: Counter[str] = Counter()
        try:
            for message in recording.messages(topics, undecodable=undecodable):
                yield from assembler.feed(*message)
            yield from assembler.finish()
        finally:
            stats.close()
            log_dropouts(stats.dropouts)
            log_clouds(stats.cloud_bins)
            _damage_report(recording, topics, stats, undecodable)


def frames(
    recording: Recording,
    options: RecordingOptions | None = None,
    roles: RoleAssignment | None = None,
) -> FrameStream:
    """The synchronized frames of ``recording``, in stamp order.

    ``roles``: the roles already resolved (a map left out), else
    :func:`~evlog.recording.roles.assign_roles`'s.

    Raises:
        RecordingError: roles cannot be assigned (missing depth or pose topic,
            several candidates, an unknown type); while iterating, the file is
            damaged beyond reading, or a named world frame cannot be had.

    """
    return FrameStream(recording, options or RecordingOptions(), roles)


def _map_frame(recording: Recording, roles: RoleAssignment) -> str | None:
    if roles.map is None:
        return None
    first = recording.first_message(roles.map)
    return frame_name(first.message.header.frame_id) if first is not None else None


def _log_roles(recording: Recording, roles: RoleAssignment) -> None:
    """Debug lines: each role's topic and why, each topic left out and why."""
    for role, how in roles.chosen.items():
        _log.debug("%s: %s", role, how)
    for topic, why in roles.ignored.items():
        info = recording.topics[topic]
        _log.debug("%s (%s, %d messages) not read: %s", topic, info.typename, info.count, why)


def _damage_report(
    recording: Recording, topics: list[str], stats: ReadingStats, undecodable: Counter[str]
) -> None:
    """Fold what the recording could not give into ``stats``."""
    for topic, n in undecodable.items():
        stats.bad(topic, "message does not decode", n)
        stats.messages[topic] += n
    stats.damage = recording.damage
    if stats.damage is None:
        return
    for topic in topics:
        listed = recording.topics[topic].count
        read = stats.messages[topic]
        if listed > read:
            stats.lost[topic] = (read, listed)
