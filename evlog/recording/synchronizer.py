"""Pairing a recording's messages into frames by their header stamps.

Each depth message opens a frame at its header stamp. The human-detection and
sound messages whose stamps lie within ``sync_tolerance_s`` of it join it (the
nearest one of each; none: no detection, no sound). The :class:`Synchronizer`
only pairs: placing the readings in the world frame is the
:class:`~evlog.recording.placer.Placer`'s, which it hands every pose and camera
message to and each ready :class:`Pairing`.

Messages are read once, in log order, and paired in header time: the log time is
turned into each topic's header time with the offset measured on it
(:mod:`evlog.recording.clocks`), so that header stamps hours behind or ahead of the
log times change nothing. A frame is emitted when the depth and the detection and
sound topics have all passed its stamp by ``sync_tolerance_s`` in their header time,
allowing each message ``reorder_window_s`` more than its topic's usual delay, and a
pose sample at or after its stamp is known (or ``pose_timeout_s`` has passed). Only
messages younger than that horizon are kept, so memory does not grow with the
recording: at most about ``reorder_window + tolerance + 2 pose_timeout`` of depth
messages wait at any time. Frames come out in stamp order, numbered from 0.

Streams on another clock than the depth's (further apart than the synchronizer can
wait for) join no frame: detections and sound are counted and dropped, a TF link
keeps only its newest sample, and the placer decides what that means for the world
frame. Depth messages refused for a timing reason are counted with both time
ranges and the setting that would change the outcome.
"""

from __future__ import annotations

import bisect
import logging
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Generic, TypeVar

from evlog.measurements import Frame
from evlog.recording import detections as det
from evlog.recording import people as ppl
from evlog.recording import sound as snd
from evlog.recording._common import InvalidMessageError, stamp_ns
from evlog.recording.checks import StampChecks
from evlog.recording.clocks import Clocks, describe_apart, link_name
from evlog.recording.poses import timed_links
from evlog.recording.roles import HARK, ODAS_SSL
from evlog.recording.transforms import Lookup
from evlog.ros.messages import RosMessage

if TYPE_CHECKING:
    from collections.abc import Iterator, Mapping

    from evlog.recording.options import RecordingOptions
    from evlog.recording.placer import Placer
    from evlog.recording.reading_stats import ReadingStats
    from evlog.recording.roles import RoleAssignment

__all__ = ["Detections", "Pairing", "Stamped", "Synchronizer"]

Detections = det.SpatialDetections | det.CameraDetections
"""What a detection message's adapter makes of it (3D points, or pixels of a camera)."""

_Item = TypeVar("_Item")

SEC = 1_000_000_000

_log = logging.getLogger(__name__)


def _at(stamp_ns: int) -> str:
    """``12.345678901 s``: a header stamp in a debug line, to the nanosecond."""
    return f"{stamp_ns // SEC}.{stamp_ns % SEC:09d} s"


def _joined(near_ns: int | None, stamp_ns: int, topic: str | None, tolerance: int) -> str:
    """``/people at 1.2 s (-3.0 ms)`` (the stamp that joined), or why none did: a debug line."""
    if topic is None:
        return "no topic"
    if near_ns is None:
        return f"{topic}: none within {tolerance * 1e-6:g} ms"
    return f"{topic} at {_at(near_ns)} ({(near_ns - stamp_ns) * 1e-6:+.1f} ms)"


@dataclass(frozen=True, slots=True)
class Stamped(Generic[_Item]):
    """A message (or what its adapter made of it) at its header stamp."""

    stamp_ns: int
    topic: str
    item: _Item


@dataclass(frozen=True, slots=True)
class Pairing:
    """A depth message and the detection and sound messages that joined its frame."""

    stamp_ns: int
    depth_topic: str
    depth_type: str
    depth: RosMessage
    """The decoded depth message (LaserScan or depth Image)."""
    humans: Stamped[Detections] | None
    """Detections (:mod:`evlog.recording.detections`) within the tolerance, or None."""
    sound: Stamped[snd.SoundReading] | None
    """Sound sources (:class:`~evlog.recording.sound.SoundReading`) within it, or None."""
    final: bool = False
    """Emitted at the end of the recording (no later pose sample can come), not by the
    stream having passed it."""


def _insert(items: list[Stamped[_Item]], entry: Stamped[_Item]) -> None:
    keys = [x.stamp_ns for x in items]
    items.insert(bisect.bisect_right(keys, entry.stamp_ns), entry)


def _nearest(items: list[Stamped[_Item]], stamp: int, tolerance: int) -> Stamped[_Item] | None:
    near = [x for x in items if abs(x.stamp_ns - stamp) <= tolerance]
    return min(near, key=lambda x: (abs(x.stamp_ns - stamp), x.stamp_ns), default=None)


class Synchronizer:
    """The state of the frame stream between two messages: what waits to be paired."""

    def __init__(
        self,
        options: RecordingOptions,
        roles: RoleAssignment,
        types: Mapping[str, str],
        stats: ReadingStats,
        placer: Placer,
        clocks: Clocks,
    ) -> None:
        self.options = options
        self.roles = roles
        self.types = types
        self.stats = stats
        self.placer = placer
        self.tolerance = round(options.sync_tolerance_s * 1e9)
        self.window = round(options.reorder_window_s * 1e9)
        self.timeout = round(options.pose_timeout_s * 1e9)
        self._pending: list[Stamped[RosMessage]] = []
        self._humans: list[Stamped[Detections]] = []
        self._sound: list[Stamped[snd.SoundReading]] = []
        self.first_emitted: int | None = None
        self.last_emitted = -1
        self.index = 0
        self.checks = StampChecks()
        self.clocks = clocks
        self.newest_depth: int | None = None
        """The newest header stamp seen on the depth topic."""
        self.span = 2 * (self.window + self.tolerance + self.timeout) + clocks.bound_ns + SEC
        """The longest any stream's history can matter to the frames waiting (a stream
        ahead of the depth's clock by up to :attr:`Clocks.bound_ns`, a frame waiting out
        the pose timeout): older samples are dropped even before the first frame."""
        self._other_clock: dict[str, str] = {}
        """Topic -> the reason its detections or sound are counted under, once its
        stamps were found on another clock than the depth's."""

    def topics(self) -> list[str]:
        """The topics to read, in role order."""
        roles = self.roles
        wanted = [roles.depth, roles.humans, roles.sound, roles.pose, *roles.tf]
        return [t for t in dict.fromkeys([*wanted, *roles.camera_info]) if t]

    def waiting(self) -> int:
        """Depth messages waiting to become frames (the pending queue)."""
        return len(self._pending)

    def held(self) -> int:
        """Messages and pose samples held (depth, detections, sound, TF): for memory checks."""
        return (
            len(self._pending) + len(self._humans) + len(self._sound) + self.placer.held_samples()
        )

    def feed(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> Iterator[Frame]:
        """Take one message; the frames it makes ready."""
        self.stats.messages[topic] += 1
        try:
            self._add(topic, typename, log_time, msg)
        except InvalidMessageError as err:
            self.stats.bad(topic, err.reason)
        yield from self._flush(self._watermark(log_time), final=False)

    def _watermark(self, log_time: int) -> int:
        """The header time up to which the depth, detection and sound messages are in.

        On the depth's clock; messages later than the reorder window excepted.
        """
        clocks = self.clocks
        mark = log_time + (clocks.depth_offset() or 0)
        for topic in (self.roles.humans, self.roles.sound):
            offset = None if topic is None else clocks.offset(topic)
            if topic is not None and offset is not None and clocks.apart(topic) is None:
                mark = min(mark, log_time + offset)
        return mark - self.window

    def finish(self) -> Iterator[Frame]:
        """The frames still waiting at the end of the recording."""
        yield from self._flush(None, final=True)

    def _add(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> None:
        roles = self.roles
        if topic in roles.tf:
            self.placer.add_tf(topic, msg)
            if not topic.rstrip("/").endswith("tf_static"):
                self._observe_links(msg, typename, log_time)
        elif topic == roles.pose:
            self.placer.add_pose(msg, typename)
            self._observe_links(msg, typename, log_time)
        elif topic in roles.camera_info:
            self.placer.add_camera(msg)
        elif topic == roles.depth:
            self._add_depth(topic, log_time, msg)
        elif topic == roles.humans:
            self._add_humans(topic, typename, log_time, msg)
        elif topic == roles.sound:
            self._add_sound(topic, typename, log_time, msg)

    def _observe_links(self, msg: RosMessage, typename: str, log_time: int) -> None:
        """Measure the clock of each timed link of a pose or TF message.

        A link on another clock than the depth's keeps only its newest sample: it
        cannot be paired, and must not pile up.
        """
        for parent, child, stamp in timed_links(msg, typename, self.options.base_frame):
            name = link_name(parent, child)
            self.clocks.observe(name, stamp, log_time)
            if self.clocks.apart(name) is not None:
                self.placer.keep_newest(child)

    def _on_other_clock(self, topic: str) -> str | None:
        """Why detections or sound of ``topic`` are dropped, when on another clock.

        None when its stamps are on the depth's clock (or not known yet).
        """
        known = self._other_clock.get(topic)
        if known is None:
            apart = self.clocks.apart(topic)
            if apart is None:
                return None
            depth = self.roles.depth or "the depth"
            known = self._other_clock[topic] = (
                f"stamps on another clock ({describe_apart(apart, depth)}, further than "
                "sync.reorder_window + sync.pose_timeout): joins no frame"
            )
            _log.debug("%s: %s; its messages are counted and dropped from now on", topic, known)
        return known

    def _checked(self, topic: str, stamp: int) -> bool:
        """Count what is odd about a header stamp; False for a duplicate (skip it)."""
        reasons = self.checks.stamp(topic, stamp)
        for reason in reasons:
            self.stats.bad(topic, reason)
        return "duplicate stamp" not in reasons

    def _add_humans(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> None:
        if typename.endswith("Detection3DArray"):
            found: Detections = det.detections_3d(msg, self.options.detection_classes)
        elif typename == ppl.PEOPLE:
            found = ppl.people(msg)
        elif typename == ppl.POSITION_MEASUREMENTS:
            found = ppl.position_measurements(msg)
        else:
            found = det.detections_2d(msg, self.options.detection_classes)
        if found.stamp_ns:
            self.clocks.observe(topic, found.stamp_ns, log_time)
        if (other := self._on_other_clock(topic)) is not None:
            self.stats.bad(topic, other)
            return
        if not self._checked(topic, found.stamp_ns):
            return
        if found.dropped:
            self.stats.bad(topic, "non-finite detection position", found.dropped)
        _insert(self._humans, Stamped(found.stamp_ns, topic, found))

    def _add_sound(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> None:
        if typename == HARK:
            heard = snd.hark_sources(msg, self.options.hark_power_full)
        elif typename in ODAS_SSL:
            heard = snd.odas_ssl_sources(msg)
        else:
            heard = snd.odas_sst_sources(msg)
        if heard.stamp_ns:
            self.clocks.observe(topic, heard.stamp_ns, log_time)
        if (other := self._on_other_clock(topic)) is not None:
            self.stats.bad(topic, other)
            return
        if not self._checked(topic, heard.stamp_ns):
            return
        if heard.zero_length:
            self.stats.bad(topic, "sound direction of zero length", heard.zero_length)
        if heard.dropped > heard.zero_length:
            reason = "non-finite sound direction or energy"
            self.stats.bad(topic, reason, heard.dropped - heard.zero_length)
        _insert(self._sound, Stamped(heard.stamp_ns, topic, heard))

    def _add_depth(self, topic: str, log_time: int, msg: RosMessage) -> None:
        stamp = stamp_ns(msg.header.stamp)
        if stamp == 0:
            self.stats.bad(topic, "zero header stamp, log time used")
            stamp = log_time + (self.clocks.depth_offset() or 0)  # on the header clock
        else:
            self.clocks.observe(topic, stamp, log_time)
        self.newest_depth = stamp if self.newest_depth is None else max(self.newest_depth, stamp)
        if not self._checked(topic, stamp):
            _log.debug("%s: depth message at %s dropped: duplicate stamp", topic, _at(stamp))
            self.stats.skip("duplicate depth stamp")
        elif stamp <= self.last_emitted:
            _log.debug(
                "%s: depth message at %s dropped: the frame at %s is already out "
                "(logged at %s, after sync.reorder_window %g s)",
                topic, _at(stamp), _at(self.last_emitted), _at(log_time),
                self.options.reorder_window_s,
            )  # fmt: skip
            self.stats.refuse(
                "stamp older than an emitted frame (beyond the reorder window)",
                stamp,
                "frames already emitted at",
                (self.first_emitted or self.last_emitted, self.last_emitted),
                "sync.reorder_window: how much later than its topic's usual delay a message "
                "may arrive",
            )
        else:
            _insert(self._pending, Stamped(stamp, topic, msg))

    def _ready(self, entry: Stamped[RosMessage], watermark: int) -> bool:
        if watermark < entry.stamp_ns + self.tolerance:
            return False
        if self.roles.fixed_sensor or watermark >= entry.stamp_ns + self.tolerance + self.timeout:
            return True
        status = self.placer.pose_status(
            entry.item.header.frame_id, entry.stamp_ns + self.tolerance
        )
        return status is not Lookup.WAIT

    def _flush(self, watermark: int | None, *, final: bool) -> Iterator[Frame]:
        while self._pending and (final or self._ready(self._pending[0], watermark or 0)):
            entry = self._pending.pop(0)
            self.last_emitted = entry.stamp_ns
            if self.first_emitted is None:
                self.first_emitted = entry.stamp_ns
            frame = self._frame(entry, final=final)
            if frame is not None:
                yield frame
        self._forget(watermark)

    def _forget(self, watermark: int | None) -> None:
        """Drop what no frame to come can use: memory stays bounded.

        The horizon is the oldest waiting depth stamp, else the newest depth stamp seen
        (a depth topic whose delay grows still sends later stamps only), else nothing:
        before the first depth message each stream keeps its last :attr:`span` only.
        """
        if self._pending:
            horizon: int | None = self._pending[0].stamp_ns
        elif self.newest_depth is not None:
            horizon = self.newest_depth if watermark is None else min(watermark, self.newest_depth)
        else:
            horizon = None
        keep_from = None if horizon is None else horizon - 2 * self.tolerance
        self._humans = self._kept(self._humans, keep_from)
        self._sound = self._kept(self._sound, keep_from)
        if keep_from is not None:
            self.placer.forget_before(keep_from)
        self.placer.forget_older_than(self.span)

    def _kept(self, items: list[Stamped[_Item]], keep_from: int | None) -> list[Stamped[_Item]]:
        """``items`` from ``keep_from`` on, and less than :attr:`span` older than the newest.

        Those of a topic found on another clock after they came (before the depth's
        clock was known) are dropped and counted.
        """
        if not items:
            return items
        floor = items[-1].stamp_ns - self.span
        if keep_from is not None:
            floor = max(floor, keep_from)
        kept = []
        for item in items:
            other = self._on_other_clock(item.topic)
            if other is not None:
                self.stats.bad(item.topic, other)
            elif item.stamp_ns >= floor:
                kept.append(item)
        return kept

    def _frame(self, entry: Stamped[RosMessage], *, final: bool) -> Frame | None:
        pairing = Pairing(
            entry.stamp_ns,
            entry.topic,
            self.types[entry.topic],
            entry.item,
            _nearest(self._humans, entry.stamp_ns, self.tolerance),
            _nearest(self._sound, entry.stamp_ns, self.tolerance),
            final,
        )
        placed = self.placer.place(pairing)
        if _log.isEnabledFor(logging.DEBUG):
            roles, at = self.roles, entry.stamp_ns
            humans = None if pairing.humans is None else pairing.humans.stamp_ns
            sound = None if pairing.sound is None else pairing.sound.stamp_ns
            _log.debug(
                "%s at %s: %s; humans %s; sound %s%s",
                f"frame {self.index}" if placed is not None else "no frame",
                _at(at), entry.topic,
                _joined(humans, at, roles.humans, self.tolerance),
                _joined(sound, at, roles.sound, self.tolerance),
                " (at the end of the recording)" if final else "",
            )  # fmt: skip
        if placed is None:
            return None
        issues = replace(placed.issues, skipped_before=self.stats.frame_made())
        frame = Frame(self.index, entry.stamp_ns, placed.depth, placed.humans, placed.sound, issues)
        self.index += 1
        return frame
