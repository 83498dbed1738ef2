"""The textbook inverse range-sensor model of spec section 2, for one depth scan.

Each cell's centre, at range ``r`` and bearing ``phi`` from the sensor in its frame,
asks the beam nearest to ``phi``, of measured range ``z``:

==========================================  ===========================
case                                        verdict (Omega bitmask)
==========================================  ===========================
outside the field of view, ``r > max_range``  Omega (vacuous)
the beam's reading is invalid               Omega (vacuous)
hit, ``|r - z| <= res/2``                   {H,O}
hit, ``r < z - res/2``                      F
hit, ``r > z + res/2`` (occluded)           Omega (vacuous)
no hit (``r <= max_range``)                 F
==========================================  ===========================

A reading is a hit when ``range_min <= z <= range_max``; ``+inf`` or above
``range_max`` is no return (``z = max_range``, no hit); NaN, negative or below
``range_min`` is invalid. The human detections and the sensor's own cell are the
video model's business (:mod:`evlog.sensors.video`).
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

__all__ = ["BeamTable", "DepthReadingCounts", "beam_table", "depth_verdict", "nearest_beam"]

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

OCCUPIED: Final = H | O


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

    Angles are measured from ``angle_min``. ``offsets``: ``(n,)`` float64 beam bearings
    minus ``angle_min``, increasing. ``z``: ``(n,)`` float64 range each beam answers
    with (``max_range`` for no return, 0 for an invalid reading). ``hit``: ``(n,)``
    bool, a return inside ``[range_min, range_max]``. ``valid``: ``(n,)`` bool, not
    NaN, negative or below ``range_min``.
    """

    offsets: FloatArray
    z: FloatArray
    hit: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    span: float
    """``angle_max - angle_min``: the field of view's width, in radians."""
    max_range: float
    step: float | None
    """The spacing of uniformly spaced beams (index arithmetic), None otherwise (search)."""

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
    z = np.where(hit, ranges, np.where(no_return, max_range, 0.0))

    offsets = angles - scan.angle_min
    steps = np.diff(offsets)
    step: float | None = None
    if offsets.size == 1:
        step = math.tau
    elif float(np.max(np.abs(steps - steps.mean()))) <= ANGLE_TOLERANCE:
        step = float(offsets[-1] - offsets[0]) / (offsets.size - 1)
    table = BeamTable(
        offsets=offsets,
        z=z,
        hit=hit,
        valid=valid,
        span=min(scan.angle_max - scan.angle_min, math.tau),
        max_range=max_range,
        step=step,
    )
    counts = DepthReadingCounts(
        beams=int(ranges.size),
        nan=int(nan.sum()),
        negative=int(negative.sum()),
        below_range_min=int(below_min.sum()),
        no_return=int(no_return.sum()),
    )
    return table, counts


def nearest_beam(table: BeamTable, phi: FloatArray) -> IndexArray:
    """The index of the beam nearest to each bearing ``phi`` (from ``angle_min``).

    Ties (within :data:`ANGLE_TOLERANCE`) go to the beam of larger angle. For a full
    circle of view, nearness is measured round the circle. Uniformly spaced beams
    use index arithmetic; others a binary search (``np.searchsorted``).
    """
    n = table.offsets.size
    first = table.offsets[0]
    wraps = table.full_circle
    if table.step is not None and (
        n == 1 or not wraps or abs(n * table.step - math.tau) <= ANGLE_TOLERANCE
    ):
        if n == 1:
            return np.zeros(phi.shape, dtype=np.intp)
        position = (phi - first) / table.step + (0.5 + ANGLE_TOLERANCE / table.step)
        index = np.floor(position).astype(np.intp)
        if wraps:
            wrapped: IndexArray = np.mod(index, n)
            return wrapped
        clipped: IndexArray = np.clip(index, 0, n - 1)
        return clipped

    # Non-uniform beams: search the sorted bearings, then pick the nearer neighbour.
    # A full circle gets the last beam copied before the first and the first after
    # the last, one turn away, so that nearness wraps.
    bearings = table.offsets
    beam_of = np.arange(n, dtype=np.intp)
    if wraps:
        bearings = np.concatenate(([bearings[-1] - math.tau], bearings, [first + math.tau]))
        beam_of = np.concatenate(([n - 1], beam_of, [0]))
    if bearings.size == 1:
        return np.zeros(phi.shape, dtype=np.intp)
    right = np.clip(np.searchsorted(bearings, phi), 1, bearings.size - 1)
    after = bearings[right] - phi
    before = phi - bearings[right - 1]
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
    beam = nearest_beam(table, phi)
    half_cell = resolution / 2.0 + LENGTH_TOLERANCE
    # d = r - z: the cell's centre before (< 0), at (~ 0) or behind (> 0) the hit.
    d = r - table.z[beam]
    hit = table.hit[beam]
    seen = in_view & table.valid[beam]
    occupied = seen & hit & (np.abs(d) <= half_cell)
    free = seen & ~occupied & (~hit | (d < 0.0))
    focal = np.full(r.shape, OMEGA, dtype=np.uint8)
    focal[free] = F
    focal[occupied] = OCCUPIED
    return focal, in_view
