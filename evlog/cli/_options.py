"""Command-line options and values several commands share: ``--config``, ``--set``, cells."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import click

__all__ = ["cell_pairs", "config_options", "point_pairs"]

_N = TypeVar("_N", int, float)
_F = TypeVar("_F", bound=Callable[..., object])


def config_options(
    config_help: str = "A YAML config file.", set_help: str = "Override a config key (repeatable)."
) -> Callable[[_F], _F]:
    """``--config FILE`` (as ``config_file``) and ``--set KEY=VALUE`` (as ``settings``)."""
    config = click.option(
        "--config",
        "config_file",
        type=click.Path(exists=True, dir_okay=False, path_type=Path),
        help=config_help,
    )
    settings = click.option("--set", "settings", multiple=True, metavar="KEY=VALUE", help=set_help)

    def decorate(command: _F) -> _F:
        return config(settings(command))

    return decorate


def _pairs(values: tuple[str, ...], option: str, kind: type[_N], name: str) -> list[tuple[_N, _N]]:
    pairs = []
    for value in values:
        parts = value.split(",")
        try:
            if len(parts) != 2:
                raise ValueError(value)
            pairs.append((kind(parts[0]), kind(parts[1])))
        except ValueError:
            raise click.BadParameter(f"{value!r} is not {name}", param_hint=option) from None
    return pairs


def cell_pairs(values: tuple[str, ...], option: str = "--cell") -> list[tuple[int, int]]:
    """``('36,28', ...)`` -> ``[(36, 28), ...]``; a usage error names the bad value."""
    return _pairs(values, option, int, "ROW,COL")


def point_pairs(values: tuple[str, ...], option: str = "--point") -> list[tuple[float, float]]:
    """``('1.5,-2', ...)`` -> ``[(1.5, -2.0), ...]``; a usage error names the bad value."""
    return _pairs(values, option, float, "X,Y")
