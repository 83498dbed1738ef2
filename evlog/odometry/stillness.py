"""Whether a sensor stands still, from its scans alone: beam-by-beam agreement over time.

The rule and its measured figures: docs/recordings.md#a-moving-sensor-with-no-pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["StillnessTest", "beams_agree"]

FloatArray = NDArray[np.float64]

LAGS_S = (1.0, 10.0, 30.0)
"""Each compared scan is compared with the scans this long before it (seconds)."""
TOLERANCE_M = 0.05
TOLERANCE_SHARE = 0.02
"""Two ranges of a beam agree when they differ by at most 5 cm + 2 % of the range."""
AGREEING = 0.4
"""A comparison disagrees with a fixed sensor when fewer than this share of the beams
that return in both scans agree."""
DISAGREEING = 3
"""The sensor moves once this many comparisons disagree."""
MIN_BEAMS = 10
"""A comparison needs this many beams returning in both scans; fewer tell nothing."""


def beams_agree(
    earlier: FloatArray, later: FloatArray, range_min: float, range_max: float
) -> float | None:
    """The share of the beams returning in both scans whose ranges agree; None: too few.

    The scans have the same beams (same count, same bearings); a return is a finite
    range in ``[range_min, range_max)``.
    """
    with np.errstate(invalid="ignore"):
        both = (
            np.isfinite(earlier)
            & np.isfinite(later)
            & (earlier >= range_min)
            & (later >= range_min)
            & (earlier < range_max)
            & (later < range_max)
        )
    if int(both.sum()) < MIN_BEAMS:
        return None
    a, b = earlier[both], later[both]
    return float((np.abs(a - b) <= TOLERANCE_M + TOLERANCE_SHARE * a).mean())


@dataclass(slots=True)
class _Kept:
    stamp_ns: int
    ranges: FloatArray
    range_min: float
    range_max: float


@dataclass(slots=True)
class StillnessTest:
    """Feed scans in stamp order; :attr:`moves` once enough comparisons disagree.

    One scan per second of header time is compared, beam by beam, with the scans
    :data:`LAGS_S` before it. People walking around a fixed sensor change the few
    beams their legs cross; walls and furniture hold the others, so most beams agree.
    A moving sensor sees every surface that is not parallel to its motion move, or all
    of them turn. A scan with another beam count than the first's is not compared.
    """

    compared: int = 0
    """Comparisons made."""
    disagreed: int = 0
    """Comparisons in which fewer than :data:`AGREEING` of the beams agreed."""
    lowest: float = math.inf
    """The lowest share of agreeing beams of any comparison."""
    _kept: list[_Kept] = field(default_factory=list)
    _next_ns: int | None = None

    @property
    def moves(self) -> bool:
        """Whether the scans so far disagree with a fixed sensor."""
        return self.disagreed >= DISAGREEING

    def feed(self, stamp_ns: int, ranges: FloatArray, range_min: float, range_max: float) -> None:
        """Take one scan (``ranges`` in beam order)."""
        if self._next_ns is not None and stamp_ns < self._next_ns:
            return
        if self._kept and ranges.shape != self._kept[0].ranges.shape:
            return
        self._next_ns = stamp_ns + 1_000_000_000
        for lag in LAGS_S:
            before = self._at(stamp_ns - round(lag * 1e9))
            if before is None:
                continue
            share = beams_agree(
                before.ranges, ranges, max(range_min, before.range_min),
                min(range_max, before.range_max),
            )  # fmt: skip
            if share is None:
                continue
            self.compared += 1
            self.lowest = min(self.lowest, share)
            self.disagreed += share < AGREEING
        self._kept.append(_Kept(stamp_ns, ranges, range_min, range_max))
        horizon = stamp_ns - round(max(LAGS_S) * 1e9) - 1_000_000_000
        while self._kept and self._kept[0].stamp_ns < horizon:
            self._kept.pop(0)

    def _at(self, stamp_ns: int) -> _Kept | None:
        """The kept scan nearest ``stamp_ns``, if within half a second of it."""
        if not self._kept:
            return None
        nearest = min(self._kept, key=lambda kept: abs(kept.stamp_ns - stamp_ns))
        return nearest if abs(nearest.stamp_ns - stamp_ns) <= 500_000_000 else None
