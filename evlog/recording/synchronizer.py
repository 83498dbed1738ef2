"""Pairing a recording's messages into frames by their header stamps.

docs/recordings.md#frames-and-clocks.
"""

from __future__ import annotations

import bisect
import logging
from typing import TYPE_CHECKING, TypeVar

from evlog.recording import detections as det
from evlog.recording import people as ppl
from evlog.recording import sound as snd
from evlog.recording._common import stamp_ns
from evlog.recording.clocks import Clocks, describe_apart
from evlog.recording.pairing import Detections, Pairing, Stamped
from evlog.recording.roles import HARK, ODAS_SSL
from evlog.recording.stream_checks import StampChecks
from evlog.ros.message_types import RosMessage

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Mapping

    from evlog.recording.options import RecordingOptions
    from evlog.recording.reading_stats import ReadingStats
    from evlog.recording.roles import RoleAssignment

__all__ = ["Synchronizer"]

_Item = TypeVar("_Item")

SEC = 1_000_000_000

_log = logging.getLogger(__name__)


def at_stamp(stamp_ns: int) -> str:
    """``12.345678901 s``: a header stamp in a debug line, to the nanosecond."""
    return f"{stamp_ns // SEC}.{stamp_ns % SEC:09d} s"


def _insert(items: list[Stamped[_Item]], entry: Stamped[_Item]) -> None:
    keys = [x.stamp_ns for x in items]
    items.insert(bisect.bisect_right(keys, entry.stamp_ns), entry)


def _nearest(items: list[Stamped[_Item]], stamp: int, tolerance: int) -> Stamped[_Item] | None:
    near = [x for x in items if abs(x.stamp_ns - stamp) <= tolerance]
    return min(near, key=lambda x: (abs(x.stamp_ns - stamp), x.stamp_ns), default=None)


class Synchronizer:
    """The state of the frame stream between two messages: what waits to be paired.

    ``pose_ready(frame_id, stamp_ns)``: whether the pose of the depth sensor's frame
    at ``stamp_ns`` is known (or never will be); ``forget(keep_from, horizon_ns)``:
    drop the pose samples before ``keep_from`` (None: not known yet), and those more
    than ``horizon_ns`` older than their link's newest.

    A frame is emitted when the depth, detection and sound topics have all passed its stamp
    by ``sync_tolerance_s`` in their header time (:mod:`evlog.recording.clocks`), allowing
    each message ``reorder_window_s`` more than its topic's usual delay, and a pose sample
    at or after its stamp is known (or ``pose_timeout_s`` has passed). Only messages younger
    than that horizon are kept: at most about ``reorder_window + tolerance + 2
    pose_timeout`` of depth messages wait at any time. Frames come out in stamp order,
    numbered from 0.
    """

    def __init__(
        self,
        options: RecordingOptions,
        roles: RoleAssignment,
        types: Mapping[str, str],
        stats: ReadingStats,
        clocks: Clocks,
        *,
        pose_ready: Callable[[str, int], bool],
        forget: Callable[[int | None, int], None],
    ) -> None:
        self.options = options
        self.roles = roles
        self.types = types
        self.stats = stats
        self.pose_ready = pose_ready
        self.forget = forget
        self.tolerance = round(options.sync_tolerance_s * 1e9)
        self.window = round(options.reorder_window_s * 1e9)
        self.timeout = round(options.pose_timeout_s * 1e9)
        self._pending: list[Stamped[RosMessage]] = []
        self._humans: list[Stamped[Detections]] = []
        self._sound: list[Stamped[snd.SoundReading]] = []
        self.first_emitted: int | None = None
        self.last_emitted = -1
        self.checks = StampChecks()
        self.clocks = clocks
        self.newest_depth: int | None = None
        """The newest header stamp seen on the depth topic."""
        self.horizon_ns = 2 * (self.window + self.tolerance + self.timeout) + clocks.bound_ns + SEC
        """The longest any stream's history can matter to the frames waiting (a stream
        ahead of the depth's clock by up to :attr:`Clocks.bound_ns`, a frame waiting out
        the pose timeout): older samples are dropped even before the first frame."""
        self._other_clock: dict[str, str] = {}
        """Topic -> the reason its detections or sound are counted under, once its
        stamps were found on another clock than the depth's."""

    def topics(self) -> list[str]:
        """The topics it pairs (depth, detections, sound), in role order."""
        roles = self.roles
        return [t for t in (roles.depth, roles.humans, roles.sound) if t]

    def waiting(self) -> int:
        """Depth messages waiting to become frames (the pending queue)."""
        return len(self._pending)

    def held(self) -> int:
        """Messages held (depth, detections, sound): for memory checks."""
        return len(self._pending) + len(self._humans) + len(self._sound)

    def add(self, topic: str, typename: str, log_time: int, msg: RosMessage) -> None:
        """Take one depth, detection or sound message.

        Raises:
            InvalidMessageError: an adapter cannot use the message.

        """
        roles = self.roles
        if topic == roles.depth:
            self._add_depth(topic, log_time, msg)
        elif topic == roles.humans:
            self._add_humans(topic, typename, log_time, msg)
        elif topic == roles.sound:
            self._add_sound(topic, typename, log_time, msg)

    def ready(self, log_time: int) -> Iterator[Pairing]:
        """The pairings ready once every stream is read up to ``log_time``."""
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

    def finish(self) -> Iterator[Pairing]:
        """The pairings still waiting at the end of the recording."""
        yield from self._flush(None, final=True)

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
            _log.debug("%s: depth message at %s dropped: duplicate stamp", topic, at_stamp(stamp))
            self.stats.skip("duplicate depth stamp")
        elif stamp <= self.last_emitted:
            _log.debug(
                "%s: depth message at %s dropped: the frame at %s is already out "
                "(logged at %s, after sync.reorder_window %g s)",
                topic, at_stamp(stamp), at_stamp(self.last_emitted), at_stamp(log_time),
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
        if watermark >= entry.stamp_ns + self.tolerance + self.timeout:
            return True
        return self.pose_ready(entry.item.header.frame_id, entry.stamp_ns + self.tolerance)

    def _flush(self, watermark: int | None, *, final: bool) -> Iterator[Pairing]:
        while self._pending and (final or self._ready(self._pending[0], watermark or 0)):
            entry = self._pending.pop(0)
            self.last_emitted = entry.stamp_ns
            if self.first_emitted is None:
                self.first_emitted = entry.stamp_ns
            yield Pairing(
                entry.stamp_ns,
                entry.topic,
                self.types[entry.topic],
                entry.item,
                _nearest(self._humans, entry.stamp_ns, self.tolerance),
                _nearest(self._sound, entry.stamp_ns, self.tolerance),
                final,
            )
        self._forget(watermark)

    def _forget(self, watermark: int | None) -> None:
        """Drop what no frame to come can use: memory stays bounded.

        The horizon is the oldest waiting depth stamp, else the newest depth stamp seen
        (a depth topic whose delay grows still sends later stamps only), else nothing:
        before the first depth message each stream keeps its last :attr:`horizon_ns` only.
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
        self.forget(keep_from, self.horizon_ns)

    def _kept(self, items: list[Stamped[_Item]], keep_from: int | None) -> list[Stamped[_Item]]:
        """``items`` from ``keep_from`` on, and less than :attr:`horizon_ns` older than the newest.

        Those of a topic found on another clock after they came (before the depth's
        clock was known) are dropped and counted.
        """
        if not items:
            return items
        floor = items[-1].stamp_ns - self.horizon_ns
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
