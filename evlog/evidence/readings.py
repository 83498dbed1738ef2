"""Reading a cell (spec section 6): belief, plausibility, pignistic probability, label, decision.

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence.focal_sets import (
    HM,
    HS,
    OM,
    OS,
    THETA,
    THETA_F,
    THETA_SIZE,
)

__all__ = [
    "DECISION_MARGIN",
    "LABEL_TIE_TOLERANCE",
    "Decision",
    "belief",
    "decision",
    "max_mass_label",
    "occupancy",
    "pignistic",
    "plausibility",
]

LABEL_TIE_TOLERANCE: Final = 1e-6
"""Masses within this of the largest count as tied for the max-mass label."""
DECISION_MARGIN: Final = 1e-6
"""How much free must exceed human and object, or human object, to win (spec 6)."""


class Decision(IntEnum):
    """The navigation decision of a cell (spec section 6)."""

    UNKNOWN = 0
    HUMAN = 1
    OBJECT = 2
    FREE = 3


def _popcount(mask: int) -> int:
    return mask.bit_count()


def belief(masses: NDArray[np.floating], subset: int) -> NDArray[np.float64]:
    """``bel(A) = sum of m(B)`` over non-empty ``B`` inside ``A``: shape ``(...)``."""
    inside = [b for b in range(1, masses.shape[-1]) if b & ~subset == 0]
    return np.asarray(masses[..., inside].sum(axis=-1), dtype=np.float64)


def plausibility(masses: NDArray[np.floating], subset: int) -> NDArray[np.float64]:
    """``pl(A) = sum of m(B)`` over ``B`` meeting ``A``: shape ``(...)``."""
    meeting = [b for b in range(1, masses.shape[-1]) if b & subset]
    return np.asarray(masses[..., meeting].sum(axis=-1), dtype=np.float64)


def pignistic(masses: NDArray[np.floating], element: int) -> NDArray[np.float64]:
    """``betp(x) = sum of m(B) / |B|`` over ``B`` holding element bit ``element``."""
    holding = [b for b in range(1, masses.shape[-1]) if b & element]
    weights = np.array([1.0 / _popcount(b) for b in holding])
    return np.asarray(masses[..., holding] @ weights, dtype=np.float64)


_LABEL_ORDER: Final = tuple(sorted(range(1, THETA_SIZE), key=lambda b: (_popcount(b), b)))
"""Theta subsets from most to least preferred in a tie: smaller set, then smaller mask."""


def max_mass_label(masses: NDArray[np.floating]) -> NDArray[np.uint8]:
    """The focal set with the largest mass, as a bitmask: shape ``(...)`` uint8.

    Masses within :data:`LABEL_TIE_TOLERANCE` of the largest count as tied; a tie goes
    to the smaller set, then to the smaller bitmask.
    """
    ordered = masses[..., list(_LABEL_ORDER)]
    top = ordered.max(axis=-1, keepdims=True)
    first_tied = np.argmax(ordered >= top - LABEL_TIE_TOLERANCE, axis=-1)
    labels: NDArray[np.uint8] = np.asarray(_LABEL_ORDER, dtype=np.uint8)[first_tied]
    return labels


def _class_probabilities(masses: NDArray[np.floating]) -> NDArray[np.float64]:
    """``(..., 3)``: betp of human (Hs+Hm), object (Os+Om) and free (F)."""
    return np.stack(
        [
            pignistic(masses, HS) + pignistic(masses, HM),
            pignistic(masses, OS) + pignistic(masses, OM),
            pignistic(masses, THETA_F),
        ],
        axis=-1,
    )


def decision(masses: NDArray[np.floating]) -> NDArray[np.uint8]:
    """The navigation decision per cell: a :class:`Decision` value, shape ``(...)``.

    ``UNKNOWN`` where ``m(Theta) > 0.5``; otherwise (spec 1.1) ``FREE`` when free
    exceeds both human and object by more than :data:`DECISION_MARGIN`, else
    ``HUMAN`` when human exceeds object by more than it, else ``OBJECT``: occupied
    space that nothing identifies as a person (a wall's {H,O} splits evenly).
    """
    probabilities = _class_probabilities(masses)
    human, thing, free = probabilities[..., 0], probabilities[..., 1], probabilities[..., 2]
    chosen = np.where(
        human - thing > DECISION_MARGIN, np.uint8(Decision.HUMAN), np.uint8(Decision.OBJECT)
    )
    chosen = np.where(
        (free - human > DECISION_MARGIN) & (free - thing > DECISION_MARGIN),
        np.uint8(Decision.FREE),
        chosen,
    )
    return np.where(masses[..., THETA] > 0.5, np.uint8(Decision.UNKNOWN), chosen)


def occupancy(masses: NDArray[np.floating]) -> NDArray[np.int8]:
    """The ``nav_msgs/OccupancyGrid`` value per cell: 0..100, or -1 (unknown).

    -1 where ``m(Theta) > 0.5``, else ``round(100 (1 - betp(F)))``.
    """
    value = np.rint(100.0 * (1.0 - pignistic(masses, THETA_F)))
    return np.where(masses[..., THETA] > 0.5, -1, value).astype(np.int8)
