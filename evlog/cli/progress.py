"""A progress line on stderr: frames done of the total, frames per second, ETA.

Also what a run says at its start, and at its end when writing bounded its speed.
"""

from __future__ import annotations

import time
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Final

import click

if TYPE_CHECKING:
    from evlog.pipeline import RunStart, RunSummary

__all__ = ["FrameProgress", "human_bytes", "output_bound_hint", "start_lines"]

HINT_AFTER: Final = 2.0
"""Seconds: shorter runs get no hint on what bounds their speed."""
WRITER_BOUND: Final = 0.85
"""Share of the run's wall time beyond which the writer thread bounds the run."""


def start_lines(source: Path, start: RunStart) -> list[str]:
    """``source: world frame 'map', 600 depth messages`` and the choices, indented."""
    count = f", {start.total_frames} depth messages" if start.total_frames else ""
    return [f"{source}: world frame {start.world_frame!r}{count}"] + [
        f"  {note}" for note in start.notes
    ]


def output_bound_hint(summary: RunSummary) -> str | None:
    """The hint for a run whose writer thread bounded its speed; None for the others.

    A run of :data:`HINT_AFTER` seconds or more whose writer thread was busy
    :data:`WRITER_BOUND` of it or more.
    """
    if summary.seconds < HINT_AFTER or summary.writer_busy < WRITER_BOUND * summary.seconds:
        return None
    share = 100 * summary.writer_busy / summary.seconds
    return (
        f"writing the output kept its thread busy {share:.0f} % of the run: the output "
        "bounds the speed (output.every, output.compression=lz4 or output.crc=false "
        "write less or faster)"
    )


def human_bytes(size: int) -> str:
    """``1536`` -> ``'1.5 KiB'``."""
    value = float(size)
    for unit in ("B", "KiB", "MiB", "GiB"):
        if value < 1024 or unit == "GiB":
            return f"{value:.0f} {unit}" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1024
    raise AssertionError("unreachable")


class FrameProgress:
    """Rewrites one stderr line at most ten times a second while frames go by."""

    def __init__(
        self, label: str, *, enabled: bool, total: int | None = None, interval: float = 0.1
    ) -> None:
        self.label = label
        self.enabled = enabled
        self.total = total
        """The frames to expect (the depth messages), when known: the ETA's base."""
        self.interval = interval
        """Seconds between two draws, at least."""
        self.started = time.perf_counter()
        """When the bar was made (:func:`time.perf_counter`): the rate's start."""
        self._last_draw: float | None = None
        self._first_stamp: float | None = None

    def update(self, frames: int, stamp: float) -> None:
        """Frame ``frames`` is done; its stamp is ``stamp`` seconds."""
        if self._first_stamp is None:
            self._first_stamp = stamp
        now = time.perf_counter()
        if not self.enabled or (
            self._last_draw is not None and now - self._last_draw < self.interval
        ):
            return
        self._last_draw = now
        click.echo(f"\r{self.line(frames, stamp, now)}\x1b[K", err=True, nl=False)

    def line(self, frames: int, stamp: float, now: float) -> str:
        """The progress line after ``frames`` frames, the last at ``stamp``, at ``now``."""
        elapsed = now - self.started
        rate = frames / elapsed if elapsed > 0 else 0.0
        if self.total:
            left = max(self.total - frames, 0)
            eta = f"ETA {left / rate:.0f} s" if rate > 0 else "ETA unknown"
            return f"{self.label}: frame {frames}/{self.total}, {rate:.0f} fps, {eta}"
        covered = stamp - (self._first_stamp if self._first_stamp is not None else stamp)
        real = covered / elapsed if elapsed > 0 else 0.0
        return (
            f"{self.label}: frame {frames}, {rate:.0f} fps, "
            f"{covered:.1f} s of recording ({real:.1f}x real time)"
        )

    def __enter__(self) -> FrameProgress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self.enabled and self._last_draw is not None:
            click.echo("\r\x1b[K", err=True, nl=False)
