"""The ``evlog`` command line: click parses, one typed function per command works.

Errors become exit codes here, once: docs/robustness.md#exit-codes.
"""

from __future__ import annotations

import click

import evlog
from evlog.allocator import keep_large_buffers
from evlog.cli._logging import verbose_option
from evlog.cli.check import check
from evlog.cli.export import export
from evlog.cli.info import info
from evlog.cli.process import process
from evlog.cli.replay import replay_command
from evlog.cli.simulate import simulate_command
from evlog.errors import ConfigError, EvlogError
from evlog.interrupts import Terminated, exit_code, terminate_as_interrupt

__all__ = ["cli", "main"]


class _EvlogGroup(click.Group):
    """A click group that turns evlog's own errors into one clear line."""

    def invoke(self, ctx: click.Context) -> object:
        try:
            with terminate_as_interrupt():
                return super().invoke(ctx)
        except KeyboardInterrupt as err:
            signal = "SIGTERM" if isinstance(err, Terminated) else "SIGINT"
            click.echo(f"\nevlog: interrupted by {signal}: no partial output left behind", err=True)
            ctx.exit(exit_code(err))
        except ConfigError as err:
            click.echo(f"evlog: error: {err}", err=True)
            ctx.exit(2)
        except EvlogError as err:
            click.echo(f"evlog: error: {err}", err=True)
            ctx.exit(1)


def _print_version(ctx: click.Context, _: click.Parameter, asked: bool) -> None:
    """``--version``, which alone reads the package's metadata (``evlog.__version__``)."""
    if asked and not ctx.resilient_parsing:
        click.echo(f"evlog, version {evlog.__version__}")
        ctx.exit()


@click.group(cls=_EvlogGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.option("--version", is_flag=True, expose_value=False, is_eager=True,
              callback=_print_version, help="Show the version and exit.")  # fmt: skip
@verbose_option
def cli() -> None:
    """Evidential occupancy grids from recorded robot logs.

    evlog reads MCAP files and ROS 1 / ROS 2 bags holding depth, human detections,
    sound-source localization and poses; builds a sensor grid per modality for every
    synchronized frame; fuses them; runs the evidential filter of Labourey et al.;
    and writes grids and per-cell belief timelines to MCAP and CSV.

    \b
    Examples:
      evlog info sample_data/paper.mcap
      evlog process sample_data/paper.mcap -o out/paper.run.mcap --csv out/
      evlog -v process rec.mcap -o run.mcap 2> debug.log
    """


# Each command is a module of its own; add new ones here, in the order of --help.
# Every command takes -v as the group does (evlog.cli._logging).
_COMMANDS: list[click.Command] = [
    process,
    replay_command,
    export,
    check,
    info,
    simulate_command,
]
for _command in _COMMANDS:
    cli.add_command(verbose_option(_command))


def main() -> None:
    """Entry point of the ``evlog`` script and of ``python -m evlog``."""
    keep_large_buffers()
    cli(prog_name="evlog")
