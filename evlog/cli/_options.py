"""Command-line values several commands share: cells and points as ``A,B`` pairs."""

from __future__ import annotations

from typing import TypeVar

import click

__all__ = ["cell_pairs", "point_pairs"]

_N = TypeVar("_N", int, float)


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
