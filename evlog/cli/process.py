"""``evlog process``: recordings in, run MCAPs and CSV summaries out.

The pipeline is imported when the command runs, so that ``evlog --help`` stays fast.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import click

from evlog.cli._logging import log_run, refuse_quiet
from evlog.cli._options import cell_pairs, config_options, point_pairs
from evlog.cli.progress import FrameProgress, human_bytes, output_bound_hint, start_lines
from evlog.errors import ConfigError

if TYPE_CHECKING:
    from evlog.batch import JobResult
    from evlog.config import Config
    from evlog.output.atomic import Input
    from evlog.pipeline import RunStart, RunSummary

__all__ = ["process"]

_COMPILING_SAID = 0.5
"""Seconds of compiling kernels from which a run says so (loading them takes less)."""


def _config(
    config_file: Path | None,
    settings: tuple[str, ...],
    cells: tuple[str, ...],
    points: tuple[str, ...],
) -> Config:
    from evlog.config import load_config

    base = load_config(config_file, settings)
    extra: list[tuple[str, object, str]] = []
    if cells:
        tracked_cells = [list(p) for p in (*base.timeline.cells, *cell_pairs(cells))]
        extra.append(("timeline.cells", tracked_cells, " ".join(f"--cell {c}" for c in cells)))
    if points:
        tracked_points = [list(p) for p in (*base.timeline.points, *point_pairs(points))]
        extra.append(("timeline.points", tracked_points, " ".join(f"--point {p}" for p in points)))
    return load_config(config_file, settings, extra=extra) if extra else base


def _targets(inputs: tuple[Path, ...], output: str) -> list[Path]:
    """Each input's run MCAP: ``output`` itself for one input, unless it is a folder.

    A folder is one that exists, or a path ending in ``/``; any other ``-o`` of a
    single input is the run file, whatever its suffix (a suffix other than ``.mcap``
    gets a warning: :func:`_warn_suffix`). Several inputs write one run each into the
    folder ``output``.
    """
    path = Path(output)
    folder = output.endswith(("/", os.sep)) or path.is_dir()
    if len(inputs) == 1 and not folder:
        return [path]
    if not folder and path.suffix.lower() == ".mcap":
        raise ConfigError(
            f"-o {output}: several inputs write one run each into a folder; give a folder"
        )
    # paper.mcap -> paper.run.mcap, paper.bag -> paper.bag.run.mcap, rec_ros2/ -> rec_ros2.run.mcap
    names = [p.resolve().name.removesuffix(".mcap") for p in inputs]
    if len(set(names)) != len(names):
        raise ConfigError("several inputs have the same file name; their runs would collide")
    return [path / f"{name}.run.mcap" for name in names]


def _warn_suffix(targets: Sequence[Path], output: str) -> None:
    """A run file named other than ``*.mcap`` is written, with a warning."""
    if len(targets) == 1 and targets[0] == Path(output) and targets[0].suffix.lower() != ".mcap":
        click.echo(
            f"evlog: warning: -o {output}: the run is written there as one MCAP file, "
            "though the name does not end in .mcap (for a folder, end it with /)",
            err=True,
        )


def _report_problems(summary: RunSummary, said: Collection[str] = ()) -> None:
    """On stderr: the notes (but those ``said`` at the start), what was wrong, the totals."""
    for note in summary.notes:
        if note not in said:
            click.echo(f"  {note}", err=True)
    for line in summary.problems():
        click.echo(f"  {line}", err=True)
    totals = summary.totals
    if totals.depth_beams:
        click.echo(
            f"  depth readings: {totals.depth_beams} beams, {totals.invalid_ranges} "
            f"invalid (NaN, negative, below range_min), {totals.no_return_ranges} without "
            "a return (+inf or beyond range_max: free up to the range, or only up to a "
            "cloud's points outside its band)",
            err=True,
        )


def _report(
    summary: RunSummary, *, quiet: bool, start: RunStart | None = None, compiling: float = 0.0
) -> None:
    """The closing line on stdout; before it, unless ``quiet``, the report on stderr.

    A batch's reports are headed by the input's name and world frame; a single
    run said its choices at its ``start`` and leaves them out here. The
    seconds spent ``compiling`` kernels (a first run, before ``make install`` or
    after an upgrade) are said, and left out of the rate.
    """
    working = summary.seconds - compiling if compiling < summary.seconds else summary.seconds
    speed = summary.frames / working if working else 0.0
    real = summary.recording_seconds / working if working else 0.0
    if not quiet and compiling >= _COMPILING_SAID:
        click.echo(
            f"  compiling kernels (first run only): {compiling:.1f} s, left out of the rate",
            err=True,
        )
    if not quiet:
        if start is None:
            world = summary.reading.world_frame
            click.echo(f"{summary.input}:" + (f" world frame {world!r}" if world else ""), err=True)
        _report_problems(summary, start.notes if start is not None else ())
    skipped = sum(summary.skipped.values())
    invalid = sum(summary.reading.invalid.values())
    found = f", {invalid} invalid readings" if invalid else ""
    found += ", damaged recording" if summary.reading.damage else ""
    hint = output_bound_hint(summary)
    if not quiet and hint is not None:
        click.echo(f"  {hint}", err=True)
    log_run(summary)
    click.echo(
        f"{summary.input}: {summary.frames} frames ({skipped} skipped{found}) in "
        f"{summary.seconds:.1f} s ({speed:.0f} {'frame' if round(speed) == 1 else 'frames'}/s, "
        f"{real:.1f}x real time) -> "
        f"{summary.output} ({human_bytes(summary.output_bytes)})"
    )


@click.command()
@click.argument("inputs", nargs=-1, type=click.Path(exists=True, path_type=Path))
@click.option(
    "-o",
    "--output",
    required=False,
    type=click.Path(path_type=str),
    help="The run MCAP to write (one input; a folder if it exists or ends in /), or a "
    "folder (several inputs); with --print-config, the YAML file to write.",
)
@config_options()
@click.option(
    "--csv",
    "csv_dir",
    type=click.Path(file_okay=False, path_type=Path),
    help="Also write frames.csv and timeline.csv here.",
)
@click.option(
    "--cell",
    "cells",
    multiple=True,
    metavar="ROW,COL",
    help="Track a cell in the timeline (repeatable).",
)
@click.option(
    "--point",
    "points",
    multiple=True,
    metavar="X,Y",
    help="Track the cell holding a world point (repeatable).",
)
@click.option("--print-config", is_flag=True,
              help="Print the effective config as YAML (or write it to -o FILE) and exit; "
                   "no input needed.")  # fmt: skip
@click.option("--force", is_flag=True, help="Replace existing outputs.")
@click.option("--strict", is_flag=True,
              help="Fail (exit 1, no output written) on any damage, skipped frame or "
                   "invalid reading, instead of counting them.")  # fmt: skip
@click.option("-q", "--quiet", is_flag=True,
              help="No progress bar, only the closing line (not with -v).")  # fmt: skip
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Process the inputs in this many processes.")  # fmt: skip
@click.option("--dask", "dask_address", metavar="ADDRESS",
              help="Send one task per input to this Dask scheduler (evlog[dask]).")  # fmt: skip
@click.option("--dask-timeout", type=click.FloatRange(min=0.1), default=10.0, show_default=True,
              metavar="SECONDS", help="How long to try reaching the Dask scheduler.")  # fmt: skip
def process(
    inputs: tuple[Path, ...],
    output: str | None,
    config_file: Path | None,
    settings: tuple[str, ...],
    csv_dir: Path | None,
    cells: tuple[str, ...],
    points: tuple[str, ...],
    print_config: bool,
    force: bool,
    strict: bool,
    quiet: bool,
    jobs: int,
    dask_address: str | None,
    dask_timeout: float,
) -> None:
    """Process recordings into evidential grids: MCAP, plus CSV summaries.

    Each INPUT is an MCAP file, a ROS 2 bag folder or a ROS 1 .bag. The run MCAP
    holds /evlog/grid and /evlog/perception (foxglove_msgs/Grid), /evlog/occupancy
    (nav_msgs/OccupancyGrid) and /evlog/timeline, with the config and the inputs'
    SHA-256 in its metadata. Outputs are written atomically.

    What cannot be used is counted and reported, never dropped silently: damage
    to the recording (read up to or around it), skipped frames, bad readings by
    topic; frames.csv has the per-frame counts. The run fails (exit 1) only when
    no frame can be made, or with --strict when anything was wrong. Ctrl-C and
    SIGTERM stop cleanly (exit 130 / 143) and leave no partial output.

    \b
    Examples:
      evlog process sample_data/paper.mcap -o out/paper.run.mcap
      evlog process rec.mcap -o run.mcap --set filter.gamma=0.2 --csv out/ --cell 25,30
      evlog process a.mcap b.bag -o runs/
      evlog process logs/*.mcap -o runs/ --jobs 2
      evlog process logs/*.mcap -o /shared/runs/ --dask tcp://scheduler:8786
      evlog process --print-config -o evlog.yaml   # the defaults, documented
      evlog process field.mcap -o run.mcap --strict   # CI: any damage fails
    """
    from evlog.output.atomic import Input

    refuse_quiet(quiet=quiet)
    if not inputs and not print_config:
        raise click.UsageError("missing argument 'INPUTS...' (or use --print-config)")
    _refuse_runs(inputs)
    config = _config(config_file, settings, cells, points)
    read: list[Path | Input] = [*inputs]
    if config_file is not None:
        read.append(Input(config_file, "the config file"))
    if print_config:
        _print_config(config, None if output is None else Path(output), read, force=force)
        return
    if output is None:
        raise click.UsageError("missing option -o/--output (or use --print-config)")
    targets = _targets(inputs, output)
    csv_targets = _csv_targets(inputs, targets, csv_dir)
    _refuse_replacing(targets, csv_targets, read)
    _warn_suffix(targets, output)
    if len(inputs) == 1 and dask_address is None:
        _process_one(
            inputs[0], targets[0], config, csv_targets[0], read,
            force=force, strict=strict, quiet=quiet,
        )  # fmt: skip
        return
    _process_batch(
        inputs, targets, csv_targets, config, jobs, dask_address, dask_timeout,
        force=force, strict=strict, quiet=quiet,
    )  # fmt: skip


def _print_config(
    config: Config, output: Path | None, read: Sequence[Path | Input], *, force: bool
) -> None:
    """The effective config as YAML: on stdout, or written atomically to ``output``.

    Written by evlog, an existing file is replaced only once the new text is whole
    (and only with ``force``), and never when the config is refused: the shell's
    ``> evlog.yaml`` empties the file before evlog even starts.
    """
    from evlog.config import to_yaml
    from evlog.output.atomic import atomic_output

    text = to_yaml(config.tree)
    if output is None:
        click.echo(text, nl=False)
        return
    with atomic_output(output, force=force, inputs=read) as path:
        path.write_text(text, encoding="utf-8")


def _refuse_runs(inputs: Sequence[Path]) -> None:
    """A run is no recording: say what it is, not "no depth topic"."""
    from evlog.runs.origin import run_origin

    for source in inputs:
        origin = run_origin(source)
        if origin is not None:
            raise ConfigError(origin.describe())


def _csv_targets(
    inputs: Sequence[Path], targets: Sequence[Path], csv_dir: Path | None
) -> list[Path | None]:
    """Each run's CSV folder: ``csv_dir`` itself for one input, else one per run in it."""
    return [
        csv_dir
        if csv_dir is None or len(inputs) == 1
        else csv_dir / t.name.removesuffix(".run.mcap")
        for t in targets
    ]


def _refuse_replacing(
    targets: Sequence[Path], csv_targets: Sequence[Path | None], read: Sequence[Path | Input]
) -> None:
    """Every output against every file read, before any work.

    A batch's run may not replace another of its inputs either.
    """
    from evlog.output.atomic import refuse_replacing_inputs
    from evlog.output.run_outputs import RUN_TABLES

    for target, csv_target in zip(targets, csv_targets, strict=True):
        tables = [] if csv_target is None else [csv_target / name for name in RUN_TABLES]
        for path in (target, *tables):
            refuse_replacing_inputs(path, read)


def _process_one(
    source: Path,
    target: Path,
    config: Config,
    csv_target: Path | None,
    read: Sequence[Path | Input],
    *,
    force: bool,
    strict: bool,
    quiet: bool,
) -> None:
    """One recording in this process, with its progress bar and report."""
    from evlog._compile import compile_seconds
    from evlog.pipeline import StrictError, process_recording

    started: list[RunStart] = []

    def start(info: RunStart) -> None:
        started.append(info)
        bar.total = info.total_frames
        if not quiet:
            for line in start_lines(source, info):
                click.echo(line, err=True)

    compiled_before = compile_seconds()
    try:
        with FrameProgress(source.name, enabled=not quiet and sys.stderr.isatty()) as bar:
            summary = process_recording(
                source, target, config, csv_dir=csv_target, force=force,
                strict=strict, progress=bar.update, on_start=start, inputs=read,
            )  # fmt: skip
    except StrictError as err:
        _report_problems(err.summary, started[0].notes if started else ())
        raise
    compiling = compile_seconds() - compiled_before
    _report(summary, quiet=quiet, start=started[0] if started else None, compiling=compiling)


def _process_batch(
    inputs: Sequence[Path],
    targets: Sequence[Path],
    csv_targets: Sequence[Path | None],
    config: Config,
    jobs: int,
    dask_address: str | None,
    dask_timeout: float,
    *,
    force: bool,
    strict: bool,
    quiet: bool,
) -> None:
    """Several recordings (or one on Dask) as jobs; exit 1 when any failed."""
    from evlog.batch import Job, run_jobs

    batch = [
        Job(source, target, csv_target, force=force, strict=strict)
        for source, target, csv_target in zip(inputs, targets, csv_targets, strict=True)
    ]
    results = run_jobs(
        batch,
        config,
        workers=jobs,
        dask_address=dask_address,
        dask_timeout=dask_timeout,
        on_result=lambda result: _report_job(result, quiet=quiet),
    )
    failed = [r for r in results if not r.ok]
    click.echo(f"{len(results) - len(failed)} of {len(results)} recordings processed")
    for result in failed:
        click.echo(f"  failed: {result.error}")
    if failed:
        raise click.exceptions.Exit(1)


def _report_job(result: JobResult, *, quiet: bool) -> None:
    if result.summary is not None:
        _report(result.summary, quiet=quiet)
    else:
        click.echo(f"evlog: error: {result.error}", err=True)
