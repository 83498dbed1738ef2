"""Compiled per-cell kernels: one fused pass over the grid for each step.

The filter state reaches only eight focal sets of Theta (:data:`FILTER_SETS`), so a
cell is eight float32 masses, not 32. Each kernel reads a cell once, computes in
registers and writes it back once: the step costs about one copy of the state
(see ``make bench``). numba compiles them on first use and caches the machine code
beside this file. The kernels release the GIL, so output can be written meanwhile.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final, TypeVar, cast

import numba
import numpy as np
from numpy.typing import NDArray

from evlog.evidence.frames import HM, HS, OM, OS, THETA, THETA_F, THETA_OCCUPIED

__all__ = ["FILTER_SETS", "TINY_MASS", "filter_step", "fuse_simple", "read_cells"]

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

_F = TypeVar("_F", bound=Callable[..., object])


def _compiled(function: _F) -> _F:
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))


@_compiled
def fuse_simple(
    audio_focal: NDArray[np.uint8],
    audio_mass: NDArray[np.float32],
    video_focal: NDArray[np.uint8],
    video_mass: NDArray[np.float32],
    slot: NDArray[np.int8],
    out: NDArray[np.float32],
) -> tuple[float, int]:
    """Eqs (1)-(2) for two flat grids of simple support functions.

    ``*_focal``: ``(n,)`` Omega bitmasks, ``*_mass``: ``(n,)`` their masses; ``slot``:
    ``(8,)`` the index in ``out``'s last axis of each Omega subset (-1: not held);
    ``out``: ``(n, 4)`` float32, the perception masses, Omega last. Returns the total
    conflict moved onto F by eq (2) and the index of a cell whose result had no slot
    (-1 if none).
    """
    conflict = 0.0
    for i in range(audio_focal.shape[0]):
        fa = np.int64(audio_focal[i])
        fv = np.int64(video_focal[i])
        a = np.float32(0.0) if fa == 7 else audio_mass[i]
        b = np.float32(0.0) if fv == 7 else video_mass[i]
        for k in range(out.shape[1]):
            out[i, k] = 0.0
        meet = fa & fv
        if meet == 0:
            # (2) the conflict a.b goes to F
            meet = np.int64(4)
            conflict += float(a * b)
        sm, sa, sv = slot[meet], slot[fa], slot[fv]
        if sm < 0 or sa < 0 or sv < 0:
            return conflict, i
        # (1) unnormalized conjunctive combination of two simple support functions
        out[i, sm] += a * b
        out[i, sa] += a * (1 - b)
        out[i, sv] += (1 - a) * b
        out[i, out.shape[1] - 1] += (1 - a) * (1 - b)
    return conflict, -1


@_compiled
def filter_step(  # noqa: PLR0915  (one fused pass: the equations in a row)
    state: NDArray[np.float32],
    counter: NDArray[np.float64],
    perception: NDArray[np.float32],
    alpha: float,
    delta: float,
    delta_t: float,
    dtau: float,
    conflict: NDArray[np.float64],
) -> None:
    """One step of the temporal filter on a flat grid, in place, eqs (7)-(19).

    ``state``: ``(n, 8)`` float32 masses in :data:`FILTER_SETS` order; ``counter``:
    ``(n,)`` float64 staticity counters; ``perception``: ``(n, 4)`` float32 masses of
    H, {H,O}, F, Omega (refined by eq (4) on the fly: {Hs,Hm}, {Hs,Hm,Os,Om}, {F},
    Theta); ``alpha``: the discount factor ``e^-gamma``; ``dtau``: what the counter
    adds when the cell is occupied. ``conflict``: ``(2,)`` float64, adds the mass moved
    by eq (13) (free, now seen occupied) and by eq (14) (occupied, now seen free).
    """
    a = np.float32(alpha)
    for i in range(state.shape[0]):
        h = perception[i, 0]
        ho = perception[i, 1]
        f = perception[i, 2]
        om = perception[i, 3]
        # (7) every focal set but Theta is discounted by alpha ...
        p_hs = a * state[i, 0]
        p_hm = a * state[i, 1]
        p_hshm = a * state[i, 2]
        p_hsos = a * state[i, 3]
        p_hmom = a * state[i, 4]
        p_occ = a * state[i, 5]
        p_f = a * state[i, 6]
        # (8) ... and Theta takes what they lose
        p_theta = 1 - a + a * state[i, 7]
        not_f = h + ho + om
        # (15) plain conjunctive products, A & B non-empty
        m_hs = p_hs * not_f + p_hsos * h
        m_hm = p_hm * not_f + p_hmom * h
        m_hshm = p_hshm * not_f + (p_occ + p_theta) * h
        m_hsos = p_hsos * (ho + om)
        m_hmom = p_hmom * (ho + om)
        m_occ = p_occ * (ho + om) + p_theta * ho
        m_f = p_f * om
        # (13) believed free, seen occupied: to the mobile part of B
        m_hm += p_f * h
        m_hmom += p_f * ho
        # (14) believed occupied, seen free: to F (with F & F, Theta & F)
        m_f += f
        conflict[0] += p_f * (h + ho)
        conflict[1] += f * (1 - p_f - p_theta)
        # (16) occupancy is the belief of Theta minus F
        occupied = m_hs + m_hm + m_hshm + m_hsos + m_hmom + m_occ
        c = counter[i] + dtau if occupied > delta else 0.0
        counter[i] = c
        if c > delta_t:
            # (17)-(19) mobile hypotheses go to their static images
            m_hs += m_hm + m_hshm
            m_hm = np.float32(0.0)
            m_hshm = np.float32(0.0)
            m_hsos += m_hmom + m_occ
            m_hmom = np.float32(0.0)
            m_occ = np.float32(0.0)
        m_hs = m_hs if m_hs >= TINY_MASS else np.float32(0.0)
        m_hm = m_hm if m_hm >= TINY_MASS else np.float32(0.0)
        m_hshm = m_hshm if m_hshm >= TINY_MASS else np.float32(0.0)
        m_hsos = m_hsos if m_hsos >= TINY_MASS else np.float32(0.0)
        m_hmom = m_hmom if m_hmom >= TINY_MASS else np.float32(0.0)
        m_occ = m_occ if m_occ >= TINY_MASS else np.float32(0.0)
        m_f = m_f if m_f >= TINY_MASS else np.float32(0.0)
        state[i, 0] = m_hs
        state[i, 1] = m_hm
        state[i, 2] = m_hshm
        state[i, 3] = m_hsos
        state[i, 4] = m_hmom
        state[i, 5] = m_occ
        state[i, 6] = m_f
        # Theta holds the rest, so that every cell sums to 1 however long the run
        state[i, 7] = max(
            np.float32(0.0), 1 - (m_hs + m_hm + m_hshm + m_hsos + m_hmom + m_occ + m_f)
        )


@_compiled
def read_cells(
    state: NDArray[np.float32],
    label_order: NDArray[np.intp],
    label_masks: NDArray[np.uint8],
    class_weights: NDArray[np.float64],
    theta_slot: int,
    tie: float,
    label: NDArray[np.uint8],
    decision: NDArray[np.uint8],
    occupancy: NDArray[np.int8],
) -> None:
    """Max-mass label, decision and occupancy of every cell in one pass (spec 6).

    ``state``: ``(n, k)`` masses; ``label_order``: the ``k`` slots from most to least
    preferred in a tie, ``label_masks``: their bitmasks; ``class_weights``: ``(k, 3)``
    pignistic weights of human, object and free per slot. Writes ``label``,
    ``decision`` (0 unknown, 1 human, 2 object, 3 free) and ``occupancy`` (-1..100).
    """
    k = state.shape[1]
    for i in range(state.shape[0]):
        top = state[i, 0]
        for j in range(1, k):
            top = max(top, state[i, j])
        for j in range(k):
            if state[i, label_order[j]] >= top - tie:
                label[i] = label_masks[j]
                break
        human = 0.0
        thing = 0.0
        free = 0.0
        for j in range(k):
            m = np.float64(state[i, j])
            human += m * class_weights[j, 0]
            thing += m * class_weights[j, 1]
            free += m * class_weights[j, 2]
        if state[i, theta_slot] > 0.5:
            decision[i] = 0
            occupancy[i] = -1
        else:
            best = 1
            if thing > human:
                best = 2
            if free > max(human, thing):
                best = 3
            decision[i] = best
            occupancy[i] = np.int8(np.rint(100.0 * (1.0 - free)))
