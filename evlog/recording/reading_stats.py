"""What reading a recording into frames found: one record that every stage fills."""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from evlog.recording.point_cloud import CloudTally

if TYPE_CHECKING:
    from evlog.recording.dropouts import DropoutCounts
    from evlog.recording.roles import RoleAssignment

__all__ = ["ReadingStats", "TimingRefusal"]


def _span(first_ns: int, last_ns: int) -> str:
    if first_ns == last_ns:
        return f"{first_ns * 1e-9:.3f} s"
    return f"{first_ns * 1e-9:.3f}..{last_ns * 1e-9:.3f} s"


@dataclass(slots=True)
class TimingRefusal:
    """Depth messages refused for one timing reason, against one other time range.

    ``frames``: the refused messages' header stamps (first, last); ``span``: the time
    range they were measured against (a pose link's samples, the frames already
    emitted), both in nanoseconds.
    """

    frames: tuple[int, int]
    span: tuple[int, int]
    count: int

    def add(self, stamp_ns: int, span: tuple[int, int]) -> None:
        """One more refused message."""
        self.frames = (min(self.frames[0], stamp_ns), max(self.frames[1], stamp_ns))
        self.span = (min(self.span[0], span[0]), max(self.span[1], span[1]))
        self.count += 1

    def describe(self, against: str) -> str:
        """``frames at A..B s, <against> C..D s``."""
        return f"frames at {_span(*self.frames)}, {against} {_span(*self.span)}"


@dataclass(slots=True)
class ReadingStats:
    """What reading a recording into frames did: frames, skips and bad readings."""

    frames: int = 0
    skipped: Counter[str] = field(default_factory=Counter)
    """Reason -> depth messages that made no frame. A timing reason gets, once the
    frames are all read (:meth:`close`), the time ranges behind it and the setting that
    would change the outcome: ``<reason>: frames at A..B s, <what> C..D s (<setting>)``."""
    invalid: Counter[tuple[str, str]] = field(default_factory=Counter)
    """``(topic, reason)`` -> bad readings (beams, detections, sources) or messages."""
    messages: Counter[str] = field(default_factory=Counter)
    """Topic -> messages read (decoded or not)."""
    world_frame: str | None = None
    """The frame the readings are placed in (named or chosen), once the first frame
    asked for it: the ``frame_id`` of every output."""
    world_why: str | None = None
    """Why :attr:`world_frame` was chosen (``inputs.world_frame``, the map's frame, ...)."""
    notes: list[str] = field(default_factory=list)
    """What was measured or chosen, one line each: the world frame and why, the clocks
    (header stamps far from log times); filled before the first frame is yielded."""
    roles: RoleAssignment | None = None
    estimated_poses: str | None = None
    """How the depth sensor's poses were estimated when the recording has none (scan
    matching: :mod:`evlog.recording.scan_poses`), for the report and the run's
    metadata; None when the poses are the recording's (or a fixed sensor's)."""
    damage: str | None = None
    """What is wrong with a damaged recording (:attr:`Recording.damage`), or None."""
    lost: dict[str, tuple[int, int]] = field(default_factory=dict)
    """Topic -> ``(read, listed)`` for the topics of a damaged recording whose index
    lists more messages than could be read."""
    beams: Counter[str] = field(default_factory=Counter)
    """Depth topic -> beams of the frames made."""
    nan_ranges: Counter[str] = field(default_factory=Counter)
    """Depth topic -> NaN ranges among :attr:`beams`, however ``video.nan_is`` takes them."""
    nan_is: str = "invalid"
    """How the NaN ranges were taken (``video.nan_is``), for the report."""
    dropouts: dict[str, DropoutCounts] = field(default_factory=dict)
    """Depth topic -> its no-return readings and those taken for dropouts."""
    inf_is: str = "auto"
    cloud_bins: defaultdict[str, CloudTally] = field(
        default_factory=lambda: defaultdict(CloudTally)
    )
    """Cloud depth topic -> its virtual scans' bins: planar clouds, empty and
    out-of-band bins."""
    """How the no-return readings were taken (``video.inf_is``), for the report."""
    skipped_since: int = 0
    """Depth messages skipped since the last frame made (the next frame's
    ``skipped_before``)."""

    refusals: dict[tuple[str, str, str], TimingRefusal] = field(default_factory=dict)
    """``(reason, against, setting)`` -> the frames refused for that timing reason."""

    def refuse(
        self, reason: str, stamp_ns: int, against: str, span: tuple[int, int], setting: str
    ) -> None:
        """Skip a depth message for a timing reason (see :class:`TimingRefusal`)."""
        self.skip(reason)
        key = (reason, against, setting)
        known = self.refusals.get(key)
        if known is None:
            self.refusals[key] = TimingRefusal((stamp_ns, stamp_ns), span, 1)
        else:
            known.add(stamp_ns, span)

    def close(self) -> None:
        """Spell the timing refusals out in :attr:`skipped` (once, at the end)."""
        for (reason, against, setting), refusal in self.refusals.items():
            self.skipped[reason] -= refusal.count
            if self.skipped[reason] <= 0:
                del self.skipped[reason]
            self.skipped[f"{reason}: {refusal.describe(against)} ({setting})"] += refusal.count
        self.refusals.clear()

    def skip(self, reason: str) -> None:
        """Count a depth message that made no frame, for ``reason``."""
        self.skipped[reason] += 1
        self.skipped_since += 1

    def bad(self, topic: str, reason: str, count: int = 1) -> None:
        """Count ``count`` bad readings or messages of ``topic`` for ``reason``."""
        self.invalid[(topic, reason)] += count

    def frame_made(self) -> int:
        """Count a frame made; the depth messages skipped since the previous one."""
        self.frames += 1
        skipped, self.skipped_since = self.skipped_since, 0
        return skipped

    def lines(self) -> list[str]:
        """A human-readable summary, one fact per line: the frames, then :meth:`problem_lines`."""
        return [f"{self.frames} frames in world frame {self.world_frame!r}", *self.problem_lines()]

    def problem_lines(
        self, skipped: Mapping[str, int] | None = None, examples: Mapping[str, str] | None = None
    ) -> list[str]:
        """Everything that was wrong, one line each; empty for a clean recording.

        The one place these lines are worded (the run's closing report, ``--strict``'s
        error and :meth:`lines` all print them): damage, lost messages, skipped frames
        (``skipped``: the counts to report, default :attr:`skipped`; a run adds the
        frames its sensor models refused), with the first error behind a reason where
        ``examples`` has one, and bad readings by topic.
        """
        examples = examples or {}
        out = [f"damaged recording: {self.damage}"] if self.damage else []
        out += [
            f"{topic}: read {read} of the {listed} messages the index lists"
            for topic, (read, listed) in sorted(self.lost.items())
        ]
        for reason, n in sorted((self.skipped if skipped is None else skipped).items()):
            example = f" (first: {examples[reason]})" if reason in examples else ""
            out.append(f"skipped {n} frame(s): {reason}{example}")
        out += [f"{topic}: {n} x {reason}" for (topic, reason), n in sorted(self.invalid.items())]
        return out

    @property
    def problems(self) -> int:
        """How many things were wrong (0: a clean recording).

        Damage, lost messages, skipped depth messages and invalid readings.
        """
        lost = sum(listed - read for read, listed in self.lost.values())
        damaged = 1 if self.damage else 0
        return damaged + lost + sum(self.skipped.values()) + sum(self.invalid.values())
