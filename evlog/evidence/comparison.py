"""How two estimates of one grid differ: changed labels and the largest mass gap.

What ``evlog replay`` reports per frame (docs/commands.md#evlog-replay), in one compiled pass.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled

__all__ = ["estimate_difference"]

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
