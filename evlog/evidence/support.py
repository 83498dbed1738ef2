"""Sensor grids (spec section 2): one simple support function per cell, stored compactly.

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.errors import EvidenceError
from evlog.evidence.focal_sets import OMEGA, OMEGA_SIZE

__all__ = ["SimpleSupportGrid"]


@dataclass(frozen=True, slots=True)
class SimpleSupportGrid:
    """A grid of simple support functions over Omega.

    ``focal``: ``(rows, cols)`` uint8, the Omega bitmask of each cell's focal set
    (H=1, O=2, F=4; 7 = Omega, a vacuous cell). ``mass``: ``(rows, cols)`` float32,
    the mass on that set; Omega gets ``1 - mass``.
    """

    focal: NDArray[np.uint8]
    mass: NDArray[np.float32]

    def __post_init__(self) -> None:
        if self.focal.shape != self.mass.shape or self.focal.ndim != 2:
            raise EvidenceError(
                f"a sensor grid needs focal sets and masses of one 2-D shape, "
                f"got {self.focal.shape} and {self.mass.shape}"
            )

    @classmethod
    def vacuous(cls, shape: tuple[int, int]) -> SimpleSupportGrid:
        """A grid that says nothing: every cell ``m(Omega) = 1``."""
        return cls(np.full(shape, OMEGA, np.uint8), np.zeros(shape, np.float32))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        rows, cols = self.focal.shape
        return rows, cols

    def to_masses(self) -> NDArray[np.float64]:
        """The grid in the interchange layout: ``(rows, cols, 8)`` float64 over Omega."""
        masses = np.zeros((*self.shape, OMEGA_SIZE))
        mass = np.where(self.focal == OMEGA, 0.0, self.mass.astype(np.float64))
        rows, cols = np.indices(self.shape)
        masses[rows, cols, self.focal] = mass
        masses[..., OMEGA] += 1.0 - mass
        return masses
