"""The fields a run's grid can give, by name: ``m:``, ``bel:``, ``pl:`` of a set, and the layers."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.errors import ConfigError
from evlog.evidence import FILTER_SETS, theta_name, theta_set

__all__ = [
    "LAYER_FIELDS",
    "MASS_FIELDS",
    "SET_NAMES",
    "check_field",
    "field_values",
]

SET_NAMES: Final = tuple(theta_name(s) for s in FILTER_SETS)
MASS_FIELDS: Final = tuple(f"m:{name}" for name in SET_NAMES)
"""``m:<set>`` of the eight focal sets, in FILTER_SETS order (the run's plane order)."""
LAYER_FIELDS: Final = ("label", "decision", "occupancy")


def _subset(name: str) -> int | None:
    try:
        mask = theta_set(name)
    except ValueError:
        return None
    return mask or None


def check_field(name: str, where: str) -> str:
    """``name`` when a run's grid has it, else a ConfigError naming what is allowed."""
    kind, sep, subset = name.partition(":")
    if not sep and name in LAYER_FIELDS:
        return name
    if kind == "m" and subset in SET_NAMES:
        return name
    if kind in {"bel", "pl"} and _subset(subset) is not None:
        return name
    raise ConfigError(
        f"{where}: {name!r} is not a field of a run's grid: use m:<set> with <set> one of "
        f"{', '.join(SET_NAMES)}; bel:<set> or pl:<set> with any subset of Theta written "
        "canonically (e.g. bel:Hs+Hm, pl:F); or one of label, decision, occupancy"
    )


def field_values(
    name: str,
    masses: NDArray[np.float32],
    layers: Sequence[NDArray[np.generic]],
) -> NDArray[np.generic]:
    """The field ``name`` of one frame, shaped like one plane of ``masses``.

    ``masses``: ``(8, ...)`` float32 planes in FILTER_SETS order (a grid or a few
    cells); ``layers``: the frame's ``label``, ``decision`` and ``occupancy`` of the
    same trailing shape. ``m:`` fields come out float32, ``bel:``/``pl:`` float64
    (sums of the masses), the layers in their own dtype. ``name`` must have passed
    :func:`check_field`.
    """
    kind, _, subset = name.partition(":")
    if kind == "m":
        plane: NDArray[np.generic] = masses[SET_NAMES.index(subset)]
        return plane
    if kind in {"bel", "pl"}:
        mask = _subset(subset)
        assert mask is not None, name
        # bel(A): the focal sets inside A; pl(A): the focal sets meeting A
        chosen = [
            i for i, s in enumerate(FILTER_SETS) if (s & ~mask == 0 if kind == "bel" else s & mask)
        ]
        summed: NDArray[np.generic] = masses[chosen].sum(axis=0, dtype=np.float64)
        return summed
    layer: NDArray[np.generic] = layers[LAYER_FIELDS.index(name)]
    return layer
