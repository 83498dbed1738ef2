"""``evlog simulate``'s work: a scenario in, a recording file out, put in place once complete."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from evlog.errors import OutputError
from evlog.output.atomic import atomic_output
from evlog.simulate.message_builder import MessageBuilder
from evlog.simulate.scenario import Scenario
from evlog.simulate.timeline import recording_events, recording_topics
from evlog.simulate.writers import RecordingFormat, open_writer

__all__ = ["SimulationSummary", "simulate"]


@dataclass(frozen=True, slots=True)
class SimulationSummary:
    """What :func:`simulate` wrote."""

    path: Path
    format: RecordingFormat
    frames: int
    messages: dict[str, int]
    """Messages per topic."""
    start_ns: int
    end_ns: int
    """First and last log times."""
    bytes: int
    """Size on disk (all files of a bag folder)."""


def _size(path: Path) -> int:
    if path.is_dir():
        return sum(item.stat().st_size for item in path.rglob("*") if item.is_file())
    return path.stat().st_size


def simulate(
    scenario: Scenario,
    out: Path | str,
    *,
    fmt: RecordingFormat = RecordingFormat.MCAP,
    force: bool = False,
    inputs: Sequence[Path] = (),
) -> SimulationSummary:
    """Write the recording of ``scenario`` at ``out`` in format ``fmt``.

    ``inputs``: the files the scenario was read from, which ``out`` may not replace.

    Raises:
        OutputError: ``out`` exists (and not ``force``) or cannot be written, or
            would replace one of ``inputs`` (a ``ConfigError`` too).

    """
    out = Path(out)
    topics = recording_topics(scenario)
    with atomic_output(out, force=force, inputs=inputs) as scratch:
        writer = open_writer(fmt, scratch)
        builder = MessageBuilder(writer.typestore)
        events = sorted(recording_events(scenario, builder), key=lambda e: (e.log_time_ns, e.order))
        for topic in topics:
            writer.add_topic(topic.topic, topic.typename, latched=topic.latched)
        counts: Counter[str] = Counter()
        try:
            for event in events:
                writer.write(event.topic, event.log_time_ns, event.message)
                counts[event.topic] += 1
        finally:
            writer.close()
    if not events:
        raise OutputError(f"{out}: the scenario produced no messages")
    return SimulationSummary(
        path=out,
        format=fmt,
        frames=scenario.timing.frames,
        messages={topic.topic: counts[topic.topic] for topic in topics},
        start_ns=events[0].log_time_ns,
        end_ns=events[-1].log_time_ns,
        bytes=_size(out),
    )
