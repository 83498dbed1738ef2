"""Records in time order, and the one nearest a stamp (ground truth frames, annotations)."""

from __future__ import annotations

import bisect
from typing import TYPE_CHECKING, Protocol, TypeVar

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["Stamped", "nearest"]


class Stamped(Protocol):
    """Anything with a stamp in integer nanoseconds."""

    @property
    def stamp_ns(self) -> int:
        """The stamp, ns."""


T = TypeVar("T", bound=Stamped)


def nearest(items: Sequence[T], stamp_ns: int, tolerance_s: float) -> T | None:
    """The item of ``items`` (in stamp order) nearest ``stamp_ns`` within ``tolerance_s``.

    None when none is that near; of two as near, the earlier.
    """
    i = bisect.bisect_left(items, stamp_ns, key=lambda item: item.stamp_ns)
    nearby = [items[j] for j in (i - 1, i) if 0 <= j < len(items)]
    best = min(nearby, key=lambda item: abs(item.stamp_ns - stamp_ns), default=None)
    if best is None or abs(best.stamp_ns - stamp_ns) > tolerance_s * 1e9:
        return None
    return best
