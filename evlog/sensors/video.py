"""The video + depth sensor grid ``m_v`` (spec section 2, paper section 3.2): depth, then people.

The cases are :class:`VideoDepthModel`'s; docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.errors import SensorError
from evlog.evidence.focal_sets import OMEGA, OMEGA_SIZE, F, H
from evlog.evidence.support import SimpleSupportGrid
from evlog.measurements import DepthScan, GridGeometry, HumanDetections, StaticMap
from evlog.sensors._depth_kernel import depth_window
from evlog.sensors._even_beams import depth_window_even
from evlog.sensors.end_points import mark_end_points
from evlog.sensors.geometry import (
    ANGLE_TOLERANCE,
    LENGTH_TOLERANCE,
    CellCentres,
    Window,
    angle_from,
    sector_bounds,
    window_bounds,
)
from evlog.sensors.inverse_sensor_model import (
    OCCUPIED,
    BeamTable,
    DepthReadingCounts,
    beam_table,
    depth_verdict,
)
from evlog.sensors.model_params import MapParams, VideoParams
from evlog.sensors.walls import cells_without_humans

__all__ = ["DetectionCounts", "VideoDepthModel", "VideoGrid"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class DetectionCounts:
    """What became of a frame's human detections; they add up to the detections given."""

    placed: int = 0
    """Detections that put H in their cell (two in one cell count twice)."""
    out_of_view: int = 0
    """Cell outside the field of view, beyond ``max_range``, or the sensor's own cell."""
    off_grid: int = 0
    """Position outside the grid."""
    on_wall: int = 0
    """Cell on a static-map wall with ``map.walls_exclude_humans`` on."""
    not_finite: int = 0
    """Position with a NaN or infinite coordinate."""

    @property
    def ignored(self) -> int:
        """Detections that put nothing in the grid."""
        return self.out_of_view + self.off_grid + self.on_wall + self.not_finite


@dataclass(frozen=True, slots=True)
class VideoGrid:
    """One frame's video + depth sensor grid and what the model made of its inputs."""

    grid: SimpleSupportGrid
    readings: DepthReadingCounts
    detections: DetectionCounts


class VideoDepthModel:
    """Builds ``m_v`` frame after frame on one grid.

    ``geometry``: the world grid the sensor grids lie on. ``params``: the ``video``
    config section. ``static_map`` and ``map_params``: the walls that may forbid H
    (``map.walls_exclude_humans``). The cell centres are computed here once.

    Per cell, in order of precedence:

    ======================================================  =======  ================
    cell                                                    focal    mass
    ======================================================  =======  ================
    outside the field of view, ``r > max_range``, or the     Omega    (vacuous)
    sensor's own cell
    holds a human detection                                 H        ``video.human``
    otherwise: the depth beam's verdict                     {H,O},   ``video.occupied``,
    (:mod:`evlog.sensors.inverse_sensor_model`)             F or     ``video.free``
                                                            Omega
    ======================================================  =======  ================

    "In the field of view and range" is decided, as every case of the table, from the
    cell's centre: a detection whose cell is out of view is ignored and counted. A
    detection takes its cell whatever its beam says: free, occluded (a person in another
    one's shadow), or an invalid reading. With ``map.walls_exclude_humans`` a detection
    on a wall cell is dropped instead (:mod:`evlog.sensors.walls`).
    """

    __slots__ = (
        "_bearing",
        "_centres",
        "_deferred",
        "_mass_of",
        "_no_humans",
        "_range",
        "_seen",
        "_where",
        "params",
    )

    def __init__(
        self,
        geometry: GridGeometry,
        params: VideoParams | None = None,
        static_map: StaticMap | None = None,
        map_params: MapParams | None = None,
    ) -> None:
        self.params = params if params is not None else VideoParams()
        self._centres = CellCentres(geometry)
        self._no_humans = cells_without_humans(
            geometry, static_map, map_params if map_params is not None else MapParams()
        )
        # Mass of each focal set, indexed by bitmask; 0 for Omega (vacuous).
        mass_of = np.zeros(OMEGA_SIZE, dtype=np.float32)
        mass_of[H] = self.params.human
        mass_of[OCCUPIED] = self.params.occupied
        mass_of[F] = self.params.free
        self._mass_of = mass_of
        # Scratch for uneven beams: each window cell's range and world bearing from
        # the sensor, kept between frames (a sensor that stays where it is reuses
        # them whatever its heading and beams); allocated on first use.
        self._range = np.empty(0, dtype=np.float64)
        self._bearing = np.empty(0, dtype=np.float64)
        self._seen: tuple[Window, float, float] | None = None
        self._where: tuple[Window, float, float] | None = None
        """The last frame's window and sensor position."""
        # Scratch for the flat indices of the cells the even-beam kernel defers.
        self._deferred = np.empty(0, dtype=np.intp)

    @property
    def geometry(self) -> GridGeometry:
        """The grid the model fills."""
        return self._centres.geometry

    def grid(self, scan: DepthScan, humans: HumanDetections) -> VideoGrid:
        """The sensor grid of one frame: depth beams and detections, spec section 2.

        Raises :class:`~evlog.errors.SensorError` for a scan no model can read (see
        :func:`~evlog.sensors.inverse_sensor_model.beam_table`), a pose that is not
        finite, or a scan whose ``range_max`` cannot serve as ``max_range``.
        """
        geometry = self.geometry
        pose = scan.pose
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw)):
            raise SensorError(f"depth sensor pose must be finite, got {pose!r}")
        max_range = self.params.max_range
        if max_range is None:
            if not (math.isfinite(scan.range_max) and scan.range_max > 0.0):
                raise SensorError(
                    f"depth scan range_max {scan.range_max!r} cannot be the model's "
                    f"max_range; set video.max_range"
                )
            max_range = scan.range_max
        table, readings = beam_table(scan, max_range)

        # bearings from the first beam; the view reaches half an increment before it
        first = pose.yaw + float(scan.angles[0])
        window = self._centres.window(
            sector_bounds(pose.x, pose.y, first - table.lead, table.width, max_range)
        )
        # Only the window can hold evidence: the rest of the grid stays vacuous.
        size = (window[0].stop - window[0].start, window[1].stop - window[1].start)
        focal_seen = np.full(size, OMEGA, dtype=np.uint8)
        mass_seen = np.zeros(size, dtype=np.float32)
        in_view = self._decide(table, window, pose.x, pose.y, first, focal_seen, mass_seen)
        mark_end_points(
            self.params.depth_model, scan, table, geometry, window, focal_seen, mass_seen,
            in_view, self.params.occupied,
        )  # fmt: skip

        own = geometry.cell_of(pose.x, pose.y)
        rows, cols = window
        if (
            own is not None
            and rows.start <= own[0] < rows.stop
            and cols.start <= own[1] < cols.stop
        ):
            focal_seen[own[0] - rows.start, own[1] - cols.start] = OMEGA
            mass_seen[own[0] - rows.start, own[1] - cols.start] = 0.0
            in_view[own[0] - rows.start, own[1] - cols.start] = False

        detections = self._place_humans(focal_seen, mass_seen, humans, window, in_view)
        grid = SimpleSupportGrid.in_box(
            geometry.shape, window_bounds(window), focal_seen, mass_seen
        )
        return VideoGrid(grid, readings, detections)

    def _decide(
        self,
        table: BeamTable,
        window: Window,
        x: float,
        y: float,
        first: float,
        focal: NDArray[np.uint8],
        mass: NDArray[np.float32],
    ) -> NDArray[np.bool_]:
        """Fill the window's ``focal`` and ``mass`` from the depth beams; its cells in view.

        ``first``: the first beam's world bearing. Evenly spaced beams or a single one
        go through the even-beam kernel (:func:`~evlog.sensors._even_beams.depth_window_even`:
        no trigonometry per cell), which leaves the cells a rounding error from a
        boundary to :func:`~evlog.sensors._depth_kernel.depth_window` on numpy's ``hypot``
        and ``arctan2``; uneven beams go through :func:`depth_verdict`, each cell's
        range and bearing kept in the model's scratch while the sensor stays put. All
        decide alike to the bit.
        """
        rows, cols = window
        h, w = rows.stop - rows.start, cols.stop - cols.start
        in_view = np.empty((h, w), dtype=np.bool_)
        single = table.directions.size == 1
        dx, dy = self._centres.offsets(window, x, y)
        if table.step is None and not single:
            r, bearing = self._ranges_and_bearings(window, x, y, dx, dy)
            phi = angle_from(bearing, first, table.lead)
            focal_seen, seen = depth_verdict(table, r, phi, self.geometry.resolution)
            focal[...] = focal_seen
            mass[...] = self._mass_of[focal_seen]
            in_view[...] = seen
            return in_view
        arguments = (
            table.z,
            table.free_limit,
            math.remainder(first, math.tau),
            -table.lead - ANGLE_TOLERANCE,
            0.0 if single else float(table.step or 0.0),
            table.full_circle,
            table.reach + ANGLE_TOLERANCE if single else table.reach - ANGLE_TOLERANCE,
            single,
            table.max_range + LENGTH_TOLERANCE,
            self.geometry.resolution / 2.0 + LENGTH_TOLERANCE,
            self._mass_of,
        )
        stayed = self._where == (window, x, y)
        self._where = (window, x, y)
        if stayed:
            # a sensor standing still: its kept ranges and bearings cost less to read
            # than the cheap tests cost to run
            r, bearing = self._ranges_and_bearings(window, x, y, dx, dy)
            depth_window(r, bearing, *arguments, focal, mass, in_view)
            return in_view
        if self._deferred.size < h * w:
            self._deferred = np.empty(h * w, dtype=np.intp)
        count = depth_window_even(dx[0], dy[:, 0], *arguments, focal, mass, in_view, self._deferred)
        if count:
            # the cells a hair from a boundary: numpy's range and bearing decide
            flat = self._deferred[:count]
            i, j = flat // w, flat % w
            ddx, ddy = dx[0, j], dy[i, 0]
            r = np.hypot(ddx, ddy)[np.newaxis, :]
            bearing = np.arctan2(ddy, ddx)[np.newaxis, :]
            f = np.empty((1, count), dtype=np.uint8)
            m = np.empty((1, count), dtype=np.float32)
            v = np.empty((1, count), dtype=np.bool_)
            depth_window(r, bearing, *arguments, f, m, v)
            focal[i, j] = f[0]
            mass[i, j] = m[0]
            in_view[i, j] = v[0]
        return in_view

    def _ranges_and_bearings(
        self, window: Window, x: float, y: float, dx: FloatArray, dy: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """``(h, w)`` each window cell's range and world bearing, kept while the sensor stays."""
        h, w = dy.shape[0], dx.shape[1]
        if self._range.size < h * w:
            self._range = np.empty(self.geometry.rows * self.geometry.cols, dtype=np.float64)
            self._bearing = np.empty_like(self._range)
            self._seen = None
        r = self._range[: h * w].reshape(h, w)
        bearing = self._bearing[: h * w].reshape(h, w)
        if self._seen != (window, x, y):
            np.hypot(dx, dy, out=r)
            np.arctan2(dy, dx, out=bearing)
            self._seen = (window, x, y)
        return r, bearing

    def _place_humans(
        self,
        focal: NDArray[np.uint8],
        mass: NDArray[np.float32],
        humans: HumanDetections,
        window: tuple[slice, slice],
        in_view: NDArray[np.bool_],
    ) -> DetectionCounts:
        """Put H in the cells of the detections in view; count the others.

        ``focal``, ``mass`` and ``in_view``: ``(h, w)`` the window's focal sets and
        masses (changed in place) and cells in view; every cell in view lies in the window.
        """
        positions = np.asarray(humans.positions, dtype=np.float64).reshape(-1, 2)
        if positions.shape[0] == 0:
            return DetectionCounts()
        g = self.geometry
        finite = np.all(np.isfinite(positions), axis=1)
        col_f = np.floor((positions[:, 0] - g.origin_x) / g.resolution)
        row_f = np.floor((positions[:, 1] - g.origin_y) / g.resolution)
        on_grid = finite & (col_f >= 0) & (col_f < g.cols) & (row_f >= 0) & (row_f < g.rows)
        col = np.where(on_grid, col_f, 0).astype(np.intp)
        row = np.where(on_grid, row_f, 0).astype(np.intp)

        rows, cols = window
        in_window = (
            (row >= rows.start) & (row < rows.stop) & (col >= cols.start) & (col < cols.stop)
        )
        seen = np.zeros(row.shape, dtype=np.bool_)
        inside = on_grid & in_window
        seen[inside] = in_view[row[inside] - rows.start, col[inside] - cols.start]
        on_wall = np.zeros(row.shape, dtype=np.bool_)
        if self._no_humans is not None:
            on_wall[seen] = self._no_humans[row[seen], col[seen]]
        placed = seen & ~on_wall
        focal[row[placed] - rows.start, col[placed] - cols.start] = H
        mass[row[placed] - rows.start, col[placed] - cols.start] = self._mass_of[H]
        return DetectionCounts(
            placed=int(placed.sum()),
            out_of_view=int((on_grid & ~seen).sum()),
            off_grid=int((finite & ~on_grid).sum()),
            on_wall=int(on_wall.sum()),
            not_finite=int((~finite).sum()),
        )
