"""The cells' true classes, an agent's cells, and their wire encoding.

What ``evlog simulate`` writes (``evlog_msgs/msg/GroundTruth``) and ``evlog check`` reads back.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from evlog.measurements import GridGeometry

__all__ = ["CellClass", "decode_runs", "encode_runs", "footprint"]


class CellClass(IntEnum):
    """A cell's true class; the values are the constants of ``GroundTruth.msg``."""

    FREE = 0
    STATIC_HUMAN = 1
    MOBILE_HUMAN = 2
    STATIC_OBJECT = 3
    MOBILE_OBJECT = 4


def footprint(geometry: GridGeometry, x: float, y: float, radius: float) -> list[tuple[int, int]]:
    """The cells ``(row, col)`` of a disc.

    Those whose centre lies in it, and always the cell holding its centre (when that
    is on the grid).
    """
    res = geometry.resolution
    col_lo = max(0, math.floor((x - radius - geometry.origin_x) / res))
    col_hi = min(geometry.cols - 1, math.floor((x + radius - geometry.origin_x) / res))
    row_lo = max(0, math.floor((y - radius - geometry.origin_y) / res))
    row_hi = min(geometry.rows - 1, math.floor((y + radius - geometry.origin_y) / res))
    cells = []
    for row in range(row_lo, row_hi + 1):
        cy = geometry.origin_y + (row + 0.5) * res
        for col in range(col_lo, col_hi + 1):
            cx = geometry.origin_x + (col + 0.5) * res
            if (cx - x) ** 2 + (cy - y) ** 2 <= radius * radius:
                cells.append((row, col))
    centre = geometry.cell_of(x, y)
    if centre is not None and centre not in cells:
        cells.append(centre)
    return cells


def encode_runs(
    classes: NDArray[np.uint8],
) -> tuple[NDArray[np.uint32], NDArray[np.uint32], NDArray[np.uint8]]:
    """The runs of equal non-free class of ``classes`` ``(rows, cols)`` in row-major order.

    Returns ``(starts, lengths, values)``, each ``(k,)``: run ``i`` covers the flat
    indices ``starts[i] .. starts[i] + lengths[i] - 1`` (``row * cols + col``), which
    hold class ``values[i]``; starts increase strictly; cells in no run are free.
    """
    flat = classes.ravel()
    if flat.size == 0:
        empty = np.zeros(0, dtype=np.uint32)
        return empty, empty.copy(), np.zeros(0, dtype=np.uint8)
    boundaries = np.flatnonzero(np.diff(flat)) + 1
    starts = np.concatenate(([0], boundaries))
    lengths = np.diff(np.concatenate((starts, [flat.size])))
    values = flat[starts]
    keep = values != CellClass.FREE
    return (
        starts[keep].astype(np.uint32),
        lengths[keep].astype(np.uint32),
        values[keep].astype(np.uint8),
    )


def decode_runs(
    shape: tuple[int, int],
    starts: NDArray[np.uint32],
    lengths: NDArray[np.uint32],
    values: NDArray[np.uint8],
) -> NDArray[np.uint8]:
    """The ``(rows, cols)`` uint8 class grid that :func:`encode_runs` encoded."""
    flat = np.zeros(shape[0] * shape[1], dtype=np.uint8)
    for start, length, value in zip(
        starts.tolist(), lengths.tolist(), values.tolist(), strict=True
    ):
        flat[start : start + length] = value
    return flat.reshape(shape)
