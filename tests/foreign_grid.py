"""A Grid window pasted into the run's whole grid as a reader that is not evlog does it.

From the message's own pose, size and fields, and the run's ``grid`` metadata (read
with mcap alone): no code of evlog's reader. The cells outside a window keep ``fill``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from numpy.typing import NDArray

__all__ = ["grid_window", "pasted", "vacuous_cell", "whole_cells", "whole_grid"]


def whole_grid(path: Path) -> dict[str, Any]:
    """The run's full grid: ``rows``, ``cols``, ``resolution``, ``origin``, ``frame_id``."""
    with path.open("rb") as stream:
        metadata = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    grid: dict[str, Any] = json.loads(metadata["evlog"]["grid"])
    return grid


def grid_window(message: Any, whole: dict[str, Any], stride: int) -> tuple[int, int, int, int]:
    """``(row, col, rows, cols)`` of a decoded Grid or OccupancyGrid in the whole grid.

    ``stride``: bytes per cell (a Grid's ``cell_stride``; 1 for an OccupancyGrid).
    """
    if hasattr(message, "info"):  # nav_msgs/OccupancyGrid
        pose, cols, rows = message.info.origin, message.info.width, message.info.height
    else:
        pose, cols = message.pose, message.column_count
        rows = len(message.data) // (stride * cols)
    res = whole["resolution"]
    origin_x, origin_y = whole["origin"]
    col = round((pose.position.x - origin_x) / res)
    row = round((pose.position.y - origin_y) / res)
    assert pose.position.x == origin_x + col * res
    assert pose.position.y == origin_y + row * res
    return row, col, rows, cols


def pasted(values: NDArray[Any], window: tuple[int, int, int, int], whole: dict[str, Any],
           fill: float) -> NDArray[Any]:  # fmt: skip
    """``values`` ``(rows * cols,)`` of a window in a whole grid of ``fill``."""
    row, col, rows, cols = window
    full = np.full((whole["rows"], whole["cols"]), fill, values.dtype)
    full[row : row + rows, col : col + cols] = values.reshape(rows, cols)
    return full


_VACUOUS: dict[str, float] = {"m:Theta": 1.0, "m:Omega": 1.0, "label": 31, "occupancy": -1}
"""A vacuous cell's fields: all mass on Theta (Omega), label Theta, occupancy -1; 0 else."""
_FORMATS = {7: "<f4", 3: "<u2", 1: "u1", 2: "i1"}  # PackedElementField types


def vacuous_cell(message: Any) -> NDArray[np.uint8]:
    """The bytes of a vacuous cell in a decoded Grid's layout, from its own fields."""
    cell = np.zeros(message.cell_stride, np.uint8)
    for field in message.fields:
        value = _VACUOUS.get(field.name, 0)
        if field.type == 3 and value == 1.0:  # uint16 masses: 65535 is mass 1
            value = 65535
        kind = np.dtype(_FORMATS[field.type])
        cell[field.offset : field.offset + kind.itemsize] = np.array([value], kind).view(np.uint8)
    return cell


def whole_cells(message: Any, whole: dict[str, Any]) -> NDArray[np.uint8]:
    """A decoded Grid's cells pasted into the whole grid: ``(rows * cols, cell_stride)``."""
    stride = message.cell_stride
    row, col, rows, cols = grid_window(message, whole, stride)
    full = np.tile(vacuous_cell(message), (whole["rows"], whole["cols"], 1))
    part = np.frombuffer(bytes(message.data), np.uint8).reshape(rows, cols, stride)
    full[row : row + rows, col : col + cols] = part
    return full.reshape(-1, stride)
