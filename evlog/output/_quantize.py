"""Compiled packing of mass planes into the compact (uint16) cells of ``/evlog/grid``.

``output.grid_masses: uint16`` stores each of a cell's eight masses as an integer
``q`` in 0..65535 with ``m = q / 65535`` (:data:`MASS_SCALE`). The integers are made
by largest-remainder rounding, so that a cell's eight always sum to exactly 65535:

- the cell's masses (float32, negative or NaN read as 0) are normalised by their
  float64 sum, ``s_k = 65535 * m_k / sum(m)``, so that ``sum(s_k) = 65535``;
- each ``q_k`` starts as ``floor(s_k)``; the ``65535 - sum(q_k)`` units left (0 to 7)
  go, one each, to the sets with the largest remainders ``s_k - floor(s_k)`` (the
  first in FILTER_SETS order on a tie).

So every stored mass is ``floor(s_k)`` or ``ceil(s_k)``: within one step
(``< 1/65535``) of the normalised mass, which is within ``|sum(m) - 1|`` of the
float32 mass. Decoded masses are >= 0, sum to 1 (exactly, as integers), and none is on
the empty set (it is not one of the eight). A cell with no positive mass (the filter
never makes one) is stored vacuous: all on Theta.

The layers beside the masses (label, decision, occupancy) are copied as the filter
computed them from its exact float32 state, not recomputed from the rounded masses.

Private to :mod:`evlog.output` (:mod:`~evlog.output.grid_layout` packs and unpacks
with it), and tested directly, as compiled kernels are: ``tests/output/test_quantize.py``
checks the invariants above with hypothesis, the integers against an exact rational
reference, and the ties.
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


@compiled
def pack_grid_uint16(  # noqa: C901 - one flat loop over the cells, as a compiled kernel is
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
    words: NDArray[np.uint16],
    raw: NDArray[np.uint8],
) -> None:
    """Pack the compact cells of ``/evlog/grid`` (see the module's rounding).

    ``planes`` ``(8, n)`` and the readings ``(n,)`` go into ``words`` ``(n, 10)`` and
    ``raw`` ``(n, 20)``, two views of one buffer: masses at bytes 0-15 (uint16),
    label, decision and occupancy at 16-18, byte 19 zero.
    """
    scale = np.float64(MASS_SCALE)
    remainder = np.empty(_SETS, np.float64)
    for i in range(planes.shape[1]):
        total = 0.0
        for k in range(_SETS):
            m = float(planes[k, i])
            m = m if m > 0.0 else 0.0  # negative or NaN: no mass
            remainder[k] = m
            total += m
        if not (0.0 < total < np.inf):  # no mass at all: vacuous
            for k in range(_SETS):
                words[i, k] = 0
            words[i, _THETA] = MASS_SCALE
        else:
            # largest remainder, computed as rounding to nearest (half up: every
            # remainder >= 0.5 gets its unit) and then the few units too many or too
            # few taken or given where the order of remainders says; the same integers
            # as floor-then-largest-remainders, at half the cost
            factor = scale / total
            given = 0
            for k in range(_SETS):
                # s_k = 65535 m_k / sum(m): sums to 65535 up to float64 rounding
                exact = remainder[k] * factor
                whole = np.floor(exact)
                left = exact - whole
                rounded = int(whole) + (1 if left >= 0.5 else 0)
                words[i, k] = np.uint16(rounded)
                remainder[k] = left
                given += rounded
            # units short: to the largest remainders rounded down, first set on a tie
            # (there are enough: sum(floor(s_k)) >= 65535 - 7)
            for _ in range(MASS_SCALE - given):
                best, largest = 0, -1.0
                for k in range(_SETS):
                    if largest < remainder[k] < 0.5:
                        best, largest = k, remainder[k]
                words[i, best] += np.uint16(1)
                remainder[best] = 2.0  # not again
            # units too many: from the smallest remainders rounded up, last set on a tie
            for _ in range(given - MASS_SCALE):
                best, smallest = 0, 2.0
                for k in range(_SETS):
                    if 0.5 <= remainder[k] <= smallest:
                        best, smallest = k, remainder[k]
                words[i, best] -= np.uint16(1)
                remainder[best] = -1.0  # not again
        raw[i, 16] = label[i]
        raw[i, 17] = decision[i]
        raw[i, 18] = np.uint8(occupancy[i])
        raw[i, 19] = 0


@compiled
def unpack_grid_uint16(
    words: NDArray[np.uint16],
    raw: NDArray[np.uint8],
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """The inverse of :func:`pack_grid_uint16`: ``m = float32(q / 65535)``.

    The division is float64's, rounded once to float32: numpy's
    ``(q / 65535).astype(np.float32)`` gives the same values.
    """
    scale = np.float64(MASS_SCALE)
    for i in range(planes.shape[1]):
        for k in range(_SETS):
            planes[k, i] = np.float32(np.float64(words[i, k]) / scale)
        label[i] = raw[i, 16]
        decision[i] = raw[i, 17]
        occupancy[i] = np.int8(raw[i, 18])
