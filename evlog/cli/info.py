"""``evlog info FILE``: what a recording holds and what evlog makes of it.

Its work is imported when it runs, so that ``evlog --help`` stays fast.
"""

from __future__ import annotations

from pathlib import Path

import click

from evlog.cli._options import config_options

__all__ = ["info"]


@click.command("info")
@click.argument("file", type=click.Path(exists=True, path_type=Path))
@config_options(
    config_help="A YAML config file, as process takes (its inputs section picks the topics).",
    set_help="Override a config key, as process does (repeatable); e.g. inputs.depth=/front/scan.",
)
def info(file: Path, config_file: Path | None, settings: tuple[str, ...]) -> None:
    """Show a recording's topics and the role evlog gives each.

    Topics with their types, message counts and time spans; the topic chosen for
    each role (depth, humans, sound, pose, map) and how; the topics evlog ignores,
    and why. The roles are found as evlog process would find them with the same
    --config and --set. Exits 1 when it reports a PROBLEM (a role evlog cannot
    fill, or cannot choose for), so that scripts can test a recording first.

    FILE is an MCAP file, a ROS 1 .bag file or a ROS 2 bag folder. It is only read.
    Given an evlog run, info shows the run instead: the recording it was made from,
    its grid, frames, tracked cells and topics.

    \b
    Examples:
      evlog info sample_data/paper.mcap
      evlog info run_bag/ --set inputs.depth=/front/scan
      evlog info field.mcap --config evlog.yaml || echo "field.mcap needs a look"
    """
    from evlog.config import load_config
    from evlog.recording.summary import format_summary, summarize
    from evlog.runs.origin import format_run_summary, run_origin

    config = load_config(config_file, settings)  # checked as process checks it
    origin = run_origin(file)
    if origin is not None:  # a run, not a recording: what it is and where it came from
        from evlog.runs.run_reader import read_run_info

        click.echo(format_run_summary(origin, read_run_info(file)))
        return
    summary = summarize(file, config.recording)
    click.echo(format_summary(summary))
    problems = summary.roles.problems
    if problems:
        roles = ", ".join(problems)
        count = f"{len(problems)} PROBLEM{'s' if len(problems) > 1 else ''}"
        click.echo(f"evlog: {file}: {count} ({roles}): evlog process would not run as is", err=True)
        raise click.exceptions.Exit(1)
