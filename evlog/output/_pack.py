"""Compiled packing of mass planes into the interleaved cells of a Grid message.

The filter keeps one plane per focal set (vectorized kernels want that); a
``foxglove_msgs/Grid`` wants each cell's fields side by side. One pass per grid,
GIL released, into a fresh buffer that the writer thread then owns.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled

__all__ = [
    "estimate_difference",
    "pack_grid",
    "pack_planes",
    "unpack_grid",
    "unpack_planes",
]


@compiled
def pack_grid(
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
    floats: NDArray[np.float32],
    raw: NDArray[np.uint8],
) -> None:
    """Pack the cells of ``/evlog/grid``.

    ``planes`` ``(8, n)`` and the readings ``(n,)`` go into ``floats`` ``(n, 9)`` and
    ``raw`` ``(n, 36)``, two views of one buffer: masses at bytes 0-31, label,
    decision and occupancy at 32-34, byte 35 zero.
    """
    for i in range(planes.shape[1]):
        for k in range(8):
            floats[i, k] = planes[k, i]
        raw[i, 32] = label[i]
        raw[i, 33] = decision[i]
        raw[i, 34] = np.uint8(occupancy[i])
        raw[i, 35] = 0


@compiled
def pack_planes(planes: NDArray[np.float32], cells: NDArray[np.float32]) -> None:
    """Interleave ``planes`` ``(k, n)`` into ``cells`` ``(n, k)``."""
    for i in range(planes.shape[1]):
        for k in range(planes.shape[0]):
            cells[i, k] = planes[k, i]


@compiled
def unpack_grid(
    floats: NDArray[np.float32],
    raw: NDArray[np.uint8],
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """The inverse of :func:`pack_grid`: cells back to planes and readings."""
    for i in range(planes.shape[1]):
        for k in range(8):
            planes[k, i] = floats[i, k]
        label[i] = raw[i, 32]
        decision[i] = raw[i, 33]
        occupancy[i] = np.int8(raw[i, 34])


@compiled
def unpack_planes(cells: NDArray[np.float32], planes: NDArray[np.float32]) -> None:
    """The inverse of :func:`pack_planes`: ``cells`` ``(n, k)`` into ``planes`` ``(k, n)``."""
    for i in range(cells.shape[0]):
        for k in range(cells.shape[1]):
            planes[k, i] = cells[i, k]


_LANES = 16
"""Running maxima kept side by side, so that the largest difference vectorizes."""


@compiled
def estimate_difference(
    a: NDArray[np.float32],
    b: NDArray[np.float32],
    label_a: NDArray[np.uint8],
    label_b: NDArray[np.uint8],
) -> tuple[int, float]:
    """Cells whose label differs, and the largest mass difference, of two estimates.

    ``a``, ``b``: ``(k, n)`` mass planes; ``label_a``, ``label_b``: ``(n,)``.
    """
    changed = 0
    for i in range(label_a.shape[0]):
        changed += 1 if label_a[i] != label_b[i] else 0
    lanes = np.zeros(_LANES, np.float32)
    n = a.shape[1]
    whole = n - n % _LANES
    for k in range(a.shape[0]):
        row_a = a[k]
        row_b = b[k]
        for i in range(0, whole, _LANES):
            for j in range(_LANES):
                gap = abs(row_a[i + j] - row_b[i + j])
                lanes[j] = gap if gap > lanes[j] else lanes[j]
        for i in range(whole, n):
            gap = abs(row_a[i] - row_b[i])
            lanes[0] = gap if gap > lanes[0] else lanes[0]
    largest = np.float32(0.0)
    for j in range(_LANES):
        largest = lanes[j] if lanes[j] > largest else largest
    return changed, float(largest)
