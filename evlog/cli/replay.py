"""``evlog replay``: a run again with altered parameters, and what changed."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Final

import click

from evlog.cli._logging import log_run
from evlog.cli._options import config_options
from evlog.cli.progress import human_bytes

if TYPE_CHECKING:
    from evlog.run_replay import FrameChange

__all__ = ["TABLE_LIMIT", "replay_command", "shown_rows"]

TABLE_LIMIT = 30  # not Final: tests lower it
"""Frames up to which the compare table shows every frame (without ``--all``)."""
EDGE: Final = 5
"""Changed frames shown at each end when more than :data:`TABLE_LIMIT` changed."""


def shown_rows(
    frames: Sequence[FrameChange], *, show_all: bool, limit: int | None = None, edge: int = EDGE
) -> tuple[list[FrameChange | int], str | None]:
    """The compare table's rows, and a note on what it leaves out (None: nothing).

    Every frame with ``show_all`` or up to ``limit`` frames; otherwise the frames
    that changed (a label or any mass), and of those, when more than ``limit``,
    the first and last ``edge``, an int standing for the changed frames between.
    ``limit`` None: :data:`TABLE_LIMIT`.
    """
    limit = TABLE_LIMIT if limit is None else limit
    if show_all or len(frames) <= limit:
        return list(frames), None
    changed = [c for c in frames if c.labels_changed or c.max_mass_difference > 0]
    rows: list[FrameChange | int] = list(changed)
    if len(changed) > limit:
        rows = [*changed[:edge], len(changed) - 2 * edge, *changed[-edge:]]
    what = (
        f"the {len(changed)} that changed"
        if len(changed) <= limit
        else f"the first and last {edge} of the {len(changed)} that changed"
    )
    return rows, (
        f"({what}, of {len(frames)} frames; {len(frames) - len(changed)} unchanged; "
        "--all shows every frame)"
    )


@click.command("replay")
@click.argument("run", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("-o", "--output", type=click.Path(path_type=Path),
              help="The new run MCAP to write (without it: only compare).")  # fmt: skip
@config_options(config_help="A YAML config file applied over the run's own config.")
@click.option("--input", "recording", type=click.Path(exists=True, path_type=Path),
              help="The original recording (default: where RUN was made from, "
                   "its absolute path, or its name beside RUN).")  # fmt: skip
@click.option("--csv", "csv_dir", type=click.Path(file_okay=False, path_type=Path),
              help="Write frames.csv, timeline.csv and comparison.csv here.")  # fmt: skip
@click.option("--force", is_flag=True, help="Replace existing outputs.")
@click.option("--all", "show_all", is_flag=True,
              help=f"Print every frame compared (default: every frame up to {TABLE_LIMIT}, "
                   "else the frames that changed, or the first and last of them).")  # fmt: skip
def replay_command(
    run: Path,
    output: Path | None,
    config_file: Path | None,
    settings: tuple[str, ...],
    recording: Path | None,
    csv_dir: Path | None,
    force: bool,
    show_all: bool,
) -> None:
    """Re-run RUN with altered parameters and show what changed.

    The parameters are RUN's own (from its metadata) with --config and --set on top.
    Changes to filter.*, output.* and timeline.* re-run the filter from the
    perception grids stored in RUN (no sensor work, no recording needed); changes to
    the sensor models (video.*, audio.*, sync.*, map.*, inputs.*, grid.*) read the
    original recording again, after checking its SHA-256. Replaying with unchanged
    parameters reproduces RUN's grids exactly. Without -o nothing is written but
    the comparison (and --csv): the quick way to see what a parameter changes.
    Of a long run the table shows the frames that changed, or the first and last
    of them, with a summary; --all shows every frame (comparison.csv has them all).

    \b
    Examples:
      evlog replay out/paper.run.mcap -o out/paper.g02.mcap --set filter.gamma=0.2
      evlog replay out/paper.run.mcap --set filter.gamma=0.2
      evlog replay run.mcap -o run2.mcap --set audio.cone=30 --input rec.mcap
      evlog replay run.mcap -o run2.mcap --set filter.delta_t=3 --csv out/compare
    """
    from evlog.output.atomic import refuse_replacing_inputs
    from evlog.run_replay import replay, replay_inputs, write_comparison

    read = replay_inputs(run, config_file, recording)
    if csv_dir is not None:  # written last: refused before the replay, not after it
        refuse_replacing_inputs(csv_dir / "comparison.csv", read)
    result = replay(
        run,
        output,
        config_file=config_file,
        overrides=settings,
        recording=recording,
        csv_dir=csv_dir,
        force=force,
    )
    how = (
        "from the stored perception grids (filter only)"
        if result.mode == "filter"
        else "from the original recording (sensor models changed)"
    )
    click.echo(f"replay of {run} {how}")
    for line in result.summary.grid_notes:  # the grid, the run's roles and world frame
        click.echo(f"  {line}")
    if result.changes:
        click.echo("changed:")
        for key, (before, after) in result.changes.items():
            click.echo(f"  {key}: {before!r} -> {after!r}")
    else:
        click.echo("changed: nothing (the grids must be RUN's own)")
    click.echo(f"compared with {result.compared_with}")
    click.echo(f"{'frame':>6} {'stamp [s]':>16} {'labels changed':>15} {'max mass diff':>14}")
    rows, note = shown_rows(result.frames, show_all=show_all)
    for row in rows:
        if isinstance(row, int):
            click.echo(f"{'...':>6} {f'{row} more changed frames':>47}")
            continue
        click.echo(
            f"{row.frame:>6} {row.stamp_ns * 1e-9:>16.3f} {row.labels_changed:>15} "
            f"{row.max_mass_difference:>14.6f}"
        )
    if note is not None:
        click.echo(note)
    if csv_dir is not None:
        write_comparison(csv_dir, result, force=force, inputs=read)
    log_run(result.summary)
    labelled = [c for c in result.frames if c.labels_changed]
    largest = max(result.frames, key=lambda c: c.max_mass_difference, default=None)
    summary = result.summary
    written = (
        f"-> {output} ({human_bytes(summary.output_bytes)})"
        if output is not None
        else "(no -o: no run written)"
    )
    span = f" (frames {labelled[0].frame} to {labelled[-1].frame})" if labelled else ""
    at = f" at frame {largest.frame}" if largest is not None and largest.max_mass_difference else ""
    difference = largest.max_mass_difference if largest is not None else 0.0
    click.echo(
        f"{len(result.frames)} frames compared, {len(labelled)} with label changes{span}, "
        f"largest mass difference {difference:.6f}{at}; {summary.frames} frames in "
        f"{summary.seconds:.2f} s {written}"
    )
