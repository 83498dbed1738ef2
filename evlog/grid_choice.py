"""Which grid a run uses: the static map's, the config's, or one chosen from the trajectory.

The rules: docs/recordings.md#grids-nan-and-inf-returns-and-clocks.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final

from evlog.config import DEFAULT_RESOLUTION, Config, GridParams, Tree, load_config
from evlog.errors import ConfigError, RecordingError
from evlog.measurements import GridGeometry
from evlog.recording.extent import Bounds, SensorExtent, sensor_extent
from evlog.recording.poses import frame_name
from evlog.recording.reach import REACH_PERCENTILE

if TYPE_CHECKING:
    from evlog.recording.reader import Recording
    from evlog.recording.roles import RoleAssignment

__all__ = [
    "GridChoice",
    "choose_grid",
    "describe_grid",
    "grid_over",
    "map_frame",
    "needs_extent",
    "place_map",
    "resolution_that_fits",
    "with_grid",
]

_log = logging.getLogger(__name__)

_EPS = 1e-9
"""Cells: a bound this close to a cell edge is on it (float noise of ``k * 0.05``)."""
MAP_CUT_SHARE: Final = 0.25
"""A map is cut to what the sensor sees only when that is at most this share of its
cells (the run then costs at least 4x less): a map the sensor sees much of keeps its
own grid, and its cells their indices."""


@dataclass(frozen=True, slots=True)
class GridChoice:
    """The grid of a run and where it came from."""

    geometry: GridGeometry
    source: str
    """``the trajectory``, ``config grid.*``, ``the recording's map topic``, ..."""
    chosen: bool
    """Whether evlog chose any of ``size``, ``origin`` or ``resolution`` itself (then the
    run's config records them: :func:`with_grid`)."""
    margin: str | None = None
    """The margin around the trajectory and where it comes from (:func:`reach_line`),
    for a grid chosen from the trajectory or cut from the map."""
    map_cells: tuple[int, int, int, int] | None = None
    """``(first row, end row, first column, end column)`` of the static map's cells the
    grid keeps, when it is the map cut to what the sensor sees."""

    @property
    def line(self) -> str:
        """What was chosen, for the log (:func:`describe_grid`)."""
        return describe_grid(self.geometry, self.source)


def _metres(value: float) -> str:
    """``-7.0``, ``11.05``: at least one decimal, no float noise."""
    text = f"{value:.6f}".rstrip("0")
    return text + "0" if text.endswith(".") else text


def describe_grid(geometry: GridGeometry, source: str) -> str:
    """``grid 520 rows x 360 columns of 0.05 m, from the trajectory: x -7.0..11.0 m, y ...``."""
    g = geometry
    x_end, y_end = g.origin_x + g.cols * g.resolution, g.origin_y + g.rows * g.resolution
    return (
        f"grid {g.rows} rows x {g.cols} columns of {g.resolution:g} m, from {source}: "
        f"x {_metres(g.origin_x)}..{_metres(x_end)} m, y {_metres(g.origin_y)}..{_metres(y_end)} m"
    )


def _snap(value: float, resolution: float) -> float:
    """``value`` as a whole multiple of ``resolution``, without float noise."""
    return round(round(value / resolution) * resolution, 9)


def grid_over(bounds: Bounds, resolution: float) -> GridGeometry:
    """The smallest grid of whole cells on multiples of ``resolution`` covering ``bounds``."""
    first_col = math.floor(bounds.x_min / resolution + _EPS)
    first_row = math.floor(bounds.y_min / resolution + _EPS)
    cols = max(math.ceil(bounds.x_max / resolution - _EPS) - first_col, 1)
    rows = max(math.ceil(bounds.y_max / resolution - _EPS) - first_row, 1)
    return GridGeometry(
        rows,
        cols,
        resolution,
        round(first_col * resolution, 9),
        round(first_row * resolution, 9),
    )


def _sized(size: tuple[float, float], origin: tuple[float, float], res: float) -> GridGeometry:
    cols, rows = max(round(size[0] / res), 1), max(round(size[1] / res), 1)
    return GridGeometry(rows, cols, res, origin[0], origin[1])


def _extent(geometry: GridGeometry) -> Bounds:
    g = geometry
    return Bounds(
        g.origin_x,
        g.origin_x + g.cols * g.resolution,
        g.origin_y,
        g.origin_y + g.rows * g.resolution,
    )


def resolution_that_fits(bounds: Bounds, max_cells: int) -> float | None:
    """The finest resolution of two significant digits whose grid over ``bounds`` fits.

    None when none does: a grid on multiples of its resolution needs two cells along
    an axis where ``bounds`` straddle 0, whatever the resolution.
    """
    width = max(bounds.x_max - bounds.x_min, 1e-9)
    height = max(bounds.y_max - bounds.y_min, 1e-9)
    candidate = math.sqrt(width * height / max_cells)
    digits = 10.0 ** (math.floor(math.log10(candidate)) - 1)
    steps = math.ceil(candidate / digits - _EPS)
    largest = 2 * max(width, height, abs(bounds.x_min), abs(bounds.y_min))
    while (resolution := round(steps * digits, 12)) <= largest:
        if _cells(grid_over(bounds, resolution)) <= max_cells:
            return resolution
        steps += 1
        if steps >= 100:  # keep two significant digits
            steps, digits = 10, digits * 10
    return None


def _cells(geometry: GridGeometry) -> int:
    return geometry.rows * geometry.cols


def _check_size(choice: GridChoice, max_cells: int, where: str) -> None:
    g = choice.geometry
    if _cells(g) <= max_cells:
        return
    bounds = _extent(g)
    fits = resolution_that_fits(bounds, max_cells)
    others = "raise grid.max_cells, or set grid.size and grid.origin"
    if fits is None:
        hint = f"no resolution fits that extent: {others}"
    else:
        hint = f"grid.resolution={fits:g} would fit that extent (or {others})"
    raise ConfigError(
        f"{where}: the {describe_grid(g, choice.source)} is {_cells(g):,} cells, over "
        f"grid.max_cells = {max_cells:,}; {hint}"
    )


def _from_map(params: GridParams, map_geometry: GridGeometry) -> GridGeometry:
    """The grid of ``params`` with what it lacks taken from the static map's grid."""
    m = map_geometry
    res = params.resolution or m.resolution
    if params.size is None and params.origin is None:
        if res == m.resolution:
            return m
        return grid_over(_extent(m), res)
    origin = params.origin or (m.origin_x, m.origin_y)
    far = _extent(m)
    size = params.size or (far.x_max - origin[0], far.y_max - origin[1])
    if min(size) <= 0:
        raise ConfigError(
            f"grid.origin {list(origin)!r} is beyond the static map's far corner "
            f"({far.x_max:g}, {far.y_max:g}): set grid.size too"
        )
    return _sized(size, origin, res)


def _reach(extent: SensorExtent, params: GridParams, max_range: float | None) -> float:
    """How far past its positions the grid reaches.

    The reach its returns show (:attr:`SensorExtent.observed_reach`, else its
    ``range_max``), at most ``video.max_range`` and ``grid.auto_margin``.
    """
    observed = extent.observed_reach if extent.observed_reach is not None else math.inf
    return min(observed, extent.range_max, max_range or math.inf, params.auto_margin)


def reach_line(extent: SensorExtent, margin: float) -> str:
    """What the grid's margin is, for the report: ``grid margin 8.02 m: 99 % of ...``."""
    if extent.observed_reach is None:
        return f"grid margin {margin:g} m: the sensor's range_max {extent.range_max:g} m"
    return (
        f"grid margin {margin:g} m: {REACH_PERCENTILE:g} % of the {extent.returns} finite "
        f"returns read lie within {extent.observed_reach:g} m (range_max "
        f"{extent.range_max:g} m, grid.auto_margin bounds it)"
    )


def _from_trajectory(
    params: GridParams, positions: Bounds, margin: float, where: str, basis: str
) -> tuple[GridGeometry, str]:
    """The grid of ``params`` with what it lacks taken from the sensor's positions.

    ``basis``: what the positions are, for the source (``the trajectory``).
    """
    res = params.resolution or DEFAULT_RESOLUTION
    reached = positions.grown(margin)
    if params.size is None and params.origin is None:
        return grid_over(reached, res), basis
    if params.size is not None:
        centre = ((positions.x_min + positions.x_max) / 2, (positions.y_min + positions.y_max) / 2)
        origin = (
            _snap(centre[0] - params.size[0] / 2, res),
            _snap(centre[1] - params.size[1] / 2, res),
        )
        return _sized(params.size, origin, res), f"grid.size and {basis}"
    assert params.origin is not None
    x, y = params.origin
    if reached.x_max <= x or reached.y_max <= y:
        raise ConfigError(
            f"{where}: grid.origin {[x, y]!r} is beyond the far corner of {basis} "
            f"({reached.x_max:g}, {reached.y_max:g}): set grid.size too"
        )
    far = grid_over(Bounds(x, reached.x_max, y, reached.y_max), res)
    size = (far.cols * res, far.rows * res)
    return _sized(size, (x, y), res), f"grid.origin and {basis}"


def map_frame(recording: Recording, roles: RoleAssignment) -> str | None:
    """The frame of the map topic's first message; None without a map topic or message."""
    if roles.map is None:
        return None
    first = recording.first_message(roles.map)
    return frame_name(first.message.header.frame_id) if first is not None else None


def needs_extent(config: Config, roles: RoleAssignment) -> bool:
    """Whether the grid or the map's placement needs the sensor's trajectory.

    A grid given whole (``grid.size`` and ``grid.origin``) or taken from
    ``grid.map_yaml`` does not; a map topic does, to know whether the depth sensor
    is ever placed in its frame (:func:`place_map`).
    """
    grid = config.grid
    if grid.map_yaml is not None:
        return False
    return roles.map is not None or grid.size is None or grid.origin is None


def place_map(
    recording: Recording, config: Config, roles: RoleAssignment, extent: SensorExtent | None
) -> RoleAssignment:
    """``roles``, with the map topic left out when its frame is not the grid's.

    The map lies under the grid only when the depth sensor is placed in the map's
    frame (:meth:`~evlog.recording.extent.SensorExtent.map_out_of_reach`): a map in
    ``map`` with no ``map -> odom`` link is left out, and the grid is in the root of
    the sensor's tree, as below a TF link on another clock.
    """
    frame = map_frame(recording, roles) if extent is not None else None
    if extent is None or frame is None:
        return roles
    why = extent.map_out_of_reach(frame, config.recording.world_frame)
    if why is None:
        return roles
    _log.debug("map %s left out: %s", roles.map, why)
    return roles.without_map(why)


def _map_cut(
    map_geometry: GridGeometry, seen: Bounds
) -> tuple[GridGeometry, tuple[int, int, int, int]] | None:
    """The static map's cells within ``seen``, on the map's own cells.

    None when they are more than :data:`MAP_CUT_SHARE` of the map's (or none).
    """
    m = map_geometry
    first_col = max(math.floor((seen.x_min - m.origin_x) / m.resolution + _EPS), 0)
    end_col = min(math.ceil((seen.x_max - m.origin_x) / m.resolution - _EPS), m.cols)
    first_row = max(math.floor((seen.y_min - m.origin_y) / m.resolution + _EPS), 0)
    end_row = min(math.ceil((seen.y_max - m.origin_y) / m.resolution - _EPS), m.rows)
    rows, cols = end_row - first_row, end_col - first_col
    if rows < 1 or cols < 1 or rows * cols > MAP_CUT_SHARE * _cells(m):
        return None
    geometry = GridGeometry(
        rows,
        cols,
        m.resolution,
        round(m.origin_x + first_col * m.resolution, 9),
        round(m.origin_y + first_row * m.resolution, 9),
    )
    return geometry, (first_row, end_row, first_col, end_col)


def _cut_map(
    recording: Recording,
    config: Config,
    roles: RoleAssignment,
    extent: SensorExtent | None,
    map_geometry: GridGeometry,
    map_source: str,
) -> GridChoice | None:
    """The static map cut to what the sensor sees along its trajectory, or None.

    What it sees: the box of its positions in the map's frame grown by its reach
    (:func:`_reach`). None when the grid is not the map's alone (some of ``grid.*``
    given), the map does not come with a frame the sensor is placed in, or the cut
    would keep most of the map (:data:`MAP_CUT_SHARE`).
    """
    params = config.grid
    if extent is None or params.size is not None or params.origin is not None:
        return None
    if params.resolution not in (None, map_geometry.resolution):
        return None
    frame = map_frame(recording, roles)
    positions = extent.positions.get(frame) if frame else None
    if extent.fixed:
        positions = extent.positions.get(extent.sensor_frame)
    if positions is None:
        return None
    margin = _reach(extent, params, config.video.max_range)
    cut = _map_cut(map_geometry, positions.grown(margin))
    if cut is None:
        return None
    geometry, cells = cut
    source = f"{map_source}, cut to what the sensor sees (its positions grown by {margin:g} m)"
    return GridChoice(
        geometry, source, chosen=True, margin=reach_line(extent, margin), map_cells=cells
    )


def _trajectory_bounds(
    recording: Recording, config: Config, roles: RoleAssignment, extent: SensorExtent | None
) -> tuple[SensorExtent, Bounds]:
    extent = extent or sensor_extent(recording, config.recording, roles)
    map_frame_id = map_frame(recording, roles)
    named = config.recording.world_frame
    world = extent.world_frame(named, map_frame_id)
    positions = extent.positions.get(world)
    if positions is None and not named:
        # a link on another clock: the frame assembler falls back below it, to the
        # highest frame the sensor reaches without it, as the positions do
        placed = [frame for frame in extent.chain if frame in extent.positions]
        positions = extent.positions[placed[-1]] if placed else None
    if positions is None:
        raise RecordingError(
            f"{recording.path}: the depth sensor's frame {extent.sensor_frame!r} is never "
            f"placed in the world frame {world!r} by the pose topics, so no grid can be "
            "chosen from its trajectory (frames above it: "
            f"{', '.join(sorted(extent.positions)) or 'none'}); set inputs.world_frame, or "
            "grid.size and grid.origin"
        )
    return extent, positions


def choose_grid(
    recording: Recording,
    config: Config,
    roles: RoleAssignment,
    map_geometry: GridGeometry | None,
    map_source: str,
    extent: SensorExtent | None = None,
) -> GridChoice:
    """The grid of a run on ``recording`` (the rules: docs/recordings.md, "Grids without a map").

    ``map_geometry``: the static map's grid, or None without a map; ``map_source``:
    where the map came from, for :attr:`GridChoice.source`; ``extent``: the sensor's
    trajectory when already read (:func:`~evlog.recording.extent.sensor_extent`).

    Raises:
        ConfigError: the grid is over ``grid.max_cells``, or a given origin lies beyond
            what it is to be completed to.
        RecordingError: no grid can be chosen from the trajectory (the sensor is never
            placed in the world frame).

    """
    params = config.grid
    where = str(recording.path)
    if params.size is not None and params.origin is not None:
        res = params.resolution or (map_geometry.resolution if map_geometry else None)
        chosen = res is None
        geometry = _sized(params.size, params.origin, res or DEFAULT_RESOLUTION)
        choice = GridChoice(geometry, "config grid.*", chosen)
    elif map_geometry is not None:
        cut = _cut_map(recording, config, roles, extent, map_geometry, map_source)
        choice = cut or GridChoice(_from_map(params, map_geometry), map_source, chosen=False)
        if cut is None and choice.geometry != map_geometry:
            choice = GridChoice(choice.geometry, f"config grid.* and {map_source}", chosen=True)
    else:
        extent, positions = _trajectory_bounds(recording, config, roles, extent)
        margin = _reach(extent, params, config.video.max_range)
        basis = "the fixed sensor's reach" if extent.fixed else "the trajectory"
        _log.debug(
            "no grid.size and grid.origin, no static map: the depth sensor's positions "
            "x %s..%s m, y %s..%s m, grown by %g m (its reach %g m, grid.auto_margin %g m)",
            _metres(positions.x_min), _metres(positions.x_max), _metres(positions.y_min),
            _metres(positions.y_max), margin, config.video.max_range or extent.observed_reach
            or extent.range_max, params.auto_margin,
        )  # fmt: skip
        geometry, source = _from_trajectory(params, positions, margin, where, basis)
        choice = GridChoice(geometry, source, chosen=True, margin=reach_line(extent, margin))
    _check_size(choice, params.max_cells, where)
    _log.debug(
        "%s; %d cells (grid.max_cells %d)%s",
        choice.line, _cells(choice.geometry), params.max_cells,
        ", written back to the run's config" if choice.chosen else "",
    )  # fmt: skip
    return choice


def with_grid(config: Config, geometry: GridGeometry) -> Config:
    """``config`` with ``grid.resolution``, ``grid.size`` and ``grid.origin`` of ``geometry``."""
    tree: Tree = {section: dict(body) for section, body in config.tree.items()}
    g = geometry
    tree["grid"] |= {
        "resolution": g.resolution,
        "size": [round(g.cols * g.resolution, 9), round(g.rows * g.resolution, 9)],
        "origin": [g.origin_x, g.origin_y],
    }
    return load_config(base=tree, base_name="the chosen grid")
