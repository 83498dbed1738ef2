"""A plain, obviously right version of the spec's mathematics, for the tests.

Dense: every cell holds all 32 subsets of Theta (8 of Omega), in float64; the rules
are written as the spec states them, pair of focal sets by pair of focal sets. It is
vectorised over cells only, so that it runs on real grids. The production kernel
(compact focal-set table, float32, one fused pass) must agree with it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

OMEGA_F, THETA_F, THETA, OCCUPIED, MOBILE = 4, 16, 31, 15, 2 | 8


def fuse(m_audio: Array, m_video: Array) -> Array:
    """Eqs (1)-(2): conjunctive combination, then the conflict goes to F."""
    out = np.zeros(np.broadcast_shapes(m_audio.shape, m_video.shape))
    for b in range(8):
        for c in range(8):
            out[..., b & c] += m_audio[..., b] * m_video[..., c]
    out[..., OMEGA_F] += out[..., 0]
    out[..., 0] = 0.0
    return out


def refine(m_omega: Array) -> Array:
    """Eqs (3)-(4): H -> {Hs,Hm}, O -> {Os,Om}, F -> {F}, by union for subsets."""
    out = np.zeros((*m_omega.shape[:-1], 32))
    for b in range(8):
        target = (3 if b & 1 else 0) | (12 if b & 2 else 0) | (16 if b & 4 else 0)
        out[..., target] += m_omega[..., b]
    return out


def predict(m: Array, alpha: float) -> Array:
    """Eqs (7)-(8): discount every set but Theta, Theta takes the rest."""
    out = m * alpha
    out[..., THETA] = 0.0
    out[..., THETA] = 1.0 - out.sum(axis=-1)
    return out


def correction_target(a: int, b: int) -> int:
    """Where the product of m_hat(a) and m_P(b) goes, eqs (13)-(15)."""
    meet = a & b
    if meet:
        return meet  # (15)
    if b == THETA_F:
        return THETA_F  # (14)
    if b & THETA_F == 0:
        return (b & MOBILE) or b  # (13)
    return b


def correct(m_hat: Array, m_p: Array) -> Array:
    """Eqs (13)-(15), pair by pair of focal sets, skipping sets with no mass anywhere."""
    out = np.zeros_like(m_hat)
    held_a = [a for a in range(32) if m_hat[..., a].any()]
    held_b = [b for b in range(32) if m_p[..., b].any()]
    for a in held_a:
        for b in held_b:
            out[..., correction_target(a, b)] += m_hat[..., a] * m_p[..., b]
    return out


def static_image(subset: int) -> int:
    """Hm -> Hs, Om -> Os; sets holding F are left alone (eqs 17-19 and beyond)."""
    if subset & THETA_F or subset == 0:
        return subset
    return (subset & (1 | 4)) | ((subset & 2) >> 1) | ((subset & 8) >> 1)


def staticity(m: Array, counter: Array, delta: float, delta_t: float, dtau: float) -> Array:
    """Eqs (16)-(19): count occupied time; past delta_t, mobile goes static."""
    occ = sum(m[..., a] for a in range(1, OCCUPIED + 1))
    counter[...] = np.where(occ > delta, counter + dtau, 0.0)
    fire = counter > delta_t
    out = m.copy()
    for a in range(1, OCCUPIED + 1):
        s = static_image(a)
        if s != a:
            out[..., s] += np.where(fire, m[..., a], 0.0)
            out[..., a] = np.where(fire, 0.0, m[..., a])
    return out


class DenseFilter:
    """The filter of spec section 5 on dense float64 masses."""

    def __init__(
        self,
        shape: tuple[int, ...],
        gamma: float = 0.4,
        delta: float = 0.5,
        delta_t: float = 6,
        decay: str = "per_frame",
    ) -> None:
        self.m = np.zeros((*shape, 32))
        self.m[..., THETA] = 1.0
        self.counter = np.zeros(shape)
        self.gamma, self.delta, self.delta_t, self.decay = gamma, delta, delta_t, decay
        self.last: float | None = None

    def step(self, m_p_omega: Array, stamp: float | None = None) -> None:
        if self.decay == "per_frame":
            alpha, dtau = math.exp(-self.gamma), 1.0
        else:
            assert stamp is not None
            dtau = 0.0 if self.last is None else stamp - self.last
            alpha = math.exp(-self.gamma * dtau)
            self.last = stamp
        m_hat = predict(self.m, alpha)
        m = correct(m_hat, refine(m_p_omega))
        self.m = staticity(m, self.counter, self.delta, self.delta_t, dtau)


def belief(m: Array, subset: int) -> Array:
    return sum((m[..., b] for b in range(1, 32) if b & ~subset == 0), np.zeros(m.shape[:-1]))


def plausibility(m: Array, subset: int) -> Array:
    return sum((m[..., b] for b in range(1, 32) if b & subset), np.zeros(m.shape[:-1]))
