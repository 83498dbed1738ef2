"""Synchronized frames from a recording, streamed with a bounded reorder window.

Reading a recording into frames takes two stages, each one idea:

1. the :class:`~evlog.recording.synchronizer.Synchronizer` pairs messages by their
   header stamps: each depth message opens a frame, the detections and sound
   within ``sync.tolerance`` join it; it decides when a frame has all it will get,
   in header time, with each stream's clock measured against the log times
   (:mod:`evlog.recording.clocks`);
2. the :class:`~evlog.recording.placer.Placer` puts the frame's readings in the
   world frame (TF, odometry and stamped poses, or the poses scan matching estimates
   when the recording has none and the sensor moves; the projection of 2D detections).

Both count what they cannot use in one :class:`ReadingStats`: depth messages that
made no frame by reason, bad readings by topic and reason; nothing is dropped
silently. What belongs to one frame is also on the frame (:class:`FrameIssues`):
the detections and sound sources it lost, the depth messages skipped before it, a
time gap or pose jump since the previous frame (:mod:`evlog.recording.checks`).
Messages that do not decode are skipped and counted; a damaged file is read up to
or around the damage, which the statistics report with the messages it cost.
"""

from __future__ import annotations

import logging
from collections import Counter
from typing import TYPE_CHECKING

from evlog.recording.clocks import Clocks
from evlog.recording.dropouts import log_dropouts
from evlog.recording.options import RecordingOptions
from evlog.recording.placer import Placer
from evlog.recording.poses import frame_name
from evlog.recording.reading_stats import ReadingStats
from evlog.recording.roles import assign_roles
from evlog.recording.scan_poses import scan_trajectory
from evlog.recording.synchronizer import Synchronizer

if TYPE_CHECKING:
    from collections.abc import Iterator

    from evlog.measurements import Frame
    from evlog.recording.reader import Recording
    from evlog.recording.roles import RoleAssignment

__all__ = ["ReadingStats", "frames"]

_log = logging.getLogger(__name__)


def _map_frame(recording: Recording, roles: RoleAssignment) -> str | None:
    if roles.map is None:
        return None
    first = recording.first_message(roles.map)
    return frame_name(first.message.header.frame_id) if first is not None else None


def frames(
    recording: Recording,
    options: RecordingOptions | None = None,
    stats: ReadingStats | None = None,
    roles: RoleAssignment | None = None,
) -> Iterator[Frame]:
    """The synchronized frames of ``recording``, in stamp order.

    ``stats``, when given, is filled as the frames are read: the roles chosen, the
    world frame, and the counts of skipped frames and bad readings. ``roles``: the
    roles already resolved (a map left out), else :func:`assign_roles`'s.

    Raises:
        RecordingError: roles cannot be assigned (missing depth or pose topic,
            several candidates, an unknown type), or the file is damaged.

    """
    options = options or RecordingOptions()
    stats = stats if stats is not None else ReadingStats()
    roles = roles if roles is not None else assign_roles(recording, options)
    _log_roles(recording, roles)
    stats.roles = roles
    stats.nan_is = options.nan_is
    stats.inf_is = options.inf_is
    clocks = Clocks(options, roles.depth)
    trajectory = None
    if roles.scan_match:
        assert roles.depth is not None  # assign_roles guarantees a depth topic
        trajectory = scan_trajectory(recording, roles.depth, options)
        stats.notes.append(f"poses: {trajectory.line()}")
        stats.estimated_poses = trajectory.line()
    placer = Placer(options, roles, stats, _map_frame(recording, roles), clocks, trajectory)
    types = {name: info.typename for name, info in recording.topics.items()}
    synchronizer = Synchronizer(options, roles, types, stats, placer, clocks)
    topics = synchronizer.topics()
    undecodable: Counter[str] = Counter()
    try:
        for message in recording.messages(topics, undecodable=undecodable):
            yield from synchronizer.feed(*message)
        yield from synchronizer.finish()
    finally:
        stats.close()
        log_dropouts(stats.dropouts)
        _damage_report(recording, topics, stats, undecodable)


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
