"""``evlog check``: gate CI on a run meeting its expectations."""

from __future__ import annotations

from pathlib import Path

import click

__all__ = ["check"]


@click.command("check")
@click.argument("run", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "--expect",
    required=True,
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="The expectation file (YAML).",
)
@click.option(
    "--junit",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Also write a JUnit XML report here (replaced if it exists).",
)
@click.option(
    "--recording",
    type=click.Path(exists=True, path_type=Path),
    help="The run's recording, for metrics against its ground truth (default: the "
    "expectation file's recording, or the input's name beside the run).",
)
def check(run: Path, expect: Path, junit: Path | None, recording: Path | None) -> None:
    """Check a run against expectations; exit 1 if any fails.

    Expectations say what the grid shows (the label, decision or a mass range of a
    cell, a world point or a region at a frame, time or stamp; counts of cells) and
    how the run does against the ground truth of its recording (precision and recall
    of the decision per class, detection delay, time for a stopped person to become
    static), with thresholds. With a people key (annotated people: a people topic of
    the recording or a CSV), it reports the share of people labelled mobile, of
    static structure labelled mobile and of control places labelled mobile, which
    expectations can bound. Prints one line per expectation: pass or FAIL, the
    measured value and the threshold.

    \b
    Examples:
      evlog check out/paper.run.mcap --expect sample_data/paper.expect.yaml
      evlog check run.mcap --expect ci.expect.yaml --junit reports/evlog.xml
      evlog check run.mcap --expect ci.expect.yaml --recording recordings/lab.mcap
    """
    from evlog.check import check_run, format_table, write_junit
    from evlog.output.atomic import refuse_replacing_inputs

    if junit is not None:  # refused before the checks, not after them
        refuse_replacing_inputs(junit, [p for p in (run, expect, recording) if p is not None])
    report = check_run(run, expect, recording)
    for note in report.notes:
        click.echo(f"  {note}", err=True)
    click.echo(format_table(report))
    if junit is not None:
        write_junit(report, junit)
    if not report.passed:
        raise click.exceptions.Exit(1)
