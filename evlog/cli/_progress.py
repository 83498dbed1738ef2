"""A progress line on stderr: frames done, frames per second, recording time covered."""

from __future__ import annotations

import time
from types import TracebackType

import click

__all__ = ["FrameProgress", "human_bytes"]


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

    def __init__(self, label: str, *, enabled: bool) -> None:
        self.label = label
        self.enabled = enabled
        self._start = time.perf_counter()
        self._last_draw = 0.0
        self._first_stamp: float | None = None

    def update(self, frames: int, stamp: float) -> None:
        """Frame ``frames`` is done; its stamp is ``stamp`` seconds."""
        if self._first_stamp is None:
            self._first_stamp = stamp
        now = time.perf_counter()
        if not self.enabled or now - self._last_draw < 0.1:
            return
        self._last_draw = now
        elapsed = now - self._start
        covered = stamp - self._first_stamp
        rate = frames / elapsed if elapsed > 0 else 0.0
        real = covered / elapsed if elapsed > 0 else 0.0
        click.echo(
            f"\r{self.label}: {frames} frames, {rate:.0f} frames/s, "
            f"{covered:.1f} s of recording ({real:.1f}x real time)\x1b[K",
            err=True,
            nl=False,
        )

    def __enter__(self) -> FrameProgress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if self.enabled and self._last_draw:
            click.echo("\r\x1b[K", err=True, nl=False)
