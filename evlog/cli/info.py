"""``evlog info FILE``: what a recording holds and what evlog makes of it."""

from __future__ import annotations

from pathlib import Path

import click

from evlog.errors import ConfigError
from evlog.recording.info import format_summary, summarize
from evlog.recording.options import RecordingOptions
from evlog.recording.roles import Role

__all__ = ["info"]

_ROLES = {f"inputs.{role.value}": role.value for role in Role}


def _inputs(settings: tuple[str, ...]) -> dict[str, str] | None:
    topics: dict[str, str] = {}
    for setting in settings:
        key, sep, value = setting.partition("=")
        if not sep or key not in _ROLES:
            allowed = ", ".join(sorted(_ROLES))
            raise ConfigError(f"--set takes KEY=VALUE with KEY one of {allowed}, got {setting!r}")
        topics[_ROLES[key]] = value
    return topics or None


@click.command("info")
@click.argument("file", type=click.Path(exists=True, path_type=Path))
@click.option(
    "--set",
    "settings",
    multiple=True,
    metavar="inputs.ROLE=TOPIC",
    help="Pick the topic of a role, as the config's inputs section does.",
)
def info(file: Path, settings: tuple[str, ...]) -> None:
    """Show a recording's topics and the role evlog gives each.

    Topics with their types, message counts and time spans; the topic chosen for
    each role (depth, humans, sound, pose, map) and how; the topics evlog ignores,
    and why.

    FILE is an MCAP file, a ROS 1 .bag file or a ROS 2 bag folder. It is only read.

    \b
    Examples:
      evlog info sample_data/paper.mcap
      evlog info run_bag/ --set inputs.depth=/front/scan
    """
    options = RecordingOptions(topics=_inputs(settings))
    click.echo(format_summary(summarize(file, options)))
