"""Compiled packing of mass planes into the interleaved cells of a Grid message.

The filter keeps one plane per focal set (vectorized kernels want that); a
``foxglove_msgs/Grid`` wants each cell's fields side by side. One pass per grid,
GIL released, into a fresh buffer that the writer thread then owns.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["pack_grid", "pack_planes"]

_F = TypeVar("_F", bound=Callable[..., object])


def _compiled(function: _F) -> _F:
    return cast(_F, numba.njit(cache=True, nogil=True)(function))


@_compiled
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


@_compiled
def pack_planes(planes: NDArray[np.float32], cells: NDArray[np.float32]) -> None:
    """Interleave ``planes`` ``(k, n)`` into ``cells`` ``(n, k)``."""
    for i in range(planes.shape[1]):
        for k in range(planes.shape[0]):
            cells[i, k] = planes[k, i]
