"""What ``evlog info`` tells about a recording: topics, spans, and their roles.

docs/commands.md#evlog-info.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from evlog.errors import RecordingError
from evlog.recording.options import RecordingOptions
from evlog.recording.reader import RecordingFormat, open_recording
from evlog.recording.roles import RoleAssignment, detect_roles, fixed_or_moving

__all__ = [
    "RecordingSummary",
    "TopicSummary",
    "format_summary",
    "seconds_or_dash",
    "summarize",
    "text_table",
]


@dataclass(frozen=True, slots=True)
class TopicSummary:
    """One topic as ``evlog info`` shows it."""

    name: str
    typename: str
    count: int
    start_ns: int | None
    end_ns: int | None
    role: str | None
    """The role evlog gives the topic, or None when it ignores it."""
    note: str
    """How the role was chosen, or why the topic is ignored."""


@dataclass(frozen=True, slots=True)
class RecordingSummary:
    """A recording as ``evlog info`` shows it."""

    path: Path
    format: RecordingFormat
    start_ns: int | None
    end_ns: int | None
    topics: tuple[TopicSummary, ...]
    roles: RoleAssignment
    damage: str | None = None
    """What is wrong with a damaged file (read up to the damage), or None."""

    @property
    def duration_s(self) -> float:
        """Seconds between the first and the last message (0 when empty)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) * 1e-9


def summarize(path: str | Path, options: RecordingOptions | None = None) -> RecordingSummary:
    """Open ``path`` read-only and describe it.

    Raises:
        RecordingError: the file cannot be read.

    """
    options = options or RecordingOptions()
    with open_recording(path) as recording:
        roles = detect_roles(recording, options)
        if not roles.problems:
            try:
                roles = fixed_or_moving(recording, roles, options)
            except RecordingError as err:
                roles.problems["pose"] = str(err)
        spans: dict[str, list[int]] = {}
        counts: dict[str, int] = {}
        for topic, _, log_time, _ in recording.raw_messages():
            span = spans.setdefault(topic, [log_time, log_time])
            span[0], span[1] = min(span[0], log_time), max(span[1], log_time)
            counts[topic] = counts.get(topic, 0) + 1
        topics = []
        for name, info in recording.topics.items():
            role = roles.role_of(name)
            key = role.split(" ")[0] if role else ""
            note = roles.chosen.get(key, "") if role else roles.ignored.get(name, "")
            start, end = spans.get(name, (None, None))
            topics.append(
                TopicSummary(name, info.typename, counts.get(name, 0), start, end, role, note)
            )
        starts = [s[0] for s in spans.values()]
        ends = [s[1] for s in spans.values()]
        return RecordingSummary(
            Path(path),
            recording.format,
            min(starts, default=None),
            max(ends, default=None),
            tuple(topics),
            roles,
            recording.damage,
        )


def seconds_or_dash(ns: int | None) -> str:
    """Nanoseconds as seconds to the millisecond, ``-`` for none."""
    return "-" if ns is None else f"{ns * 1e-9:.3f}"


def format_summary(summary: RecordingSummary) -> str:
    """The summary as the text ``evlog info`` prints."""
    lines = [
        f"file:     {summary.path}",
        f"format:   {summary.format.value}",
        (
            f"span:     {seconds_or_dash(summary.start_ns)} .. {seconds_or_dash(summary.end_ns)} s "
            f"({summary.duration_s:.3f} s)"
        ),
        "",
    ]
    if summary.damage:
        lines[3:3] = [f"damaged:  {summary.damage}", ""]
    header = ("topic", "type", "count", "first [s]", "last [s]", "role")
    rows = [
        (
            t.name,
            t.typename,
            str(t.count),
            seconds_or_dash(t.start_ns),
            seconds_or_dash(t.end_ns),
            t.role or "-",
        )
        for t in summary.topics
    ]
    lines.extend(text_table(header, rows))
    lines.append("")
    lines.append("roles:")
    for role in ("depth", "humans", "sound", "pose", "map"):
        chosen = summary.roles.chosen.get(role)
        problem = summary.roles.problems.get(role)
        lines.append(f"  {role}: {(problem and 'PROBLEM: ' + problem) or chosen or 'none'}")
    ignored = summary.roles.ignored
    if ignored:
        lines.append("ignored:")
        lines.extend(f"  {topic}: {reason}" for topic, reason in ignored.items())
    return "\n".join(lines)


def text_table(header: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> list[str]:
    """``header`` and ``rows`` in columns as wide as their widest cell."""
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]
    return [
        "  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True)).rstrip()
        for row in [header, *rows]
    ]
