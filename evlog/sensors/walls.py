"""The static map's walls as cells that cannot hold a human: ``map.walls_exclude_humans``.

The paper, discussing its figure 4 at t = 9, notes that the part of the wall inside
the audio cone ends up with its belief on {Hs} (sound on H, depth on {H,O}: the
conjunction is H, then the staticity check makes it static) and suggests "to include
information from the occupancy grid (e.g. a cell containing a wall cannot receive
belief on H)". With ``map.walls_exclude_humans`` on (default off), evlog does so in
the sensor grids, where the H masses are made:

* **audio**: a wall cell inside a cone gets nothing from it (vacuous), like the
  array's own cell. A sound cannot come from inside a wall; the cone still covers
  the cells in front of and behind the wall.
* **video**: a human detection whose cell is a wall does not take the cell; the cell
  keeps the depth beam's own verdict ({H,O} at a hit, F before it, vacuous behind
  it) and the detection is counted as ``on_wall``. The person the detector saw is in
  front of the wall (a registration error of a cell) or is a picture; the depth
  beam measured the cell independently, so its verdict is the best evidence left.

Two other readings were rejected. Turning the detection's H into {H,O} would claim
an obstacle where the depth beam may have seen free space or nothing at all.
Conditioning the simple support ``m(H) = s`` on "not H" sends ``s`` to the empty
set and, normalised, leaves all the mass on {O,F}, a set no sensor grid holds
(spec section 3 expects H, {H,O}, F, Omega). With the rule above a visible wall gets
{H,O} from depth and nothing from sound, so it refines to {Hs,Hm,Os,Om} and, once
the staticity check fires, settles on {Hs,Os}: the paper's outcome for the rest of
the obstacle. {H,O} carries no belief on H (``bel(H) = 0``): the rule is about
``m(H)``, as the paper's sentence is.

Without a static map, or with the option off, nothing changes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog.errors import SensorError
from evlog.measurements import GridGeometry, StaticMap
from evlog.sensors.model_params import MapParams

__all__ = ["cells_without_humans"]


def cells_without_humans(
    geometry: GridGeometry, static_map: StaticMap | None, params: MapParams
) -> NDArray[np.bool_] | None:
    """The cells that may receive no mass on H: ``(rows, cols)`` bool, or None for none.

    The static map's occupied cells when ``params.walls_exclude_humans`` is on and a
    map is given; None otherwise. Raises :class:`~evlog.errors.SensorError` when the
    map does not lie on the sensor grids' geometry.
    """
    if static_map is None or not params.walls_exclude_humans:
        return None
    if static_map.geometry != geometry:
        raise SensorError(
            f"the static map's grid {static_map.geometry!r} is not the sensor grids' "
            f"grid {geometry!r}; map.walls_exclude_humans needs them equal"
        )
    walls = np.asarray(static_map.occupied, dtype=np.bool_)
    if walls.shape != geometry.shape:
        raise SensorError(
            f"the static map holds {walls.shape} cells, its geometry says {geometry.shape}"
        )
    return walls
