"""The depth grid of evenly spaced beams without trigonometry per cell (spec section 2).

The same verdicts as :func:`~evlog.sensors._depth_kernel.depth_window`, bit for bit, from
cross products with the beams' arc edges; how, and why it is exact:
docs/architecture.md#the-depth-grid-of-evenly-spaced-beams.
"""

from __future__ import annotations

import math
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled
from evlog.sensors._depth_kernel import beam_of, index_constants, inline

__all__ = ["ANGLE_BAND", "RANGE_BAND", "depth_window_even"]

ANGLE_BAND: Final = 1e-11
"""Radians: a cell's bearing this close to an arc edge is left to ``depth_window``."""
RANGE_BAND: Final = 1e-12
"""Relative: a range this close (times the threshold) to a threshold is left to it too."""

_WIDEST_ARC: Final = 1.0
"""Radians: wider gaps between edges (the blind side of a scan) are cut in pieces."""
_WALK: Final = 8
"""Arcs a cell's search walks from its neighbour's before it looks the arc up."""
_TINY: Final = 1e-300
"""Squared ranges below it (the sensor's own position) are deferred."""


@inline
def _pseudo_angle(x: float, y: float) -> float:
    """The direction of ``(x, y)`` as a number in ``[0, 4)``, counter-clockwise from +x.

    Monotone in the angle; its derivative by the angle lies in ``[1/2, 1]``, so two
    directions whose pseudo-angles differ by ``e`` are at least ``e`` radians apart.
    """
    if y >= 0.0:
        if x >= 0.0:
            return y / (x + y)
        return 1.0 - x / (y - x)
    if x < 0.0:
        return 2.0 - y / (-x - y)
    return 3.0 + x / (x - y)


@inline
def _edges(
    low: float,
    step: float,
    full_circle: bool,  # noqa: FBT001 - numba takes positional arguments only
    reach_limit: float,
    single: bool,  # noqa: FBT001
) -> NDArray[np.float64]:
    """``(A + 1,)`` the arcs' edges in ``phi``, ascending from ``low`` to ``low + 2 pi``.

    Every bearing where :func:`beam_of`'s verdict may change lies within rounding of
    one of them; gaps wider than ``_WIDEST_ARC`` are cut in equal pieces.
    """
    tau = 2.0 * math.pi
    high = low + tau
    cuts = np.empty(0, dtype=np.float64)
    if not single:
        inverse, offset = index_constants(step)
        limit = high if full_circle else reach_limit
        k_low = math.floor(low * inverse + offset) - 1
        k_high = math.floor(limit * inverse + offset) + 1
        cuts = np.empty(k_high - k_low + 2, dtype=np.float64)
        used = 0
        for k in range(k_low, k_high + 1):
            # floor(phi * inverse + offset) reaches k here: (k - 1/2) inc - tolerance
            t = (k - offset) * step
            if low < t < high:
                cuts[used] = t
                used += 1
        if not full_circle and low < reach_limit < high:
            cuts[used] = reach_limit
            used += 1
        cuts = np.sort(cuts[:used])
    elif low < reach_limit < high:
        cuts = np.full(1, reach_limit)
    pieces = 0
    previous = low
    for c in range(cuts.size + 1):
        following = cuts[c] if c < cuts.size else high
        pieces += max(1, math.ceil((following - previous) / _WIDEST_ARC))
        previous = following
    edges = np.empty(pieces + 1, dtype=np.float64)
    edges[0] = low
    e = 1
    previous = low
    for c in range(cuts.size + 1):
        following = cuts[c] if c < cuts.size else high
        parts = max(1, math.ceil((following - previous) / _WIDEST_ARC))
        for p in range(1, parts):
            edges[e] = previous + (following - previous) * p / parts
            e += 1
        edges[e] = following
        e += 1
        previous = following
    return edges


@inline
def _pseudo_edges(
    edges: NDArray[np.float64], ux: NDArray[np.float64], uy: NDArray[np.float64]
) -> NDArray[np.float64]:
    """The edges' pseudo-angles measured from the first edge's: ``[0, ..., 4]``, ascending."""
    a_count = edges.size - 1
    tau = 2.0 * math.pi
    q0 = _pseudo_angle(ux[0], uy[0])
    rq = np.empty(a_count + 1, dtype=np.float64)
    rq[0] = 0.0
    for a in range(1, a_count):
        q = _pseudo_angle(ux[a], uy[a]) - q0
        if q < 0.0:
            q += 4.0
        # an edge a rounding error past the first direction (or short of a turn)
        alpha = edges[a] - edges[0]
        if alpha < 1.0 and q > 2.0:
            q = 0.0
        if alpha > tau - 1.0 and q < 2.0:
            q = 4.0
        rq[a] = max(q, rq[a - 1])
    rq[a_count] = 4.0
    return rq


@inline
def _buckets(rq: NDArray[np.float64]) -> NDArray[np.intp]:
    """Per quarter-arc bucket of pseudo-angle, the last arc whose lower edge is below it."""
    a_count = rq.size - 1
    m = 4 * a_count
    scale = m / 4.0
    bucket = np.empty(m, dtype=np.intp)
    a = 0
    for b in range(m):
        while a + 1 < a_count and rq[a + 1] <= b / scale:
            a += 1
        bucket[b] = a
    return bucket


@inline
def _arc_by_pseudo_angle(
    x: float,
    y: float,
    q0: float,
    rq: NDArray[np.float64],
    bucket: NDArray[np.intp],
) -> int:
    """The arc holding direction ``(x, y)`` by more than the band, or -1."""
    p = _pseudo_angle(x, y) - q0
    if p < 0.0:
        p += 4.0
    if not p < 4.0:
        return -1
    m = bucket.size
    b = min(int(p * (m / 4.0)), m - 1)
    a = int(bucket[b])
    while rq[a + 1] <= p:
        a += 1
    if p - rq[a] > ANGLE_BAND and rq[a + 1] - p > ANGLE_BAND:
        return a
    return -1


@inline
def _run_length(low_slack: float, high_slack: float, low_y: float, high_y: float) -> float:
    """How far along its row (``+x``) a certified cell's arc stays certified, or -1.

    ``low_slack``, ``high_slack``: the cell's ``u_a x v`` and ``v x u_(a+1)`` less the
    margin (both positive); ``low_y``, ``high_y``: the edges' ``y`` components. Moving
    by ``d`` along the row, ``u_a x v`` changes by ``-low_y d``, ``v x u_(a+1)`` by
    ``high_y d`` and the margin by at most ``ANGLE_BAND d``: linear, so both slacks
    stay positive for ``d`` below each slack over its rate (the ``1e-6`` spares the
    rounding of these few operations; the slacks themselves hold ``1 %`` of the band).
    """
    length = math.inf
    rate = low_y + ANGLE_BAND
    if rate > 0.0:
        length = low_slack / rate
    rate = ANGLE_BAND - high_y
    if rate > 0.0:
        length = min(length, high_slack / rate)
    return length * (1.0 - 1e-6)


@inline
def _squared_thresholds(
    z: NDArray[np.float64], free_limit: NDArray[np.float64], half_cell: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per beam, the squared ranges where its verdict changes, each widened by the band.

    ``(free_in, free_out, hit_in, hit_out)``: ``r^2 < free_in`` is surely free
    (``r < z - res/2``), ``r^2 <= free_out`` undecided, ``r^2 < hit_in`` surely the hit,
    ``r^2 <= hit_out`` undecided, beyond occluded. No return (``z = +inf``): free, or,
    clear only to ``c`` (``free_limit = c + tolerance``), free up to it and vacuous
    beyond (no hit: ``hit_in = hit_out = free_out``); an invalid reading (NaN):
    vacuous (every threshold ``-1``).
    """
    n = z.size
    free_in = np.empty(n, dtype=np.float64)
    free_out = np.empty(n, dtype=np.float64)
    hit_in = np.empty(n, dtype=np.float64)
    hit_out = np.empty(n, dtype=np.float64)
    for k in range(n):
        zk = z[k]
        if math.isnan(zk):
            free_in[k] = free_out[k] = hit_in[k] = hit_out[k] = -1.0
            continue
        if math.isinf(zk):
            limit = free_limit[k]
            if math.isinf(limit):
                free_in[k] = free_out[k] = hit_in[k] = hit_out[k] = math.inf
            else:
                # r <= c: F; beyond: vacuous (as range_limit's band, the cut's own)
                free_in[k] = (limit * (1.0 - RANGE_BAND)) ** 2
                free_out[k] = hit_in[k] = hit_out[k] = (limit * (1.0 + RANGE_BAND)) ** 2
            continue
        eta = RANGE_BAND * (zk + half_cell)
        before = zk - half_cell
        behind = zk + half_cell
        free_in[k] = (before - eta) ** 2 if before - eta > 0.0 else -1.0
        free_out[k] = (before + eta) ** 2 if before + eta > 0.0 else -1.0
        hit_in[k] = (behind - eta) ** 2
        hit_out[k] = (behind + eta) ** 2
    return free_in, free_out, hit_in, hit_out


@compiled
def depth_window_even(  # noqa: C901, PLR0912, PLR0915 - one flat loop, the verdict table inline
    dx: NDArray[np.float64],
    dy: NDArray[np.float64],
    z: NDArray[np.float64],
    free_limit: NDArray[np.float64],
    start: float,
    low: float,
    step: float,
    full_circle: bool,  # noqa: FBT001 - numba takes positional arguments only
    reach_limit: float,
    single: bool,  # noqa: FBT001
    range_limit: float,
    half_cell: float,
    mass_of: NDArray[np.float32],
    focal: NDArray[np.uint8],
    mass: NDArray[np.float32],
    in_view: NDArray[np.bool_],
    deferred: NDArray[np.intp],
) -> int:
    """Decide each cell of a window as ``depth_window`` does, or defer it; the count deferred.

    ``dx``: ``(w,)`` the window's columns' centre ``x`` minus the sensor's; ``dy``:
    ``(h,)`` its rows' ``y`` minus the sensor's. The other arguments are
    :func:`~evlog.sensors._depth_kernel.depth_window`'s. Writes ``focal``, ``mass`` and
    ``in_view`` (``(h, w)``) of every cell decided, and the flat indices ``i * w + j``
    of the others in ``deferred[:count]`` (``deferred``: ``(h * w,)`` at least).
    """
    h = dy.size
    w = dx.size
    n = z.size
    inverse, offset = index_constants(step)
    edges = _edges(low, step, full_circle, reach_limit, single)
    a_count = edges.size - 1
    seen_of = np.empty(a_count, dtype=np.bool_)
    beam_at = np.empty(a_count, dtype=np.intp)
    for a in range(a_count):
        seen_of[a], beam_at[a] = beam_of(
            0.5 * (edges[a] + edges[a + 1]), inverse, offset, n, full_circle, reach_limit, single
        )
    ux = np.empty(a_count + 1, dtype=np.float64)
    uy = np.empty(a_count + 1, dtype=np.float64)
    for a in range(a_count + 1):
        ux[a] = math.cos(start + edges[a])
        uy[a] = math.sin(start + edges[a])
    rq = _pseudo_edges(edges, ux, uy)
    q0 = _pseudo_angle(ux[0], uy[0])
    bucket = _buckets(rq)
    free_in, free_out, hit_in, hit_out = _squared_thresholds(z, free_limit, half_cell)
    range_in = (range_limit * (1.0 - RANGE_BAND)) ** 2
    range_out = (range_limit * (1.0 + RANGE_BAND)) ** 2
    vacuous = mass_of[7]

    count = 0
    for i in range(h):
        y = dy[i]
        y_abs = abs(y)
        y2 = y * y
        a = -1
        stride = 0
        run_start = 0.0
        run_length = -1.0
        for j in range(w):
            x = dx[j]
            d2 = x * x + y2
            if d2 > range_out:
                focal[i, j] = 7
                mass[i, j] = vacuous
                in_view[i, j] = False
                continue
            if d2 >= range_in or d2 < _TINY:
                deferred[count] = i * w + j
                count += 1
                continue
            if a >= 0 and x - run_start < run_length:
                found = a  # still inside the arc the run was certified in
            else:
                margin = ANGLE_BAND * (abs(x) + y_abs)
                found = -1
                last = a
                if a >= 0:
                    # along a row the arc moves by about as much as it did last cell
                    a += stride
                    if a >= a_count:
                        a -= a_count
                    elif a < 0:
                        a += a_count
                    for _ in range(_WALK):
                        # u_a x v and v x u_(a+1): inside the arc when both exceed the margin
                        after_low = ux[a] * y - uy[a] * x
                        before_high = uy[a + 1] * x - ux[a + 1] * y
                        if after_low > margin:
                            if before_high > margin:
                                found = a
                                break
                            a = a + 1 if a + 1 < a_count else 0
                        elif before_high > margin:
                            a = a - 1 if a > 0 else a_count - 1
                        else:
                            break
                if found < 0:
                    found = _arc_by_pseudo_angle(x, y, q0, rq, bucket)
                    if found < 0:
                        deferred[count] = i * w + j
                        count += 1
                        run_length = -1.0
                        continue
                    after_low = ux[found] * y - uy[found] * x
                    before_high = uy[found + 1] * x - ux[found + 1] * y
                run_start = x
                run_length = _run_length(
                    after_low - margin, before_high - margin, uy[found], uy[found + 1]
                )
                if last >= 0:
                    stride = found - last
                    if stride > a_count // 2:
                        stride -= a_count
                    elif stride < -(a_count // 2):
                        stride += a_count
            a = found
            if not seen_of[a]:
                focal[i, j] = 7
                mass[i, j] = vacuous
                in_view[i, j] = False
                continue
            k = beam_at[a]
            # r < z - res/2: F; |r - z| <= res/2: {H,O}; r > z + res/2: occluded
            if d2 < free_in[k]:
                f = np.uint8(4)
            elif d2 <= free_out[k]:
                deferred[count] = i * w + j
                count += 1
                continue
            elif d2 < hit_in[k]:
                f = np.uint8(3)
            elif d2 <= hit_out[k]:
                deferred[count] = i * w + j
                count += 1
                continue
            else:
                f = np.uint8(7)
            focal[i, j] = f
            mass[i, j] = mass_of[f]
            in_view[i, j] = True
    return count
