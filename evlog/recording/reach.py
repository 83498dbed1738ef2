"""How far the depth sensor's returns reach over a recording: a high percentile of them.

The margin of a grid chosen from the trajectory: docs/recordings.md, "Grids".
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

__all__ = ["REACH_PERCENTILE", "REACH_STEP_NS", "ReachHistogram"]

REACH_PERCENTILE: Final = 99.0
"""The share of finite returns, in percent, that lie within the reach."""
REACH_STEP_NS: Final = 50_000_000
"""Nanoseconds of log time: depth messages closer than this to the last one read are
not read (a 40 Hz laser is read at 20 Hz)."""
BIN_M: Final = 0.01
"""Metres per bin of the histogram of returns."""
_BINS: Final = 100_000
"""Bins: returns beyond 1 km fall into the last one."""


class ReachHistogram:
    """A histogram of the finite returns' ranges, in bins of :data:`BIN_M` (memory bounded)."""

    def __init__(self) -> None:
        self.counts: NDArray[np.int64] = np.zeros(1, np.int64)
        self.returns = 0
        """Finite returns counted."""

    def add(self, ranges: NDArray[np.floating], range_min: float, range_max: float) -> None:
        """Count the returns of one message: finite, within ``range_min``..``range_max``."""
        with np.errstate(invalid="ignore"):
            kept = ranges[np.isfinite(ranges) & (ranges >= range_min) & (ranges <= range_max)]
        if kept.size == 0:
            return
        bins = np.minimum((kept / BIN_M).astype(np.int64), _BINS - 1)
        counts = np.bincount(bins)
        if counts.size > self.counts.size:
            counts[: self.counts.size] += self.counts
            self.counts = counts
        else:
            self.counts[: counts.size] += counts
        self.returns += int(kept.size)

    def reach(self, percentile: float = REACH_PERCENTILE) -> float | None:
        """The range within which ``percentile`` % of the returns lie, in metres.

        The upper edge of that range's bin; None with no return.
        """
        if self.returns == 0:
            return None
        cumulative = np.cumsum(self.counts)
        index = int(np.searchsorted(cumulative, self.returns * percentile / 100.0))
        return round((index + 1) * BIN_M, 9)
