"""Packing mass planes into Grid cells and back, and comparing two estimates."""

from __future__ import annotations

import numpy as np
import pytest

from evlog.output._pack import (
    estimate_difference,
    pack_grid,
    pack_planes,
    unpack_grid,
    unpack_planes,
)
from evlog.output.messages import GRID_CELL, PERCEPTION_CELL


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


def test_estimate_difference() -> None:
    a = np.zeros((8, 10), np.float32)
    b = a.copy()
    b[3, 7] = 0.25
    b[0, 2] = -0.5
    labels_a = np.zeros(10, np.uint8)
    labels_b = labels_a.copy()
    labels_b[[1, 4]] = 16
    assert estimate_difference(a, b, labels_a, labels_b) == (2, 0.5)
    assert estimate_difference(a, a, labels_a, labels_a) == (0, 0.0)


@pytest.mark.parametrize("cells", [1, 15, 16, 17, 1000, 1003])
def test_estimate_difference_matches_numpy_at_every_length(cells: int) -> None:
    """The running maxima are kept in lanes of 16: the tail cells count as well."""
    rng = np.random.default_rng(cells)
    a = rng.random((8, cells)).astype(np.float32)
    b = a + rng.normal(0.0, 0.01, a.shape).astype(np.float32)
    b[rng.integers(8), -1] += 0.75  # the largest difference in the very last cell
    labels_a = rng.integers(0, 4, cells).astype(np.uint8)
    labels_b = rng.integers(0, 4, cells).astype(np.uint8)
    changed, largest = estimate_difference(a, b, labels_a, labels_b)
    assert changed == int(np.count_nonzero(labels_a != labels_b))
    assert largest == float(np.abs(a - b).max())
