"""Clocks: how far each stream's header stamps are from the recorder's log times.

docs/recordings.md#frames-and-clocks.
"""

from __future__ import annotations

import logging
import statistics
from collections import deque
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from evlog.recording.options import RecordingOptions

__all__ = ["RECENT", "Clocks", "describe_apart", "link_name"]

RECENT = 32
"""Messages per stream whose offsets make its estimate."""

SHIFT_LOGGED_NS = 10_000_000
"""An offset that moves this far (10 ms) from the one last logged is logged again."""

_log = logging.getLogger(__name__)


def link_name(parent: str, child: str) -> str:
    """The stream name of a TF link: ``parent -> child``."""
    return f"{parent} -> {child}"


def describe_apart(apart_ns: int, reference: str) -> str:
    """``"3600.0 s behind /scan's header stamps"`` for an offset difference."""
    side = "behind" if apart_ns < 0 else "ahead of"
    return f"{abs(apart_ns) * 1e-9:.1f} s {side} {reference}'s header stamps"


class Clocks:
    """The measured offset (header stamp - log time) of every stream.

    A recorder stamps each message with its own clock when it receives it (the log time);
    the header stamp is the sender's clock when it measured. Their difference per stream (a
    topic, or one TF link ``parent -> child``), ``offset = header stamp - log time``, is the
    sender's clock offset minus the transport delay, taken as the median of the stream's
    last :data:`RECENT` messages: it follows a drifting clock, and a stray stamp does not
    move it. The synchronizer turns log times into each stream's header time with it, so
    that a constant offset of any size costs nothing; a stream whose offset differs from the
    depth topic's by more than ``sync.reorder_window + sync.pose_timeout`` is on another
    clock (:meth:`apart`).
    """

    def __init__(self, options: RecordingOptions, depth_topic: str | None) -> None:
        self.depth_topic = depth_topic
        self.bound_ns = round((options.reorder_window_s + options.pose_timeout_s) * 1e9)
        """Offsets further than this from the depth topic's are another clock."""
        self._recent: dict[str, deque[int]] = {}
        self._offset: dict[str, int] = {}
        self._logged: dict[str, int] = {}
        """Stream -> the offset its last debug line gave."""

    def observe(self, stream: str, stamp_ns: int, log_time_ns: int) -> None:
        """Note one message of ``stream``, stamped ``stamp_ns``, logged at ``log_time_ns``."""
        recent = self._recent.get(stream)
        if recent is None:
            recent = self._recent[stream] = deque(maxlen=RECENT)
        recent.append(stamp_ns - log_time_ns)
        offset = self._offset[stream] = int(statistics.median_low(recent))
        if _log.isEnabledFor(logging.DEBUG):
            self._log_offset(stream, offset, stamp_ns)

    def _log_offset(self, stream: str, offset: int, stamp_ns: int) -> None:
        """A debug line for a stream's first offset, and each time it moves 10 ms.

        Against the depth topic's offset once that is known: the streams measured before
        it are compared when it comes.
        """
        logged = self._logged.get(stream)
        if logged is not None and abs(offset - logged) < SHIFT_LOGGED_NS:
            return
        self._logged[stream] = offset
        _log.debug(
            "clock of %s: header stamp - log time %s %+.3f s (median of the last %d, at %.3f s)%s",
            stream, "is" if logged is None else "moved to", offset * 1e-9,
            len(self._recent[stream]), stamp_ns * 1e-9, self._against(stream),
        )  # fmt: skip
        if stream == self.depth_topic and logged is None:
            for earlier in self._logged:
                if earlier != stream:
                    _log.debug("clock of %s: %s", earlier, self._against(earlier).lstrip(", "))

    def _against(self, stream: str) -> str:
        """``, -0.010 s from /scan's: the same clock``, or nothing before the depth's."""
        depth = self.depth_offset()
        if depth is None or stream == self.depth_topic:
            return ""
        apart = self._offset[stream] - depth
        clock = "another clock" if abs(apart) > self.bound_ns else "the same clock"
        return f", {apart * 1e-9:+.3f} s from {self.depth_topic}'s: {clock}"

    def offset(self, stream: str) -> int | None:
        """The stream's offset in nanoseconds, or None before its first message."""
        return self._offset.get(stream)

    def depth_offset(self) -> int | None:
        """The depth topic's offset (the frames' clock), or None before its first message."""
        return None if self.depth_topic is None else self._offset.get(self.depth_topic)

    def apart(self, stream: str) -> int | None:
        """How far ``stream``'s stamps are from the depth's, when on another clock.

        In nanoseconds, negative: behind; None when the two are within :attr:`bound_ns`
        (one clock), or either is not known yet.
        """
        offset, depth = self._offset.get(stream), self.depth_offset()
        if offset is None or depth is None or abs(offset - depth) <= self.bound_ns:
            return None
        return offset - depth

    def notes(self, threshold_ns: int) -> list[str]:
        """What was measured, for streams whose offset exceeds ``threshold_ns``.

        One line per offset (to 0.1 s), naming its streams.
        """
        groups: dict[int, list[str]] = {}
        for stream, offset in sorted(self._offset.items()):
            if abs(offset) > threshold_ns:
                groups.setdefault(round(offset / 1e8), []).append(stream)
        lines = []
        for tenths, streams in sorted(groups.items()):
            side = "ahead of" if tenths > 0 else "behind"
            lines.append(
                f"clock: header stamps {abs(tenths) / 10:.1f} s {side} the log times on "
                f"{', '.join(streams)} (frames are synchronized in header time)"
            )
        return lines
