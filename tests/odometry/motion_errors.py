"""How far matched poses are from the truth: the errors of their motions over 1 s."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

__all__ = ["motion_errors", "relative"]


def relative(a: FloatArray, b: FloatArray) -> FloatArray:
    """The motion from poses ``a`` to ``b`` (rows of x, y, yaw), in ``a``'s frame."""
    c, s = np.cos(a[:, 2]), np.sin(a[:, 2])
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    turn = np.angle(np.exp(1j * (b[:, 2] - a[:, 2])))
    return np.stack([c * dx + s * dy, -s * dx + c * dy, turn], axis=1)


def motion_errors(
    stamps: NDArray[np.int64], found: FloatArray, truth: FloatArray
) -> tuple[float, float]:
    """Median translation (m) and rotation (deg) error of the motions over 1 s windows.

    ``found`` and ``truth``: poses (rows of x, y, yaw) at ``stamps`` (ns, increasing).
    """
    later = np.searchsorted(stamps, stamps + 1_000_000_000)
    keep = later < stamps.size
    i, j = np.nonzero(keep)[0], later[keep]
    a, b = relative(found[i], found[j]), relative(truth[i], truth[j])
    moved = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    turned = np.degrees(np.abs(np.angle(np.exp(1j * (a[:, 2] - b[:, 2])))))
    return float(np.median(moved)), float(np.median(turned))
