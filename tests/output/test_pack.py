"""Packing mass planes into Grid cells and back (:mod:`evlog.output._pack`).

The compiled kernels are tested directly, as their module says: random cells round-trip
bit for bit through the layouts the messages declare.
"""

from __future__ import annotations

import numpy as np

from evlog.output._pack import (
    pack_grid,
    pack_planes,
    unpack_grid,
    unpack_planes,
)
from evlog.output.run_messages import GRID_CELL, PERCEPTION_CELL


def test_grid_cells_round_trip() -> None:
    rng = np.random.default_rng(0)
    n = 1000
    planes = rng.random((8, n)).astype(np.float32)
    label = rng.integers(0, 32, n).astype(np.uint8)
    decision = rng.integers(0, 4, n).astype(np.uint8)
    occupancy = rng.integers(-1, 101, n).astype(np.int8)
    cells = np.empty(n, GRID_CELL)
    floats, raw = cells.view(np.float32).reshape(n, -1), cells.view(np.uint8).reshape(n, -1)
    pack_grid(planes, label, decision, occupancy, floats, raw)
    np.testing.assert_array_equal(cells["masses"], planes.T)
    np.testing.assert_array_equal(cells["label"], label)
    np.testing.assert_array_equal(cells["occupancy"], occupancy)
    assert (cells["pad"] == 0).all()
    back = (
        np.empty_like(planes),
        np.empty_like(label),
        np.empty_like(decision),
        np.empty_like(occupancy),
    )
    unpack_grid(floats, raw, *back)
    for original, unpacked in zip((planes, label, decision, occupancy), back, strict=True):
        np.testing.assert_array_equal(original, unpacked)


def test_perception_cells_round_trip() -> None:
    planes = np.random.default_rng(1).random((4, 500)).astype(np.float32)
    cells = np.empty(500, PERCEPTION_CELL)
    pack_planes(planes, cells.view(np.float32).reshape(500, -1))
    np.testing.assert_array_equal(cells["masses"], planes.T)
    back = np.empty_like(planes)
    unpack_planes(cells.view(np.float32).reshape(500, -1), back)
    np.testing.assert_array_equal(back, planes)
