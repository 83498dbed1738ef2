"""The filter's, fusion's and readings' compiled per-cell kernels: one fused pass each.

A cell is the eight float32 masses of :data:`FILTER_SETS`; numba caches the machine code
beside this file, and the kernels release the GIL. docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled
from evlog.evidence.focal_sets import HM, HS, OM, OS, THETA, THETA_F, THETA_OCCUPIED

__all__ = [
    "FILTER_SETS",
    "TINY_MASS",
    "filter_step",
    "fuse_sensor_sets",
    "fuse_simple",
    "read_cells",
]

FILTER_SETS: Final = (HS, HM, HS | HM, HS | OS, HM | OM, THETA_OCCUPIED, THETA_F, THETA)
"""The Theta focal sets the filter can reach, in the order of the state's last axis.

Starting vacuous and fed perception sets H, {H,O}, F and Omega (refined to {Hs,Hm},
{Hs,Hm,Os,Om}, {F}, Theta), the correction (13)-(15) and the staticity transfer
(17)-(19) never leave this set: intersections give {Hs}, {Hm}, {Hs,Os}, {Hm,Om};
conflict gives {F} (14) or the mobile parts {Hm}, {Hm,Om} (13); static images give
{Hs}, {Hs,Os}. ``tests/evidence`` checks the closure.
"""

TINY_MASS: Final = 1e-30
"""Masses below this are set to 0 (their mass stays with Theta): a cell left alone
decays geometrically, and float32 values under 1e-38 would turn denormal, which
makes every arithmetic operation on them tens of times slower."""

_ZERO: Final = np.float32(0.0)
_ONE: Final = np.float32(1.0)
_TINY: Final = np.float32(TINY_MASS)


@compiled
def fuse_sensor_sets(
    audio_focal: NDArray[np.uint8],
    audio_mass: NDArray[np.float32],
    video_focal: NDArray[np.uint8],
    video_mass: NDArray[np.float32],
    out: NDArray[np.float32],
    first: int,
    conflict: NDArray[np.float32],
) -> bool:
    """Eqs (1)-(2) in closed form for the focal sets evlog's sensor models give.

    Audio H (mass ``a``) or Omega; video H, {H,O}, F (mass ``b``) or Omega. Then
    ``m(H) = a (1 - b_F) + (1 - a) b_H``, ``m(H,O) = (1 - a) b_HO``, ``m(F) = b_F``
    (the conflict ``a b_F`` included, eq 2) and ``m(Omega) = (1 - a)(1 - b)``.
    Same layout as :func:`fuse_simple`. Returns False, having filled ``out`` with
    garbage, when a cell holds another focal set: then use :func:`fuse_simple`.
    """
    other = np.uint8(0)
    for i in range(audio_focal.shape[0]):
        fa = audio_focal[i]
        fv = video_focal[i]
        other |= np.uint8((fa != 1) & (fa != 7)) | np.uint8(
            (fv != 1) & (fv != 3) & (fv != 4) & (fv != 7)
        )
        a = audio_mass[i] if fa == 1 else _ZERO
        b = video_mass[i]
        b_h = b if fv == 1 else _ZERO
        b_ho = b if fv == 3 else _ZERO
        b_f = b if fv == 4 else _ZERO
        out[0, first + i] = a * (_ONE - b_f) + (_ONE - a) * b_h
        out[1, first + i] = (_ONE - a) * b_ho
        out[2, first + i] = b_f
        out[3, first + i] = (_ONE - a) * (_ONE - b_h - b_ho - b_f)
        conflict[i] = a * b_f
    return bool(other == 0)


@compiled
def fuse_simple(
    audio_focal: NDArray[np.uint8],
    audio_mass: NDArray[np.float32],
    video_focal: NDArray[np.uint8],
    video_mass: NDArray[np.float32],
    slot: NDArray[np.int8],
    out: NDArray[np.float32],
    first: int,
    conflict: NDArray[np.float32],
) -> int:
    """Eqs (1)-(2) for two flat grids of simple support functions.

    ``*_focal``: ``(n,)`` Omega bitmasks, ``*_mass``: ``(n,)`` their masses; ``slot``:
    ``(8,)`` the plane of ``out`` that holds each Omega subset (-1: none); ``out``:
    float32 perception planes (H, {H,O}, F, Omega), cell ``i`` written at
    ``out[:, first + i]``; ``conflict``: ``(n,)``
    receives the mass that eq (2) moves onto F. Returns the last cell whose result
    has no plane, or -1.
    """
    bad = -1
    for i in range(audio_focal.shape[0]):
        fa = np.int64(audio_focal[i])
        fv = np.int64(video_focal[i])
        a = _ZERO if fa == 7 else audio_mass[i]
        b = _ZERO if fv == 7 else video_mass[i]
        meet = fa & fv
        # (2) an empty intersection goes to F
        conflict[i] = a * b if meet == 0 else _ZERO
        meet = np.int64(4) if meet == 0 else meet
        sm = slot[meet]
        sa = slot[fa]
        sv = slot[fv]
        bad = max(bad, i if (sm < 0) | (sa < 0) | (sv < 0) else -1)
        # (1) unnormalized conjunctive combination of two simple support functions
        both = a * b
        only_a = a * (_ONE - b)
        only_v = (_ONE - a) * b
        neither = (_ONE - a) * (_ONE - b)
        out[0, first + i] = (
            (both if sm == 0 else _ZERO)
            + (only_a if sa == 0 else _ZERO)
            + (only_v if sv == 0 else _ZERO)
        )
        out[1, first + i] = (
            (both if sm == 1 else _ZERO)
            + (only_a if sa == 1 else _ZERO)
            + (only_v if sv == 1 else _ZERO)
        )
        out[2, first + i] = (
            (both if sm == 2 else _ZERO)
            + (only_a if sa == 2 else _ZERO)
            + (only_v if sv == 2 else _ZERO)
        )
        out[3, first + i] = (
            (both if sm == 3 else _ZERO)
            + (only_a if sa == 3 else _ZERO)
            + (only_v if sv == 3 else _ZERO)
            + neither
        )
    return bad


@compiled
def filter_step(  # noqa: PLR0915  (one fused pass: the equations in a row)
    state: NDArray[np.float32],
    counter: NDArray[np.float64],
    perception: NDArray[np.float32],
    alpha: float,
    delta: float,
    delta_t: float,
    dtau: float,
    conflict: NDArray[np.float32],
    evidence: NDArray[np.uint8],
    start: int,
    stop: int,
) -> bool:
    """One step of the temporal filter, in place, on cells ``start:stop``: eqs (7)-(19).

    ``state``: ``(8, n)`` float32 mass planes in :data:`FILTER_SETS` order;
    ``counter``: ``(n,)`` float64 staticity counters; ``perception``: ``(4, n)``
    float32 planes of H, {H,O}, F, Omega (refined by eq (4) on the fly: {Hs,Hm},
    {Hs,Hm,Os,Om}, {F}, Theta); ``alpha``: the discount factor; ``dtau``: what the
    counter adds when the cell is occupied. ``conflict``: ``(2, stop - start)``
    float32, receives per cell the mass moved by eq (13) (free, now seen occupied) and
    by eq (14) (occupied, now seen free). ``evidence``: ``(n,)`` receives 1 where a
    cell is left other than vacuous (``m(Theta) = 1``), 0 where it is vacuous. Returns
    whether any of the cells is left other than vacuous or with a counter.

    Written without branches (selects only) and in float32 throughout, so that the
    compiler vectorizes the loop: a step costs about one copy of the state.
    """
    a = np.float32(alpha)
    threshold = np.float32(delta)
    # unsigned indices: no negative-index wraparound, so the loop vectorizes
    first = np.uint64(start)
    live = np.uint8(0)
    for j in range(np.uint64(stop - start)):
        i = first + j
        h = perception[0, i]
        ho = perception[1, i]
        f = perception[2, i]
        om = perception[3, i]
        # (7) every focal set but Theta is discounted by alpha ...
        p_hs = a * state[0, i]
        p_hm = a * state[1, i]
        p_hshm = a * state[2, i]
        p_hsos = a * state[3, i]
        p_hmom = a * state[4, i]
        p_occ = a * state[5, i]
        p_f = a * state[6, i]
        # (8) ... and Theta takes what they lose
        p_theta = _ONE - a + a * state[7, i]
        not_f = h + ho + om
        ho_om = ho + om
        # (15) plain conjunctive products, A & B non-empty
        m_hs = p_hs * not_f + p_hsos * h
        m_hm = p_hm * not_f + p_hmom * h
        m_hshm = p_hshm * not_f + (p_occ + p_theta) * h
        m_hsos = p_hsos * ho_om
        m_hmom = p_hmom * ho_om
        m_occ = p_occ * ho_om + p_theta * ho
        m_f = p_f * om
        # (13) believed free, seen occupied: to the mobile part of B
        m_hm += p_f * h
        m_hmom += p_f * ho
        # (14) believed occupied, seen free: to F (with F & F and Theta & F)
        m_f += f
        conflict[0, j] = p_f * (h + ho)
        conflict[1, j] = f * (_ONE - p_f - p_theta)
        # (16) occupancy is the belief of Theta minus F
        occupied = m_hs + m_hm + m_hshm + m_hsos + m_hmom + m_occ
        c = counter[i] + dtau
        c = c if occupied > threshold else 0.0
        counter[i] = c
        # (17)-(19) occupied longer than delta_t: mobile hypotheses go static
        fire = c > delta_t
        m_hs = m_hs + m_hm + m_hshm if fire else m_hs
        m_hm = _ZERO if fire else m_hm
        m_hshm = _ZERO if fire else m_hshm
        m_hsos = m_hsos + m_hmom + m_occ if fire else m_hsos
        m_hmom = _ZERO if fire else m_hmom
        m_occ = _ZERO if fire else m_occ
        # masses too small to matter leave before they turn denormal
        m_hs = m_hs if m_hs >= _TINY else _ZERO
        m_hm = m_hm if m_hm >= _TINY else _ZERO
        m_hshm = m_hshm if m_hshm >= _TINY else _ZERO
        m_hsos = m_hsos if m_hsos >= _TINY else _ZERO
        m_hmom = m_hmom if m_hmom >= _TINY else _ZERO
        m_occ = m_occ if m_occ >= _TINY else _ZERO
        m_f = m_f if m_f >= _TINY else _ZERO
        state[0, i] = m_hs
        state[1, i] = m_hm
        state[2, i] = m_hshm
        state[3, i] = m_hsos
        state[4, i] = m_hmom
        state[5, i] = m_occ
        state[6, i] = m_f
        # Theta holds the rest, so that every cell sums to 1 however long the run
        said = m_hs + m_hm + m_hshm + m_hsos + m_hmom + m_occ + m_f
        rest = _ONE - said
        state[7, i] = rest if rest > _ZERO else _ZERO
        # each mass is +0 or at least TINY_MASS, so their sum is 0 only when all are
        # (and m(Theta) then exactly 1): the cell is vacuous, bit for bit
        said_something = np.uint8(said > _ZERO)
        evidence[i] = said_something
        live |= said_something | np.uint8(c != 0.0)
    return bool(live)


@compiled
def read_cells(
    state: NDArray[np.float32],
    tie: float,
    margin: float,
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """Max-mass label, decision and occupancy of every cell in one pass (spec 6).

    ``state``: ``(8, n)`` mass planes in :data:`FILTER_SETS` order. Writes ``label``
    (bitmask of the largest mass; masses within ``tie`` of it tie, and a tie goes to
    the smaller set, then the smaller bitmask), ``decision`` (0 unknown, 1 human,
    2 object, 3 free; free must beat both others, human object, by more than
    ``margin``) and ``occupancy`` (-1 where m(Theta) > 0.5, else
    ``rint(100 (1 - betp(F)))``). The eight sets are spelled out so that the loop
    vectorizes; ``tests/evidence`` checks it against the definitions.
    """
    for i in range(state.shape[1]):
        hs = state[0, i]
        hm = state[1, i]
        hshm = state[2, i]
        hsos = state[3, i]
        hmom = state[4, i]
        occ = state[5, i]
        f = state[6, i]
        theta = state[7, i]
        top = max(hs, hm, hshm, hsos, hmom, occ, f, theta)
        floor = top - np.float32(tie)
        # the least preferred first, so that the most preferred tied set wins
        mask = np.uint8(THETA)
        mask = np.uint8(THETA_OCCUPIED) if occ >= floor else mask
        mask = np.uint8(HM | OM) if hmom >= floor else mask
        mask = np.uint8(HS | OS) if hsos >= floor else mask
        mask = np.uint8(HS | HM) if hshm >= floor else mask
        mask = np.uint8(THETA_F) if f >= floor else mask
        mask = np.uint8(HM) if hm >= floor else mask
        mask = np.uint8(HS) if hs >= floor else mask
        label[i] = mask
        # pignistic probabilities: each set's mass shared among its elements
        shared = 0.5 * (np.float64(hsos) + np.float64(hmom) + np.float64(occ))
        human = np.float64(hs) + np.float64(hm) + np.float64(hshm) + shared + 0.4 * theta
        thing = shared + 0.4 * np.float64(theta)
        free = np.float64(f) + 0.2 * np.float64(theta)
        # spec 1.1: free only when it beats both by more than the margin; else human
        # only when it beats object by more than it; else object (a wall's {H,O})
        best = np.uint8(1) if human - thing > margin else np.uint8(2)
        best = np.uint8(3) if free - human > margin and free - thing > margin else best
        unknown = theta > np.float32(0.5)
        decision[i] = np.uint8(0) if unknown else best
        occupancy[i] = np.int8(-1) if unknown else np.int8(np.rint(100.0 * (1.0 - free)))
