"""Compiled packing of mass planes into the compact (uint16) cells of ``/evlog/grid``.

The rounding and its bounds: docs/outputs.md#compact-grids-opt-in-lossy.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled

__all__ = ["MASS_SCALE", "pack_grid_uint16", "unpack_grid_uint16"]

MASS_SCALE: Final = 65535
"""The stored integer of mass 1: ``m = q / 65535``."""

_SETS: Final = 8
"""Masses per cell: the filter's focal sets (FILTER_SETS)."""
_THETA: Final = 7
"""Theta's index in FILTER_SETS: where a cell with no positive mass is put."""
_BLOCK: Final = 256
"""Cells per block of :func:`pack_grid_uint16`: its scratch (about 40 KiB) stays in cache."""


@compiled
def pack_grid_uint16(  # noqa: C901, PLR0912, PLR0915 - one compiled kernel
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
    words: NDArray[np.uint16],
    raw: NDArray[np.uint8],
) -> None:
    """Pack the compact cells of ``/evlog/grid``, each mass ``q / 65535`` (:data:`MASS_SCALE`).

    The rounding: a cell's float32 masses (negative or NaN read as 0) normalised by their
    float64 sum, ``s_k = 65535 * m_k / sum(m)``; ``q_k = floor(s_k)``, and the 0 to 7 units
    left go, one each, to the largest remainders (the first in FILTER_SETS order on a
    tie), so that a cell's eight sum to exactly 65535, each within one step of ``s_k``. A
    cell with no positive mass is stored vacuous (all on Theta); the layers are copied
    as the filter computed them, not recomputed from the rounded masses.

    ``planes`` ``(8, n)`` and the readings ``(n,)`` go into ``words`` ``(n, 10)`` and
    ``raw`` ``(n, 20)``, two views of one buffer: masses at bytes 0-15 (uint16),
    label, decision and occupancy at 16-18, byte 19 zero.

    Largest remainder is computed as rounding to nearest (half up: every remainder
    >= 0.5 gets its unit), then the few units too many or too few taken or given
    where the order of remainders says: the same integers as floor-then-largest-
    remainders. The cells go by blocks, one set at a time across the block's cells
    (loops without branches, which the compiler vectorizes: sums, one division per
    cell, floors), then one pass over the cells interleaves the integers and fixes
    up the few cells (about 1 in 10) whose rounded integers do not sum to 65535.
    Each cell's arithmetic is the same float64 operations in the same order as a
    cell-by-cell loop: the same integers, whatever the blocking.
    """
    scale = np.float64(MASS_SCALE)
    n = planes.shape[1]
    total = np.empty(_BLOCK, np.float64)
    factor = np.empty(_BLOCK, np.float64)
    given = np.empty(_BLOCK, np.float64)
    rounded = np.empty((_SETS, _BLOCK), np.uint16)
    remainder = np.empty((_SETS, _BLOCK), np.float64)
    mass = np.empty((_SETS, _BLOCK), np.float64)
    for start in range(0, n, _BLOCK):
        size = min(_BLOCK, n - start)
        # sum(m): in FILTER_SETS order, negative or NaN read as no mass
        for j in range(size):
            total[j] = 0.0
        for k in range(_SETS):
            for j in range(size):
                m = np.float64(planes[k, start + j])
                m = m if m > 0.0 else np.float64(0.0)
                mass[k, j] = m
                total[j] += m
        for j in range(size):
            factor[j] = scale / total[j]  # inf or NaN for a cell without mass: unused
            given[j] = 0.0
        # s_k = 65535 m_k / sum(m) (sums to 65535 up to float64 rounding), rounded
        # half up; the integers kept as float64 (exact) until stored, and their sum
        for k in range(_SETS):
            for j in range(size):
                exact = mass[k, j] * factor[j]
                whole = np.floor(exact)
                part = exact - whole
                up = whole + 1.0 if part >= 0.5 else whole
                rounded[k, j] = np.uint16(up)
                remainder[k, j] = part
                given[j] += up
        for j in range(size):
            i = start + j
            for k in range(_SETS):
                words[i, k] = rounded[k, j]
            raw[i, 16] = label[i]
            raw[i, 17] = decision[i]
            raw[i, 18] = np.uint8(occupancy[i])
            raw[i, 19] = 0
        # the cells whose integers miss 65535 (a cell without mass: NaN)
        for j in range(size):
            if given[j] == scale:
                continue
            i = start + j
            if not (0.0 < total[j] < np.inf):  # no mass at all: vacuous
                for k in range(_SETS):
                    words[i, k] = 0
                words[i, _THETA] = MASS_SCALE
                continue
            # units short: to the largest remainders rounded down, first set on a tie
            # (there are enough: sum(floor(s_k)) >= 65535 - 7); units too many: from
            # the smallest remainders rounded up, last set on a tie
            for _ in range(MASS_SCALE - int(given[j])):
                best, largest = 0, -1.0
                for k in range(_SETS):  # no branches: the remainders are unordered
                    part = remainder[k, j]
                    better = (part > largest) & (part < 0.5)
                    best = k if better else best
                    largest = part if better else largest
                words[i, best] += np.uint16(1)
                remainder[best, j] = 2.0  # not again
            for _ in range(int(given[j]) - MASS_SCALE):
                best, smallest = 0, 2.0
                for k in range(_SETS):
                    part = remainder[k, j]
                    better = (part >= 0.5) & (part <= smallest)
                    best = k if better else best
                    smallest = part if better else smallest
                words[i, best] -= np.uint16(1)
                remainder[best, j] = -1.0  # not again


def unpack_grid_uint16(
    words: NDArray[np.uint16],
    raw: NDArray[np.uint8],
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """The inverse of :func:`pack_grid_uint16`: ``m = float32(q / 65535)``.

    The division is float64's, rounded once to float32. numpy, not a kernel: reading
    a run (``check``, ``export``) needs no numba.
    """
    planes[...] = (words[:, :_SETS].T / np.float64(MASS_SCALE)).astype(np.float32)
    label[...] = raw[:, 16]
    decision[...] = raw[:, 17]
    occupancy[...] = raw[:, 18].view(np.int8)
