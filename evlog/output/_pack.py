"""Compiled packing of mass planes into the interleaved cells of a Grid message.

One pass per grid, GIL released, into a fresh buffer that the writer thread then owns.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled

__all__ = [
    "pack_grid",
    "pack_grid_window",
    "pack_planes",
    "pack_planes_window",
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
def pack_grid_window(
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
    row: int,
    col: int,
    width: int,
    floats: NDArray[np.float32],
    raw: NDArray[np.uint8],
) -> None:
    """:func:`pack_grid` of a window of the grid, row-major.

    ``planes`` ``(8, rows, cols)`` and the readings ``(rows, cols)``: the window's cells,
    ``width`` to a row from ``(row, col)``, go into ``floats`` ``(n, 9)`` and ``raw``
    ``(n, 36)``.
    """
    for r in range(raw.shape[0] // width):
        base = r * width
        for c in range(width):
            i = base + c
            for k in range(8):
                floats[i, k] = planes[k, row + r, col + c]
            raw[i, 32] = label[row + r, col + c]
            raw[i, 33] = decision[row + r, col + c]
            raw[i, 34] = np.uint8(occupancy[row + r, col + c])
            raw[i, 35] = 0


@compiled
def pack_planes_window(
    planes: NDArray[np.float32], row: int, col: int, width: int, cells: NDArray[np.float32]
) -> None:
    """:func:`pack_planes` of a window of ``planes`` ``(k, rows, cols)``.

    The window's cells, ``width`` to a row from ``(row, col)``, into ``cells``
    ``(n, k)``, row-major.
    """
    for r in range(cells.shape[0] // width):
        base = r * width
        for c in range(width):
            for k in range(planes.shape[0]):
                cells[base + c, k] = planes[k, row + r, col + c]


@compiled
def pack_planes(planes: NDArray[np.float32], cells: NDArray[np.float32]) -> None:
    """Interleave ``planes`` ``(k, n)`` into ``cells`` ``(n, k)``."""
    for i in range(planes.shape[1]):
        for k in range(planes.shape[0]):
            cells[i, k] = planes[k, i]


def unpack_grid(
    floats: NDArray[np.float32],
    raw: NDArray[np.uint8],
    planes: NDArray[np.float32],
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """The inverse of :func:`pack_grid`: cells back to planes and readings.

    numpy, not a kernel: reading a run (``check``, ``export``) needs no numba.
    """
    planes[...] = floats[:, :8].T
    label[...] = raw[:, 32]
    decision[...] = raw[:, 33]
    occupancy[...] = raw[:, 34].view(np.int8)


@compiled
def unpack_planes(cells: NDArray[np.float32], planes: NDArray[np.float32]) -> None:
    """The inverse of :func:`pack_planes`: ``cells`` ``(n, k)`` into ``planes`` ``(k, n)``."""
    for i in range(cells.shape[0]):
        for k in range(cells.shape[1]):
            planes[k, i] = cells[i, k]
