"""The audio sensor grid ``m_a`` (spec section 2): H on the cones of the sound sources' bearings."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.errors import SensorError
from evlog.evidence.focal_sets import OMEGA, H
from evlog.evidence.support import Bounds, SimpleSupportGrid, union_bounds
from evlog.measurements import GridGeometry, SoundSources, StaticMap
from evlog.sensors.geometry import (
    ANGLE_TOLERANCE,
    LENGTH_TOLERANCE,
    CellCentres,
    Window,
    farthest_corner,
    sector_bounds,
    window_bounds,
)
from evlog.sensors.model_params import AudioParams, MapParams
from evlog.sensors.walls import cells_without_humans

__all__ = ["AudioGrid", "AudioModel"]


@dataclass(frozen=True, slots=True)
class AudioGrid:
    """One frame's audio sensor grid and what became of its sources."""

    grid: SimpleSupportGrid
    kept: int = 0
    """Sources whose cone was drawn (energy at least ``audio.min_energy``)."""
    faint: int = 0
    """Sources ignored for an energy below ``audio.min_energy`` (or NaN)."""
    not_finite: int = 0
    """Sources ignored for a NaN or infinite bearing."""


class AudioModel:
    """Builds ``m_a`` frame after frame on one grid.

    ``geometry``: the world grid. ``params``: the ``audio`` config section.
    ``static_map`` and ``map_params``: the walls that may forbid H
    (``map.walls_exclude_humans``). The cell centres are computed here once.

    A source of energy at least ``audio.min_energy`` at bearing θ in the array's frame
    points, in the world, at ``θ + yaw`` of the array's pose. Every cell whose centre lies
    in ``|wrap(bearing(cell) - (θ + yaw))| <= audio.cone / 2`` and within
    ``audio.max_range`` (None: to the grid's edge) gets H with mass ``audio.human`` (paper
    section 3.2: "all the cells in the spatial zone of detection receive the same bba").
    Several sources: the union of their cones, one bba, not combined conjunctively. The
    array's own cell, every cell outside the cones, and silence are vacuous; with
    ``map.walls_exclude_humans``, wall cells too.
    """

    __slots__ = ("_centres", "_no_humans", "params")

    def __init__(
        self,
        geometry: GridGeometry,
        params: AudioParams | None = None,
        static_map: StaticMap | None = None,
        map_params: MapParams | None = None,
    ) -> None:
        self.params = params if params is not None else AudioParams()
        self._centres = CellCentres(geometry)
        self._no_humans = cells_without_humans(
            geometry, static_map, map_params if map_params is not None else MapParams()
        )

    @property
    def geometry(self) -> GridGeometry:
        """The grid the model fills."""
        return self._centres.geometry

    def grid(self, sound: SoundSources | None) -> AudioGrid:
        """The sensor grid of one frame; ``sound=None`` is silence (a vacuous grid).

        Raises :class:`~evlog.errors.SensorError` when bearings and energies differ
        in length or the array's pose is not finite.
        """
        geometry = self.geometry
        if sound is None:
            return AudioGrid(SimpleSupportGrid.vacuous(geometry.shape))
        bearings = np.asarray(sound.bearings, dtype=np.float64)
        energies = np.asarray(sound.energies, dtype=np.float64)
        if bearings.ndim != 1 or bearings.shape != energies.shape:
            raise SensorError(
                f"sound sources need one energy per bearing, got bearings of shape "
                f"{bearings.shape} and energies of shape {energies.shape}"
            )
        pose = sound.pose
        if not all(math.isfinite(v) for v in (pose.x, pose.y, pose.yaw)):
            raise SensorError(f"microphone array pose must be finite, got {pose!r}")

        finite = np.isfinite(bearings)
        loud = energies >= self.params.min_energy
        kept = finite & loud
        cones = [self._cone(pose.x, pose.y, float(b) + pose.yaw) for b in bearings[kept]]
        cones = [(window, inside) for window, inside in cones if inside.size]
        bounds: Bounds = (0, 0, 0, 0)
        for window, _ in cones:
            bounds = union_bounds(bounds, window_bounds(window))
        first_row, end_row, first_col, end_col = bounds
        size = (end_row - first_row, end_col - first_col)
        focal = np.full(size, OMEGA, dtype=np.uint8)
        mass = np.zeros(size, dtype=np.float32)
        for (rows, cols), in_cone in cones:  # one pass per source, each over its cone's cells
            inside = in_cone if self._no_humans is None else in_cone & ~self._no_humans[rows, cols]
            # The union of the cones: a cell in two cones gets the one bba once.
            box = (
                slice(rows.start - first_row, rows.stop - first_row),
                slice(cols.start - first_col, cols.stop - first_col),
            )
            focal[box][inside] = H
            mass[box][inside] = self.params.human
        own = geometry.cell_of(pose.x, pose.y)
        if own is not None and first_row <= own[0] < end_row and first_col <= own[1] < end_col:
            focal[own[0] - first_row, own[1] - first_col] = OMEGA
            mass[own[0] - first_row, own[1] - first_col] = 0.0
        return AudioGrid(
            SimpleSupportGrid.in_box(geometry.shape, bounds, focal, mass),
            kept=int(kept.sum()),
            faint=int((finite & ~loud).sum()),
            not_finite=int((~finite).sum()),
        )

    def _cone(self, x: float, y: float, direction: float) -> tuple[Window, NDArray[np.bool_]]:
        """The cells of one cone from ``(x, y)`` pointing at world bearing ``direction``.

        Returns the window of the cone's bounding box and ``inside``: ``(h, w)`` bool,
        the window's cells whose centre is in the cone (and within ``audio.max_range``).
        """
        half = self.params.half_cone
        max_range = self.params.max_range
        reach = max_range if max_range is not None else farthest_corner(self.geometry, x, y)
        window = self._centres.window(
            sector_bounds(x, y, direction - half, 2.0 * half, reach + LENGTH_TOLERANCE)
        )
        dx, dy = self._centres.offsets(window, x, y)
        # |wrap(bearing - direction)| <= half, with bearing in [-pi, pi] and direction
        # wrapped into [-pi, pi]: the difference a is within a turn, so |wrap(a)| is
        # |a| or 2 pi - |a|.
        a = np.abs(np.arctan2(dy, dx) - math.remainder(direction, math.tau))
        limit = half + ANGLE_TOLERANCE
        inside = (a <= limit) | (a >= math.tau - limit)
        if max_range is not None:
            inside &= np.hypot(dx, dy) <= max_range + LENGTH_TOLERANCE
        return window, inside
