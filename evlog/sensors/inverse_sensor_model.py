"""The textbook inverse range-sensor model of spec section 2, for one depth scan.

Its cases and field of view: :func:`depth_verdict`; docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.errors import SensorError
from evlog.evidence.focal_sets import OMEGA, F, H, O
from evlog.measurements import DepthScan
from evlog.sensors.geometry import ANGLE_TOLERANCE, LENGTH_TOLERANCE, angle_from

__all__ = [
    "OCCUPIED",
    "BeamTable",
    "DepthReadingCounts",
    "beam_table",
    "depth_verdict",
    "field_of_view",
    "nearest_beam",
    "sees",
    "view_edges",
    "view_mask",
]

FloatArray = NDArray[np.float64]
IndexArray = NDArray[np.intp]

OCCUPIED: Final = H | O
"""{H,O}: the focal set of a cell at a depth hit."""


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

    ``directions``: ``(n,)`` float64, the beams' bearings measured from the first
    beam (``directions[0] == 0``, strictly increasing). Bearings asked are measured
    from the first beam too, wrapped into ``[-lead, 2 pi - lead)``
    (:func:`~evlog.sensors.geometry.angle_from`).
    """

    z: FloatArray
    directions: FloatArray
    lead: float
    """How far the view reaches clockwise of the first beam: half an increment."""
    reach: float
    """How far the view reaches counter-clockwise of the first beam: the last beam's
    bearing plus half an increment. The view is ``[-lead, reach)``."""
    max_range: float
    step: float | None
    """The increment of evenly spaced beams (index arithmetic); None: search."""
    free_limit: FloatArray
    """``(n,)`` float64 per beam, the range past which its cells are not free,
    :data:`~evlog.sensors.geometry.LENGTH_TOLERANCE` included: ``c + tolerance`` for
    a no-return beam clear only to ``c``; ``+inf`` for every other beam (a hit's ``z``
    and ``max_range`` bound those)."""

    @property
    def full_circle(self) -> bool:
        """The beams cover a turn (``n * inc >= 2 pi``): every bearing is in view."""
        return self.lead + self.reach >= math.tau - ANGLE_TOLERANCE

    @property
    def width(self) -> float:
        """The field of view's width in radians, at most a turn."""
        return min(self.lead + self.reach, math.tau)


def view_edges(scan: DepthScan) -> tuple[float, float]:
    """``(lead, trail)``: how far the view reaches past the first and the last beam.

    Each beam covers half an angle increment on either side (spec 1.1): the first
    beam half its gap to the second, the last half its gap to the one before. A
    field of view the scan declares wider (a depth image's outer pixel edges, its
    ``angle_min`` and ``angle_max``) is kept. A single beam covers
    ``[angle_min, angle_max]``. ``scan.angles`` must hold at least one beam.
    """
    angles = scan.angles
    lead = max(float(angles[0]) - scan.angle_min, 0.0)
    trail = max(scan.angle_max - float(angles[-1]), 0.0)
    if angles.size > 1:
        lead = max(lead, (float(angles[1]) - float(angles[0])) / 2.0)
        trail = max(trail, (float(angles[-1]) - float(angles[-2])) / 2.0)
    return lead, trail


def field_of_view(scan: DepthScan) -> tuple[float, float]:
    """``(start, width)`` of the scan's field of view in the sensor frame, radians.

    The view opens counter-clockwise from ``start`` by ``width`` (at most a turn):
    from half an increment before the first beam to half one past the last
    (:func:`view_edges`). Raises :class:`~evlog.errors.SensorError` for a scan
    without beams.
    """
    if np.asarray(scan.angles).size == 0:
        raise SensorError("a depth scan needs at least one beam")
    lead, trail = view_edges(scan)
    first, last = float(scan.angles[0]), float(scan.angles[-1])
    return first - lead, min(last - first + lead + trail, math.tau)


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
    free_limit = np.full(ranges.shape, np.inf)
    if scan.clear_to is not None:
        clear_to = np.asarray(scan.clear_to, dtype=np.float64)
        if clear_to.shape != ranges.shape:
            raise SensorError(
                f"a depth scan's clear_to needs one range per beam, got shape "
                f"{clear_to.shape} for {ranges.size} beams"
            )
        cut = no_return & (clear_to < np.inf)
        if np.any(np.isnan(clear_to[no_return])) or np.any(clear_to[cut] < 0.0):
            raise SensorError("a depth scan's clear_to must be ranges >= 0 or +inf")
        free_limit[cut] = clear_to[cut] + LENGTH_TOLERANCE

    lead, trail = view_edges(scan)
    directions = angles - angles[0]
    table = BeamTable(
        z=z,
        directions=directions,
        lead=lead,
        reach=float(directions[-1]) + trail,
        max_range=max_range,
        step=_even_step(directions),
        free_limit=free_limit,
    )
    counts = DepthReadingCounts(
        beams=int(ranges.size),
        nan=int(nan.sum()),
        negative=int(negative.sum()),
        below_range_min=int(below_min.sum()),
        no_return=int(no_return.sum()),
    )
    return table, counts


def _even_step(directions: FloatArray) -> float | None:
    """The increment of evenly spaced beams, or None (one beam, or uneven ones)."""
    n = directions.size
    if n == 1:
        return None
    steps = np.diff(directions)
    if float(np.max(np.abs(steps - steps.mean()))) > ANGLE_TOLERANCE:
        return None
    return float(directions[-1]) / (n - 1)


def nearest_beam(table: BeamTable, phi: FloatArray) -> IndexArray:
    """The index of the beam nearest to each bearing ``phi`` (from the first beam).

    ``phi``: float64 of any shape, wrapped into ``[-lead, 2 pi - lead)`` as
    :func:`~evlog.sensors.geometry.angle_from` gives it. Evenly spaced beams: ``k =
    round(phi / inc)`` (spec section 2), taken modulo ``n`` over a full turn; a
    bearing out of the view gets the nearest end beam (:func:`depth_verdict` leaves
    it vacuous). Uneven beams: a binary search (``np.searchsorted``) and a comparison
    of the two neighbours; over a full turn the first beam is the last one's
    neighbour too. A tie (within :data:`ANGLE_TOLERANCE`) goes to the beam
    counter-clockwise of ``phi``.
    """
    directions = table.directions
    n = directions.size
    if n == 1:
        return np.zeros(phi.shape, dtype=np.intp)
    if table.step is not None:
        # k = round(phi / inc), ties counter-clockwise
        position = phi * (1.0 / table.step) + (0.5 + ANGLE_TOLERANCE / table.step)
        index = np.floor(position).astype(np.intp)
        if table.full_circle:
            wrapped: IndexArray = np.mod(index, n)
            return wrapped
        clipped: IndexArray = np.clip(index, 0, n - 1)
        return clipped

    if table.full_circle and directions[-1] < math.tau:
        # The first beam once more a turn later: past the last beam, nearness wraps.
        directions = np.concatenate((directions, [math.tau]))
    right = np.clip(np.searchsorted(directions, phi), 1, directions.size - 1)
    after = directions[right] - phi
    before = phi - directions[right - 1]
    chosen = np.where(after <= before + 2.0 * ANGLE_TOLERANCE, right, right - 1)
    nearest: IndexArray = np.mod(chosen, n)
    return nearest


def view_mask(table: BeamTable, r: FloatArray, phi: FloatArray) -> NDArray[np.bool_]:
    """Which points are in the field of view and within ``max_range`` (spec 1.1).

    ``r``: float64 of any shape, each point's range from the sensor; ``phi``: its
    bearing measured from the first beam, wrapped into ``[-lead, 2 pi - lead)``
    (:func:`~evlog.sensors.geometry.angle_from`). In view: ``r <= max_range`` and the
    nearest beam is one of the scan's, ``k = round(phi / inc) <= n - 1``, i.e. ``phi``
    within half an increment past the last beam (always, over a full turn). The
    rule of every cell's centre (:func:`depth_verdict`; the compiled kernels state
    it as :func:`~evlog.sensors._depth_kernel.beam_of`) and of the simulator's ground
    truth (:func:`sees`).
    """
    in_view: NDArray[np.bool_] = r <= table.max_range + LENGTH_TOLERANCE
    if table.directions.size == 1:
        # a single beam: its declared view, both ends in (a ray: its bearing alone)
        in_view &= phi <= table.reach + ANGLE_TOLERANCE
    elif not table.full_circle:
        # the nearest beam is one of the scan's (k <= n - 1): phi < last + inc/2
        in_view &= phi < table.reach - ANGLE_TOLERANCE
    return in_view


def sees(scan: DepthScan, max_range: float, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
    """Whether the world points ``(x, y)`` are in the scan's view and range (spec 1.1).

    ``x``, ``y``: float64 of one shape. The rule by which a cell's centre is in view
    (:func:`view_mask`: half an increment past each end beam, ``r <= max_range``),
    asked of any point; line of sight is not asked. Raises
    :class:`~evlog.errors.SensorError` as :func:`beam_table` does.
    """
    table, _ = beam_table(scan, max_range)
    pose = scan.pose
    dx, dy = x - pose.x, y - pose.y
    phi = angle_from(np.arctan2(dy, dx), pose.yaw + float(scan.angles[0]), table.lead)
    return view_mask(table, np.hypot(dx, dy), phi)


def depth_verdict(
    table: BeamTable, r: FloatArray, phi: FloatArray, resolution: float
) -> tuple[NDArray[np.uint8], NDArray[np.bool_]]:
    """The inverse range-sensor model's verdict for a block of cells (the table below).

    ``r``: ``(h, w)`` float64 range of each cell's centre from the sensor; ``phi``:
    ``(h, w)`` float64 its bearing in the sensor frame measured from the first beam,
    wrapped into ``[-lead, 2 pi - lead)`` (:func:`~evlog.sensors.geometry.angle_from`).
    Returns ``focal``: ``(h, w)`` uint8
    Omega bitmask (F, {H,O} or Omega) and ``in_view``: ``(h, w)`` bool, the centre is
    in the field of view and within ``max_range`` (whatever its beam says).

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
    no hit, clear only to ``c`` (``r <= c``)       F
    no hit, clear only to ``c`` (``r > c``)        Omega (vacuous)
    =============================================  ===========================

    A reading is a hit when ``range_min <= z <= range_max``; ``+inf`` or above
    ``range_max`` is no return (``z = max_range``, no hit); NaN, negative or below
    ``range_min`` is invalid. A no-return beam whose line of sight is known clear only to
    ``c`` (:attr:`~evlog.measurements.DepthScan.clear_to`: a cloud's bin whose points all
    lie outside the height band) is the spec's no-return beam cut at ``c`` instead of
    ``max_range``: free up to ``c``, no hit, unknown beyond.

    The field of view (spec 1.1): each beam covers half an angle increment on either
    side. With ``n`` beams ``inc`` apart, ``phi`` is measured from the first beam and
    wrapped into ``[-inc/2, 2 pi - inc/2)``, the nearest beam is ``k = round(phi /
    inc)`` and the cell is in view when ``k <= n - 1``; a scan with ``n * inc >= 2 pi``
    covers a full turn and sees every bearing (``k`` modulo ``n``). Where the spec
    leaves it open: a tie goes to the beam counter-clockwise of ``phi``; unevenly spaced
    beams (a depth image's columns) cover half their gap to each neighbour, the end
    beams half their gap to their one neighbour (or out to the scan's declared
    ``angle_min`` / ``angle_max``, a depth image's outer pixel edges, when that is
    wider). The human detections and the sensor's own cell are the video model's
    business (:mod:`evlog.sensors.video`).
    """
    in_view = view_mask(table, r, phi)
    half_cell = resolution / 2.0 + LENGTH_TOLERANCE
    beam = nearest_beam(table, phi)
    # d = r - z: the centre before the hit (d < -res/2), at it, or behind it
    # (d > res/2); -inf for no return (before it); NaN for an invalid reading.
    d = r - table.z[beam]
    occupied = (np.abs(d) <= half_cell) & in_view
    # no return clear only to c: free up to c, vacuous beyond
    free = (d < -half_cell) & (r <= table.free_limit[beam]) & in_view
    # Omega = 7; minus 3 gives F = 4, minus 4 gives {H,O} = 3 (the two exclude each other).
    focal = np.full(r.shape, OMEGA, dtype=np.uint8)
    focal -= free.view(np.uint8) * np.uint8(OMEGA - F)
    focal -= occupied.view(np.uint8) * np.uint8(OMEGA - OCCUPIED)
    return focal, in_view
