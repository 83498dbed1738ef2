"""Whether a file is an evlog run (its ``evlog`` metadata), where it came from, what info says."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from mcap.exceptions import McapError
from mcap.reader import make_reader

from evlog.recording.summary import seconds_or_dash, text_table

if TYPE_CHECKING:
    from evlog.runs.run_reader import RunInfo

__all__ = [
    "RUN_METADATA",
    "RunOrigin",
    "format_run_summary",
    "run_origin",
    "run_roles_line",
    "run_roles_lines",
]

RUN_METADATA: Final = "evlog"
"""The name of the metadata record of an evlog run (``evlog.output.run_writer.METADATA_NAME``)."""
_MCAP_MAGIC: Final = b"\x89MCAP0\r\n"


@dataclass(frozen=True, slots=True)
class RunOrigin:
    """Where an evlog run came from, as its ``evlog`` metadata record says."""

    path: Path
    version: str
    """The evlog version that wrote it."""
    inputs: tuple[str, ...]
    """The names of the recordings it was made from."""
    replayed_from: str | None = None
    """The run it was replayed from, if it is a replay."""
    topics: dict[str, tuple[str, int]] = field(default_factory=dict)
    """Topic -> (message type, count), from the file's summary."""
    start_ns: int | None = None
    end_ns: int | None = None

    def made(self) -> str:
        """``'made by evlog 0.1.0 from paper.mcap'`` (and what it was replayed from)."""
        sources = ", ".join(self.inputs) or "no recording"
        text = f"made by evlog {self.version} from {sources}"
        if self.replayed_from:
            text += f", replayed from {self.replayed_from}"
        return text

    def describe(self) -> str:
        """The line that tells a user what to do with the run."""
        return f"{self.path} is an evlog run ({self.made()}); use replay, export or check"


def run_origin(path: str | Path) -> RunOrigin | None:
    """The origin of the evlog run at ``path``; None for anything else.

    An MCAP file whose summary indexes an ``evlog`` metadata record is a run. Only the
    file's magic, summary and that record are read; a file that is no readable MCAP
    is not a run (the recording readers say what it is).
    """
    path = Path(path)
    try:
        if not path.is_file():
            return None
        with path.open("rb") as stream:
            if stream.read(len(_MCAP_MAGIC)) != _MCAP_MAGIC:
                return None
            stream.seek(0)
            reader = make_reader(stream)
            record = next((m for m in reader.iter_metadata() if m.name == RUN_METADATA), None)
            if record is None:
                return None
            summary = reader.get_summary()
    except (McapError, OSError, ValueError, KeyError, EOFError):
        return None
    metadata = record.metadata
    topics: dict[str, tuple[str, int]] = {}
    start = end = None
    if summary is not None:
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        for channel_id, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            topics[channel.topic] = (schema.name if schema else "?", counts.get(channel_id, 0))
        if summary.statistics is not None and summary.statistics.message_count:
            start = summary.statistics.message_start_time
            end = summary.statistics.message_end_time
    return RunOrigin(
        path,
        metadata.get("version", "?"),
        tuple(_names(metadata.get("inputs", "[]"))),
        _names(f"[{metadata['replayed_from']}]")[0] if "replayed_from" in metadata else None,
        topics,
        start,
        end,
    )


def _names(records: str) -> list[str]:
    """The ``name`` of each ``{"name": ..., "sha256": ...}`` of a JSON list."""
    try:
        parsed = json.loads(records)
    except ValueError:
        return ["?"]
    if not isinstance(parsed, list):
        return ["?"]
    return [str(r.get("name", "?")) if isinstance(r, dict) else "?" for r in parsed]


def run_roles_lines(roles: Mapping[str, Any]) -> list[str]:
    """``roles:``, one line per role, the world frame and the grid, from a run's metadata.

    None for runs made before the ``roles`` metadata existed.
    """
    if not roles:
        return []
    chosen = roles.get("chosen")
    lines = ["roles:"]
    if isinstance(chosen, dict):
        lines += [f"  {role}: {how}" for role, how in chosen.items()]
    if roles.get("world_frame"):
        lines.append(f"  world frame {roles['world_frame']!r}: {roles.get('world_why')}")
    grid = roles.get("grid")
    if isinstance(grid, dict) and grid.get("line"):
        lines.append(f"  {grid['line']}")
    return lines


def run_roles_line(roles: Mapping[str, Any]) -> str | None:
    """One line of a run's ``roles`` metadata: each role's topic, world frame and grid.

    None for runs made before the ``roles`` metadata existed.
    """
    if not roles:
        return None
    tf = roles.get("tf") or []
    pose = roles.get("pose") or (f"TF ({', '.join(tf)})" if tf else "none (a fixed sensor)")
    topics = [f"{role} {roles.get(role) or 'none'}" for role in ("depth", "humans", "sound")]
    topics += [f"pose {pose}", f"map {roles.get('map') or 'none'}"]
    grid = roles.get("grid")
    line = f"the run's roles: {', '.join(topics)}; world frame {roles.get('world_frame')!r}"
    if isinstance(grid, dict) and grid.get("line"):
        line += f"; {grid['line']}"
    return line


def format_run_summary(origin: RunOrigin, info: RunInfo) -> str:
    """What ``evlog info`` prints for an evlog run.

    Where it came from, its grid, frames, tracked cells and topics, and what to do
    with it.
    """
    geometry = info.geometry
    duration = (
        (origin.end_ns - origin.start_ns) * 1e-9
        if origin.start_ns is not None and origin.end_ns is not None
        else 0.0
    )
    every = info.every.short if info.every is not None else info.grid_every
    # every frame has its statistics (older runs: its perception grid)
    frames = origin.topics.get("/evlog/frame_stats", ("", max(info.frames, info.grids)))[1]
    timeline = info.config.get("timeline", {})
    tracked = [f"({r}, {c})" for r, c in timeline.get("cells", [])]
    tracked += [f"point ({x:g}, {y:g})" for x, y in timeline.get("points", [])]
    compact = (  # output.grid_masses: uint16
        ", masses uint16 (lossy: mass = q / 65535)" if info.grid.masses == "uint16" else ""
    )
    lines = [
        f"file:     {origin.path}",
        f"format:   evlog run (MCAP), {origin.made()}",
        (
            f"span:     {seconds_or_dash(origin.start_ns)} .. {seconds_or_dash(origin.end_ns)} s "
            f"({duration:.3f} s)"
        ),
        (
            f"grid:     {geometry.rows} x {geometry.cols} cells of {geometry.resolution:g} m, "
            f"origin ({geometry.origin_x:g}, {geometry.origin_y:g}) m, frame {info.frame_id!r}"
        ),
        (f"frames:   {frames}, grids written: {info.grids} (output.every {every}){compact}"),
        f"tracked:  {', '.join(tracked) or 'no cell'}",
        *run_roles_lines(info.roles),
        "",
    ]
    rows = [(t, kind, str(n)) for t, (kind, n) in origin.topics.items()]
    lines.extend(text_table(("topic", "type", "count"), rows))
    lines += ["", origin.describe()]
    return "\n".join(lines)
