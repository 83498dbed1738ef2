"""Sensor grids (spec section 2): one simple support function per cell, stored compactly.

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog.errors import EvidenceError
from evlog.evidence.focal_sets import OMEGA, OMEGA_SIZE

__all__ = ["Bounds", "SimpleSupportGrid", "union_bounds"]

Bounds = tuple[int, int, int, int]
"""``(first row, end row, first col, end col)`` of a grid: a box that holds every cell
not exactly vacuous (every cell outside it is). Empty when ``end row <= first row`` or
``end col <= first col``."""


def union_bounds(a: Bounds, b: Bounds) -> Bounds:
    """The smallest box holding ``a`` and ``b``."""
    if a[1] <= a[0] or a[3] <= a[2]:
        return b
    if b[1] <= b[0] or b[3] <= b[2]:
        return a
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])


class SimpleSupportGrid:
    """A grid of simple support functions over Omega, kept as the box that says something.

    ``focal``: ``(rows, cols)`` uint8, the Omega bitmask of each cell's focal set
    (H=1, O=2, F=4; 7 = Omega, a vacuous cell). ``mass``: ``(rows, cols)`` float32,
    the mass on that set; Omega gets ``1 - mass``. ``bounds``: a box outside which
    every cell is vacuous (``None``: anywhere).

    A sensor model fills only the box it can see (:meth:`in_box`): fusion reads the
    box alone, and the whole grid's arrays are made only when asked for.
    """

    __slots__ = ("_focal", "_mass", "bounds", "box_focal", "box_mass", "shape")

    def __init__(
        self, focal: NDArray[np.uint8], mass: NDArray[np.float32], bounds: Bounds | None = None
    ) -> None:
        if focal.shape != mass.shape or focal.ndim != 2:
            raise EvidenceError(
                f"a sensor grid needs focal sets and masses of one 2-D shape, "
                f"got {focal.shape} and {mass.shape}"
            )
        rows, cols = focal.shape
        self.shape: tuple[int, int] = (rows, cols)
        """``(rows, cols)``."""
        self.bounds: Bounds = (0, rows, 0, cols) if bounds is None else bounds
        """The box outside which every cell is vacuous: ``(first row, end row, first
        col, end col)``."""
        self._focal: NDArray[np.uint8] | None = focal
        self._mass: NDArray[np.float32] | None = mass
        self.box_focal: NDArray[np.uint8] = focal[self._box]
        """The box's focal sets, ``(end row - first row, end col - first col)``."""
        self.box_mass: NDArray[np.float32] = mass[self._box]
        """The box's masses."""

    @classmethod
    def in_box(
        cls,
        shape: tuple[int, int],
        bounds: Bounds,
        focal: NDArray[np.uint8],
        mass: NDArray[np.float32],
    ) -> SimpleSupportGrid:
        """A grid of ``shape`` that says something only in ``bounds``: the box's arrays."""
        first_row, end_row, first_col, end_col = bounds
        size = (max(end_row - first_row, 0), max(end_col - first_col, 0))
        if focal.shape != size or mass.shape != size:
            raise EvidenceError(
                f"a sensor grid's box {bounds} needs arrays of shape {size}, "
                f"got {focal.shape} and {mass.shape}"
            )
        grid = cls.__new__(cls)
        grid.shape = (int(shape[0]), int(shape[1]))
        grid.bounds = bounds
        grid._focal = grid._mass = None
        grid.box_focal, grid.box_mass = focal, mass
        return grid

    @classmethod
    def vacuous(cls, shape: tuple[int, int]) -> SimpleSupportGrid:
        """A grid that says nothing: every cell ``m(Omega) = 1``."""
        empty = (0, 0)
        return cls.in_box(
            shape, (0, 0, 0, 0), np.full(empty, OMEGA, np.uint8), np.zeros(empty, np.float32)
        )

    @property
    def focal(self) -> NDArray[np.uint8]:
        """``(rows, cols)`` the focal set of every cell (made once, when first asked)."""
        if self._focal is None:
            self._focal = np.full(self.shape, OMEGA, np.uint8)
            self._focal[self._box] = self.box_focal
        return self._focal

    @property
    def mass(self) -> NDArray[np.float32]:
        """``(rows, cols)`` the mass on every cell's focal set (made once, when first asked)."""
        if self._mass is None:
            self._mass = np.zeros(self.shape, np.float32)
            self._mass[self._box] = self.box_mass
        return self._mass

    @property
    def _box(self) -> tuple[slice, slice]:
        first_row, end_row, first_col, end_col = self.bounds
        return slice(first_row, end_row), slice(first_col, end_col)

    def to_masses(self) -> NDArray[np.float64]:
        """The grid in the interchange layout: ``(rows, cols, 8)`` float64 over Omega."""
        masses = np.zeros((*self.shape, OMEGA_SIZE))
        mass = np.where(self.focal == OMEGA, 0.0, self.mass.astype(np.float64))
        rows, cols = np.indices(self.shape)
        masses[rows, cols, self.focal] = mass
        masses[..., OMEGA] += 1.0 - mass
        return masses
