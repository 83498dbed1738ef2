"""No-return readings (``+inf``, beyond ``range_max``): open space or dropouts.

The rule of ``video.inf_is: auto`` and its counts; see docs/recordings.md, "+inf:
open space or dropouts".
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Final, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from evlog.recording.depth import BeamReading

__all__ = [
    "DROPOUT_WINDOW_DEG",
    "EDGE_DEG",
    "HISTORY_S",
    "HISTORY_SHARE",
    "INF_IS",
    "NEAR_RANGE_MAX",
    "DropoutCounts",
    "DropoutRule",
    "InfIs",
    "dropout_report",
    "log_dropouts",
    "readings_record",
]

_log = logging.getLogger(__name__)

InfIs = Literal["auto", "no_return", "invalid"]
INF_IS: Final = get_args(InfIs)
"""What a no-return reading may be taken for (config ``video.inf_is``)."""

DROPOUT_WINDOW_DEG = 5.0
"""A run of no-return beams at most this wide, between two returns, is a dropout."""

NEAR_RANGE_MAX = 0.9
"""Returns beyond this share of ``range_max`` do not make their neighbours dropouts."""

EDGE_DEG = 10.0
"""Two returns whose segment lies within this of either beam are a depth edge."""

HISTORY_S = 10.0
"""Time constant, seconds, of a fixed sensor's per-bearing share of returns."""

HISTORY_SHARE = 0.5
"""A fixed sensor's bearing that returned in at least this share of its history
takes a no-return reading for a dropout."""

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]


@dataclass(slots=True)
class DropoutCounts:
    """A depth topic's no-return readings over a run, and those taken for dropouts."""

    no_return: int = 0
    """Readings ``+inf`` or beyond ``range_max`` (NaN too, with ``video.nan_is: no_return``)."""
    dropouts: int = 0
    """Of :attr:`no_return`, those taken for dropouts (unknown)."""
    by_neighbours: int = 0
    """Of :attr:`dropouts`, those between returns within :data:`DROPOUT_WINDOW_DEG`."""
    by_history: int = 0
    """Of :attr:`dropouts`, those only a fixed sensor's history made dropouts."""
    moving: bool = False
    """The sensor moves: with ``auto``, its no-return readings are open space."""

    def record(self) -> dict[str, int]:
        """The counts as a plain mapping (for the run's metadata)."""
        return {
            "no_return": self.no_return,
            "dropouts": self.dropouts,
            "by_neighbours": self.by_neighbours,
            "by_history": self.by_history,
        }


def _fill_gaps(
    no_return: BoolArray, near: BoolArray, beams: BeamReading, width: int, *, wraps: bool
) -> FloatArray:
    """Per beam, the range a short gap's no-return beam takes, NaN for every other beam.

    A gap is a run of at most ``width`` beams that are not ``near`` with a ``near``
    beam on each side. Its ``no_return`` beams take the range at which they meet
    the segment between the two returns' end points: the surface the returns lie
    on, taken as flat over the gap; at a depth edge, -1 (unknown). ``wraps``: the
    scan covers a full turn, its last beam neighbours its first.
    """
    n = no_return.size
    fill = np.full(n, np.nan)
    if not near.any() or width < 1:
        return fill
    hits = np.flatnonzero(near)
    if wraps:
        # the gap after each return, the last one wrapping round to the first
        following = np.append(hits[1:], hits[0] + n)
    else:
        following = hits[1:]
        hits = hits[:-1]
    gaps = following - hits - 1
    short = (gaps >= 1) & (gaps <= width)
    left, right = hits[short], following[short] % n
    if left.size == 0:
        return fill
    angles, ranges = beams.angles, beams.ranges
    turn = np.where(following[short] >= n, math.tau, 0.0)  # a gap across the wrap
    first, last = angles[left], angles[right] + turn
    r1, r2 = ranges[left], ranges[right]
    # a depth edge (the segment within EDGE_DEG of either beam, as laser_filters'
    # ScanShadowsFilter tells veiling points): the dropout lies on neither surface
    dx, dy = r2 * np.cos(last - first) - r1, r2 * np.sin(last - first)
    length = np.hypot(dx, dy)
    along_first = np.abs(dx) / length
    along_last = np.abs(dx * np.cos(last - first) + dy * np.sin(last - first)) / length
    edge = np.maximum(along_first, along_last) > math.cos(math.radians(EDGE_DEG))
    for k in range(int(gaps[short].max())):
        inside = gaps[short] > k
        beam = (left[inside] + 1 + k) % n
        theta = angles[beam] + np.where(beam < left[inside], math.tau, 0.0)
        a, b = first[inside], last[inside]
        # the polar equation of the line through (r1, a) and (r2, b), at bearing theta
        on_segment = (
            r1[inside]
            * r2[inside]
            * np.sin(b - a)
            / (r1[inside] * np.sin(theta - a) + r2[inside] * np.sin(b - theta))
        )
        fill[beam] = np.where(edge[inside], -1.0, on_segment)
    fill[~no_return] = np.nan
    return fill


@dataclass(slots=True)
class _History:
    """A fixed sensor's share of returns per beam, for one beam layout."""

    layout: tuple[int, float, float]
    share: NDArray[np.float64]
    seen: int = 0
    last_ns: int = 0


@dataclass(slots=True)
class DropoutRule:
    """``video.inf_is``, applied scan by scan to one run's depth topics.

    ``auto``: from a fixed sensor (``fixed``), a no-return beam is a dropout when
    the beams around it, over at most :data:`DROPOUT_WINDOW_DEG`, end in returns on
    both sides, or when its bearing returned in at least :data:`HISTORY_SHARE` of
    its past (a running mean over about :data:`HISTORY_S` seconds). Every other
    no-return beam, and every one from a moving sensor, is open space (REP 117:
    free up to the range). ``no_return``: every one is open space; ``invalid``: every one is
    unknown (costmap_2d's ``inf_is_valid: false``).
    """

    inf_is: InfIs
    fixed: bool
    counts: dict[str, DropoutCounts] = field(default_factory=dict)
    _history: dict[str, _History] = field(default_factory=dict)

    def apply(self, topic: str, beams: BeamReading, *, binned: bool = False) -> BeamReading:
        """``beams`` with the no-return readings taken for dropouts replaced.

        A dropout between returns takes the range of the surface they lie on
        (:func:`_fill_gaps`); one found by a fixed sensor's history, or by
        ``invalid``, becomes NaN: its cells stay unknown. ``binned``: the beams are
        a planar cloud's bins, whose short gaps between returns are the binning's
        (points seen from the robot's origin, not the sensor's), filled however
        the sensor moves.
        """
        ranges = beams.ranges
        with np.errstate(invalid="ignore"):
            no_return = ranges > beams.range_max
            hit = (ranges >= beams.range_min) & ~no_return
        counts = self.counts.get(topic)
        if counts is None:
            counts = self.counts[topic] = DropoutCounts()
            _log.debug("%s: video.inf_is: %s; %s", topic, self.inf_is, self.rule())
        found = int(no_return.sum())
        counts.no_return += found
        # a moving sensor's dropout clears a wall once, from one place: open space
        counts.moving = not self.fixed and not binned
        if self.inf_is == "no_return" or (self.inf_is == "auto" and counts.moving):
            return beams
        if self.inf_is == "invalid":
            replaced = np.where(no_return, np.nan, ranges)
        else:
            replaced = self._auto(topic, beams, no_return, hit, counts)
        kept = (replaced == ranges) | (np.isnan(replaced) & np.isnan(ranges))
        lost = int((~kept).sum())
        if lost == 0:
            return beams
        counts.dropouts += lost
        return replace(beams, ranges=replaced)

    def rule(self) -> str:
        """The rule in force, in words (for the debug log)."""
        if self.inf_is == "no_return":
            return "every no-return reading is open space, free up to range_max"
        if self.inf_is == "invalid":
            return "every no-return reading is unknown"
        if not self.fixed:
            return "a moving sensor's no-return readings are open space, free up to range_max"
        rule = (
            f"a no-return run of at most {DROPOUT_WINDOW_DEG:g} deg between returns nearer "
            f"than {NEAR_RANGE_MAX:g} x range_max is a dropout, on the segment between them "
            f"(unknown at a depth edge, the segment within {EDGE_DEG:g} deg of a beam)"
        )
        if self.fixed:
            rule += (
                f"; a fixed sensor's no-return beam whose bearing returned in at least "
                f"{HISTORY_SHARE:g} of the last {HISTORY_S:g} s is a dropout, unknown"
            )
        return rule + "; the rest is open space"

    def _auto(
        self,
        topic: str,
        beams: BeamReading,
        no_return: BoolArray,
        hit: BoolArray,
        counts: DropoutCounts,
    ) -> FloatArray:
        """The ranges with the dropouts of ``video.inf_is: auto`` replaced."""
        angles, ranges = beams.angles, beams.ranges
        step = float(np.median(np.diff(angles))) if angles.size > 1 else math.tau
        width = math.floor(math.radians(DROPOUT_WINDOW_DEG) / step + 1e-9)
        # a scan whose beams cover a whole turn: the last beam neighbours the first
        wraps = angles.size > 1 and float(angles[-1] - angles[0]) + 1.5 * step >= math.tau
        # a return near range_max says the surface may lie just beyond it: no dropout
        with np.errstate(invalid="ignore"):
            near = hit & (ranges < NEAR_RANGE_MAX * beams.range_max)
        fill = _fill_gaps(no_return, near, beams, width, wraps=wraps)
        between = ~np.isnan(fill)
        counts.by_neighbours += int(between.sum())
        replaced = np.where(between, np.where(fill < 0, np.nan, fill), ranges)
        if not self.fixed:
            return replaced
        usual = self._usual_returns(topic, beams, hit)
        by_history = usual & no_return & ~between
        counts.by_history += int(by_history.sum())
        return np.where(by_history, np.nan, replaced)

    def _usual_returns(self, topic: str, beams: BeamReading, hit: BoolArray) -> BoolArray:
        """The beams that returned in :data:`HISTORY_SHARE` of the past; learn this scan."""
        angles = beams.angles
        layout = (angles.size, round(float(angles[0]), 6), round(float(angles[-1]), 6))
        history = self._history.get(topic)
        if history is None or history.layout != layout:
            history = _History(layout, np.zeros(angles.size))
            self._history[topic] = history
        usual = (
            history.share >= HISTORY_SHARE if history.seen else np.zeros(angles.size, dtype=bool)
        )
        # a running mean at first, then an exponential one over HISTORY_S seconds
        elapsed = max(beams.stamp_ns - history.last_ns, 0) * 1e-9 if history.seen else 0.0
        weight = max(1.0 / (history.seen + 1), -math.expm1(-elapsed / HISTORY_S))
        history.share += weight * (hit - history.share)
        history.seen += 1
        history.last_ns = beams.stamp_ns
        return usual


def dropout_report(topic: str, beams: int, counts: DropoutCounts, inf_is: str) -> str | None:
    """A line for the closing report on ``topic``'s no-return readings, or None when none."""
    if counts.no_return == 0 or beams == 0:
        return None
    share = (
        f"{topic}: {100 * counts.no_return / beams:.1f} % of the {beams} beams are "
        "+inf or beyond range_max"
    )
    if inf_is == "no_return":
        return f"{share}, taken as no return (video.inf_is: no_return): free up to range_max"
    if inf_is == "invalid":
        return f"{share}, taken as invalid (video.inf_is: invalid): their cells stay unknown"
    if counts.moving:
        return (
            f"{share}, taken as no return (video.inf_is: auto, and the sensor moves, so "
            "a dropout clears a wall once): free up to range_max"
        )
    taken = 100 * counts.dropouts / counts.no_return
    how = (
        f"{counts.by_neighbours} between returns within {DROPOUT_WINDOW_DEG:g} deg, "
        "put on the segment between them, unknown at a depth edge"
    )
    if counts.by_history:
        how += f"; {counts.by_history} at bearings that usually return, unknown"
    return (
        f"{share}; video.inf_is: auto took {taken:.1f} % of them for dropouts ({how}); "
        "the rest is open space, free up to range_max"
    )


def readings_record(counts: Mapping[str, DropoutCounts], inf_is: str) -> dict[str, str]:
    """The run's ``evlog.readings`` metadata: ``depth`` as JSON, per topic its counts."""
    depth = {topic: {"inf_is": inf_is, **c.record()} for topic, c in sorted(counts.items())}
    return {"depth": json.dumps(depth)} if depth else {}


def log_dropouts(counts: Mapping[str, DropoutCounts]) -> None:
    """A debug line per depth topic: its no-return readings and the dropouts found."""
    for topic, c in sorted(counts.items()):
        _log.debug(
            "%s: %d no-return readings, %d taken for dropouts (%d between returns, %d by "
            "the bearing's history)",
            topic, c.no_return, c.dropouts, c.by_neighbours, c.by_history,
        )  # fmt: skip
