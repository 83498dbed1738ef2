"""``-v``: evlog's debug lines on stderr, one compact line per fact; stdout never carries one.

What each module says: docs/commands.md#debugging-a-recording--v.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Final, TypeVar

import click

if TYPE_CHECKING:
    from evlog.pipeline import RunSummary

__all__ = ["FORMAT", "log_run", "refuse_quiet", "verbose_option"]

_log = logging.getLogger(__name__)

FORMAT: Final = "%(name)s: %(message)s"
"""One debug line: the module that says it, then what it says."""

_ON: Final = "evlog.verbose"
"""The root context's ``meta`` key that says ``-v`` was given."""

_F = TypeVar("_F", bound=Callable[..., object] | click.Command)


def _turn_on(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    """Log evlog's DEBUG lines on stderr until the command's context closes.

    The handler is removed then, so that a second invocation in the same process (tests,
    a notebook) starts quiet again.
    """
    root = ctx.find_root()
    if not value or root.meta.get(_ON):
        return
    root.meta[_ON] = True
    logger = logging.getLogger("evlog")
    handler = logging.StreamHandler(sys.stderr)  # the stderr of this invocation
    handler.setFormatter(logging.Formatter(FORMAT))
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.DEBUG)

    def turn_off() -> None:
        logger.removeHandler(handler)
        logger.setLevel(level)

    root.call_on_close(turn_off)


def verbose_option(command: _F) -> _F:
    """Add ``-v/--verbose`` to a click command or group (or its function)."""
    option = click.option(
        "-v",
        "--verbose",
        is_flag=True,
        expose_value=False,
        callback=_turn_on,
        help="Debug lines on stderr: topics and why, clocks, frame pairing and drops, "
        "TF fallbacks, the grid, config sources, the output's chunks.",
    )
    return option(command)


def refuse_quiet(*, quiet: bool) -> None:
    """A usage error for ``-q`` with ``-v`` (given to the group or to the command)."""
    ctx = click.get_current_context()
    if quiet and ctx.find_root().meta.get(_ON):
        raise click.UsageError(
            "-v and -q exclude each other: -v adds debug lines on stderr, -q keeps only "
            "the closing line"
        )


def window_figures(summary: RunSummary) -> str:
    """The grids a run wrote and the mean share of the grid their windows covered, for ``-v``.

    ``grids 218 (output.every auto: every 4 frames and the last); windows (mean share
    of the grid's 1,253,540 cells) /evlog/grid 61.2 %, /evlog/perception 9.8 %``.
    """
    shares = []
    counts = {"grid": summary.written, "perception": summary.frames}
    for layer, cells in summary.window_cells.items():
        if counts[layer] and cells:
            share = 100 * cells / (counts[layer] * summary.grid_cells)
            shares.append(f"/evlog/{layer} {share:.1f} %")
    every = f" (output.every {summary.every.short})" if summary.every is not None else ""
    return (
        f"grids {summary.written}{every}; windows (mean share of the grid's "
        f"{summary.grid_cells:,} cells) {', '.join(shares)}"
    )


def log_run(summary: RunSummary) -> None:
    """Debug lines at the end of a run: where its time went, how its output packed."""
    if not _log.isEnabledFor(logging.DEBUG):
        return
    from evlog.runs.run_reader import chunk_figures

    stages = ", ".join(f"{stage} {seconds:.2f} s" for stage, seconds in summary.stages.items())
    _log.debug(
        "%s: %swriter thread busy %.2f s of %.2f s",
        summary.input, f"main thread {stages}; " if stages else "", summary.writer_busy,
        summary.seconds,
    )  # fmt: skip
    if summary.output_bytes:
        _log.debug("%s: %s", summary.output, chunk_figures(summary.output))
    if summary.grid_cells and summary.window_cells:
        _log.debug("%s: %s", summary.output, window_figures(summary))
