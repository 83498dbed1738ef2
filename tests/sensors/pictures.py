"""Sensor grids drawn as pictures, for expectations worked out by hand.

A picture is the grid as seen on a map: the top line is the highest row (largest
y), the left column is column 0 (smallest x). One symbol per cell, separated by
spaces:

====  ==========================================  ===============
sym   focal set                                    mass
====  ==========================================  ===============
``.`` Omega (vacuous)                              0
``R`` Omega: the sensor's own cell (a reminder)    0
``F`` F                                            free mass
``X`` {H,O}                                        occupied mass
``H`` H                                            human mass
====  ==========================================  ===============
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import SimpleSupportGrid
from evlog.evidence.focal_sets import OMEGA, F, H, O

__all__ = ["assert_grid", "focal_of", "picture_of"]

_FOCAL = {".": OMEGA, "R": OMEGA, "F": F, "X": H | O, "H": H}
_SYMBOL = {OMEGA: ".", F: "F", H | O: "X", H: "H"}


def focal_of(picture: str) -> NDArray[np.uint8]:
    """The ``(rows, cols)`` uint8 focal bitmasks a picture draws (row 0 = last line)."""
    lines = [line.split() for line in picture.strip().splitlines()]
    return np.array([[_FOCAL[s] for s in line] for line in reversed(lines)], dtype=np.uint8)


def picture_of(focal: NDArray[np.uint8]) -> str:
    """The picture of a grid of focal bitmasks (for readable failure messages)."""
    return "\n".join(" ".join(_SYMBOL.get(int(f), "?") for f in row) for row in focal[::-1])


def assert_grid(
    grid: SimpleSupportGrid,
    picture: str,
    *,
    free: float = 0.9,
    occupied: float = 0.9,
    human: float = 0.9,
) -> None:
    """The grid's focal sets are the picture's, each with its model's mass."""
    expected = focal_of(picture)
    assert grid.shape == expected.shape
    assert np.array_equal(grid.focal, expected), (
        f"\nexpected:\n{picture_of(expected)}\ngot:\n{picture_of(grid.focal)}"
    )
    mass_of = {OMEGA: 0.0, F: free, H | O: occupied, H: human}
    masses = np.vectorize(lambda f: mass_of[int(f)])(expected).astype(np.float32)
    np.testing.assert_array_equal(grid.mass, masses)
