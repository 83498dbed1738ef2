"""The textbook inverse range-sensor model of spec section 2, for one depth scan.

Each cell's centre, at range ``r`` and bearing ``phi`` from the sensor in its frame,
asks the beam nearest to ``phi``, of measured range ``z``:

=============================================  ===========================
case                                           verdict (Omega bitmask)
=============================================  ===========================
outside the field of view, ``r > max_range``   Omega (vacuous)
the beam's reading is invalid                  Omega (vacuous)
hit, ``|r - z| <= res/2``                      {H,O}
hit, ``r < z - res/2``                         F
hit, ``r > z + res/2`` (occluded)              Omega (vacuous)
no hit (``r <= max_range``)                    F
=============================================  ===========================

A reading is a hit when ``range_min <= z <= range_max``; ``+inf`` or above
``range_max`` is no return (``z = max_range``, no hit); NaN, negative or below
``range_min`` is invalid. "Nearest" is fixed where the spec leaves it open: a tie
goes to the beam counter-clockwise of ``phi``, beams within
:data:`BEAM_SEPARATION` of each other look one way and the first of them answers,
and over a full circle of view angles are compared round the circle. The human
detections and the sensor's own cell are the video model's business
(:mod:`evlog.sensors.video`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.errors import SensorError
from evlog.evidence.frames import OMEGA, F, H, O
from evlog.measurements import DepthScan
from evlog.sensors.geometry import ANGLE_TOLERANCE, LENGTH_TOLERANCE

__all__ = [
    "BEAM_SEPARATION",
    "OCCUPIED",
    "BeamTable",
    "DepthReadingCounts",
    "beam_table",
    "depth_verdict",
    "nearest_beam",
]

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

OCCUPIED: Final = H | O
"""{H,O}: the focal set of a cell at a depth hit."""
BEAM_SEPARATION: Final = 1e-6
"""Radians: beams closer than this to the next (no real sensor's) are one direction."""


@dataclass(frozen=True, slots=True)
class DepthReadingCounts:
    """How many beams of a scan fell in each reading class (spec section 2).

    ``nan``, ``negative`` and ``below_range_min`` are the invalid readings (their
    cells are vacuous), counted under the first reason that applies in that order;
    ``no_return`` counts the valid readings that are ``+inf`` or above ``range_max``.
    """

    beams: int
    nan: int = 0
    negative: int = 0
    below_range_min: int = 0
    no_return: int = 0

    @property
    def invalid(self) -> int:
        """Readings whose cells are vacuous: NaN, negative or below ``range_min``."""
        return self.nan + self.negative + self.below_range_min


@dataclass(frozen=True, slots=True)
class BeamTable:
    """A scan's beams made ready for the cells' questions, in the sensor frame.

    ``z``: ``(n,)`` float64 per beam in scan order, the range it answers the cells
    with: its reading for a hit; ``+inf`` for no return (every cell within
    ``max_range`` is before it: free, as the spec's ``z = max_range`` with no hit);
    NaN for an invalid reading (no comparison with it holds: vacuous).

    For the nearest-beam look-up: ``directions``: ``(m,)`` float64, increasing by
    more than :data:`BEAM_SEPARATION`, the beams' bearings measured from
    ``angle_min`` (modulo a turn over a full circle of view); ``beam_of``: ``(m,)``
    intp, the beam answering for each direction. ``m <= n``: beams looking the same
    way (a full-circle scan from 0 to 2 pi holds 0 twice) are one direction.
    """

    z: FloatArray
    directions: FloatArray
    beam_of: IndexArray
    span: float
    """``angle_max - angle_min``, at most a turn: the field of view's width, in radians."""
    max_range: float
    step: float | None
    """The spacing of evenly spaced ``directions`` (index arithmetic); None: search."""

    @property
    def full_circle(self) -> bool:
        """The field of view is the whole circle: every bearing is in view."""
        return self.span >= math.tau - ANGLE_TOLERANCE


def beam_table(scan: DepthScan, max_range: float) -> tuple[BeamTable, DepthReadingCounts]:
    """Classify a scan's readings and lay its beams out for :func:`nearest_beam`.

    Raises :class:`~evlog.errors.SensorError` for a scan no model can read: beams
    and ranges of different lengths, no beam, angles not finite and strictly
    increasing, or range limits that are not ``0 <= range_min < range_max``.
    """
    angles = np.asarray(scan.angles, dtype=np.float64)
    ranges = np.asarray(scan.ranges, dtype=np.float64)
    if angles.ndim != 1 or angles.shape != ranges.shape or angles.size == 0:
        raise SensorError(
            f"a depth scan needs one range per beam angle, got angles of shape "
            f"{angles.shape} and ranges of shape {ranges.shape}"
        )
    if not np.all(np.isfinite(angles)) or np.any(np.diff(angles) <= 0.0):
        raise SensorError("depth scan beam angles must be finite and strictly increasing")
    if not (math.isfinite(scan.angle_min) and scan.angle_min <= scan.angle_max):
        raise SensorError(
            f"depth scan field of view must be finite with angle_min <= angle_max, "
            f"got [{scan.angle_min!r}, {scan.angle_max!r}]"
        )
    if not 0.0 <= scan.range_min < scan.range_max:
        raise SensorError(
            f"depth scan range limits must satisfy 0 <= range_min < range_max, "
            f"got range_min={scan.range_min!r}, range_max={scan.range_max!r}"
        )

    nan = np.isnan(ranges)
    negative = ~nan & (ranges < 0.0)
    below_min = ~nan & ~negative & (ranges < scan.range_min)
    valid = ~(nan | negative | below_min)
    no_return = valid & (ranges > scan.range_max)
    hit = valid & ~no_return
    z = np.where(hit, ranges, np.where(no_return, np.inf, np.nan))

    span = min(scan.angle_max - scan.angle_min, math.tau)
    full_circle = span >= math.tau - ANGLE_TOLERANCE
    offsets = angles - scan.angle_min
    directions, beam_of = _distinct_directions(offsets, full_circle)
    table = BeamTable(
        z=z,
        directions=directions,
        beam_of=beam_of,
        span=span,
        max_range=max_range,
        step=_even_step(directions, full_circle),
    )
    counts = DepthReadingCounts(
        beams=int(ranges.size),
        nan=int(nan.sum()),
        negative=int(negative.sum()),
        below_range_min=int(below_min.sum()),
        no_return=int(no_return.sum()),
    )
    return table, counts


def _distinct_directions(offsets: FloatArray, full_circle: bool) -> tuple[FloatArray, IndexArray]:
    """The beams' directions, sorted, one per direction: ``(directions, beam_of)``.

    A run of beams each within :data:`BEAM_SEPARATION` of the next is one direction,
    answered by the run's first beam in scan order (which fixes "the nearest beam"
    where two beams look the same way). Over a full circle directions are taken
    modulo a turn first, so a scan from 0 to 2 pi answers 0 with its first beam.
    """
    if full_circle:
        turned = np.mod(offsets, math.tau)
        turned[turned >= math.tau - BEAM_SEPARATION] -= math.tau  # just short of a turn: 0
        order = np.argsort(turned, kind="stable")
    else:
        turned = offsets  # strictly increasing already
        order = np.arange(offsets.size, dtype=np.intp)
    ordered = turned[order]
    starts = np.flatnonzero(np.concatenate(([True], np.diff(ordered) > BEAM_SEPARATION)))
    first_beam = np.minimum.reduceat(order, starts).astype(np.intp)
    return turned[first_beam], first_beam


def _even_step(directions: FloatArray, full_circle: bool) -> float | None:
    """The spacing of evenly spaced directions, or None.

    Over a full circle they must also close the turn evenly (``m * step = 2 pi``),
    for index arithmetic modulo ``m``.
    """
    m = directions.size
    if m == 1:
        return math.tau
    steps = np.diff(directions)
    if float(np.max(np.abs(steps - steps.mean()))) > ANGLE_TOLERANCE:
        return None
    step = float(directions[-1] - directions[0]) / (m - 1)
    if full_circle and abs(m * step - math.tau) > ANGLE_TOLERANCE:
        return None
    return step


def nearest_beam(table: BeamTable, phi: FloatArray) -> IndexArray:
    """The index of the beam nearest to each bearing ``phi`` (from ``angle_min``).

    ``phi``: float64 of any shape; over a full circle of view, within
    ``[-tol, 2 pi)`` as :func:`~evlog.sensors.geometry.angle_from` gives it.

    A tie (within :data:`ANGLE_TOLERANCE`) goes to the beam counter-clockwise of
    ``phi``. Over a full circle of view nearness is measured round the circle.
    Evenly spaced beams use index arithmetic; others a binary search
    (``np.searchsorted``) and a comparison of the two neighbours.
    """
    directions = table.directions
    m = directions.size
    if m == 1:
        return np.full(phi.shape, table.beam_of[0], dtype=np.intp)
    first = directions[0]
    if table.step is not None:
        position = (phi - first) * (1.0 / table.step) + (0.5 + ANGLE_TOLERANCE / table.step)
        if table.full_circle:
            # Shifted by a turn so that truncation is the floor; take wraps modulo m.
            index = (position + m).astype(np.intp)
            wrapped: IndexArray = np.take(table.beam_of, index, mode="wrap")
            return wrapped
        # Truncation differs from the floor only below 0, which clips to 0 anyway.
        clipped: IndexArray = np.take(table.beam_of, position.astype(np.intp), mode="clip")
        return clipped

    beam_of = table.beam_of
    if table.full_circle:
        # The last direction copied a turn before the first, the first a turn after
        # the last, so that nearness wraps.
        directions = np.concatenate(([directions[-1] - math.tau], directions, [first + math.tau]))
        beam_of = np.concatenate(([beam_of[-1]], beam_of, [beam_of[0]]))
    right = np.clip(np.searchsorted(directions, phi), 1, directions.size - 1)
    after = directions[right] - phi
    before = phi - directions[right - 1]
    chosen = np.where(after <= before + 2.0 * ANGLE_TOLERANCE, right, right - 1)
    nearest: IndexArray = beam_of[chosen]
    return nearest


def depth_verdict(
    table: BeamTable, r: FloatArray, phi: FloatArray, resolution: float
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """The inverse range-sensor model's verdict for a block of cells (module table).

    ``r``: ``(h, w)`` float64 range of each cell's centre from the sensor; ``phi``:
    ``(h, w)`` float64 its bearing in the sensor frame measured from ``angle_min``
    (:func:`~evlog.sensors.geometry.angle_from`). Returns ``focal``: ``(h, w)`` uint8
    Omega bitmask (F, {H,O} or Omega) and ``in_view``: ``(h, w)`` bool, the centre is
    in the field of view and within ``max_range`` (whatever its beam says).
    """
    in_view = r <= table.max_range + LENGTH_TOLERANCE
    if not table.full_circle:
        in_view &= phi <= table.span + ANGLE_TOLERANCE
    half_cell = resolution / 2.0 + LENGTH_TOLERANCE
    # d = r - z: the centre before the hit (d < -res/2), at it, or behind it
    # (d > res/2); -inf for no return (before it); NaN for an invalid reading.
    d = r - table.z[nearest_beam(table, phi)]
    occupied = (np.abs(d) <= half_cell) & in_view
    free = (d < -half_cell) & in_view
    # Omega = 7; minus 3 gives F = 4, minus 4 gives {H,O} = 3 (the two exclude each other).
    focal = np.full(r.shape, OMEGA, dtype=np.uint8)
    focal -= free.view(np.uint8) * np.uint8(OMEGA - F)
    focal -= occupied.view(np.uint8) * np.uint8(OMEGA - OCCUPIED)
    return focal, in_view
