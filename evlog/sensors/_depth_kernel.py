"""The depth model's per-cell verdict compiled: one pass over the window, no temporaries.

Same decisions as the numpy form: docs/architecture.md#the-depth-grid-of-evenly-spaced-beams.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from evlog._compile import compiled, inline
from evlog.sensors.geometry import ANGLE_TOLERANCE

__all__ = ["beam_of", "depth_window", "index_constants", "inline"]


@inline
def index_constants(step: float) -> tuple[float, float]:
    """``(1 / inc, 1/2 + ANGLE_TOLERANCE / inc)``: ``k = floor(phi * first + second)``.

    ``(0, 0)`` for a single beam (``step == 0``).
    """
    if step > 0.0:
        return 1.0 / step, 0.5 + ANGLE_TOLERANCE / step
    return 0.0, 0.0


@inline
def beam_of(
    phi: float,
    inverse: float,
    offset: float,
    n: int,
    full_circle: bool,
    reach_limit: float,
    single: bool,
) -> tuple[bool, int]:
    """``(in the field of view, nearest beam k)`` of a bearing, spec 1.1 section 2.

    ``phi``: measured from the first beam, wrapped into ``[-lead, 2 pi - lead)``;
    ``inverse``, ``offset``: :func:`index_constants`; ``reach_limit``: as for
    :func:`depth_window`. The one statement of the rule, for both kernels.
    """
    if single:
        # a single beam: its declared view, both ends in (a ray: its bearing alone)
        return phi <= reach_limit, 0
    # k = round(phi / inc), ties counter-clockwise (nearest_beam)
    k = math.floor(phi * inverse + offset)
    if full_circle:
        # n * inc >= 2 pi: every bearing in view, k modulo n
        return True, k % n
    # in view when k <= n - 1: phi < last + inc/2
    k = min(max(k, 0), n - 1)
    return phi < reach_limit, k


@compiled
def depth_window(
    r: NDArray[np.float64],
    bearing: NDArray[np.float64],
    z: NDArray[np.float64],
    free_limit: NDArray[np.float64],
    start: float,
    low: float,
    step: float,
    full_circle: bool,
    reach_limit: float,
    single: bool,
    range_limit: float,
    half_cell: float,
    mass_of: NDArray[np.float32],
    focal: NDArray[np.uint8],
    mass: NDArray[np.float32],
    in_view: NDArray[np.bool_],
) -> None:
    """Decide each cell of a window (the table of ``inverse_sensor_model.depth_verdict``).

    ``r``, ``bearing``: ``(h, w)`` each cell centre's range and world-frame bearing
    (``np.arctan2``) from the sensor. ``z``, ``free_limit``: ``(n,)`` the
    :class:`~evlog.sensors.inverse_sensor_model.BeamTable`'s. ``start``: the first
    beam's world bearing wrapped by ``math.remainder``; ``low``: ``-lead -
    ANGLE_TOLERANCE``, the wrap's lower end. ``step``: the beams' increment (``0``
    for a single beam); ``reach_limit``: ``reach + ANGLE_TOLERANCE`` (single beam,
    inclusive) or ``reach - ANGLE_TOLERANCE`` (exclusive); ``range_limit``:
    ``max_range + LENGTH_TOLERANCE``; ``half_cell``: ``res / 2 + LENGTH_TOLERANCE``.
    ``mass_of``: mass per focal bitmask. Writes ``focal``, ``mass`` and ``in_view`` (``(h, w)``).

    :func:`~evlog.sensors.inverse_sensor_model.depth_verdict` spelled as numpy builds a
    dozen window-sized temporaries (bearing wrapped, beam index, the beam's range, the
    difference, three masks, the focal sets). :func:`depth_window` reads each cell's
    range and bearing once and writes its focal set, mass and "in view" flag once, with
    the same floating-point operations in the same order as the numpy form, so its
    decisions are the same bit for bit (``tests/sensors/test_kernel.py`` compares the
    two). It takes evenly spaced beams (``k = round(phi / inc)``, spec section 2) or a
    single beam; uneven ones (a depth image's columns) stay with the numpy form's binary
    search.

    The cell's bearing comes from numpy's vectorized ``arctan2`` (the one the outputs were
    made with): the kernel
    only measures it from the first beam (:func:`~evlog.sensors.geometry.angle_from`).
    The model runs it on the few cells the even-beam kernel
    (:mod:`evlog.sensors._even_beams`, no trigonometry per cell) leaves undecided;
    :func:`beam_of` is the view rule both kernels state.
    """
    h, w = r.shape
    n = z.size
    tau = 2.0 * math.pi
    high = low + tau
    inverse, offset = index_constants(step)
    for i in range(h):
        for j in range(w):
            rr = r[i, j]
            # angle_from: measured from the first beam, into [-lead, 2 pi - lead)
            phi = bearing[i, j] - start
            if phi < low:
                phi += tau
            if phi >= high:
                phi -= tau
            seen_angle, k = beam_of(phi, inverse, offset, n, full_circle, reach_limit, single)
            seen = rr <= range_limit and seen_angle
            f = np.uint8(7)
            if seen:
                d = rr - z[k]
                if abs(d) <= half_cell:
                    f = np.uint8(3)
                elif d < -half_cell and rr <= free_limit[k]:
                    # before the hit; no return clear only to c: up to c
                    f = np.uint8(4)
            focal[i, j] = f
            mass[i, j] = mass_of[f]
            in_view[i, j] = seen
