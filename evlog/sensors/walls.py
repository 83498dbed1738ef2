"""The static map's walls as cells that hold no human: ``map.walls_exclude_humans``.

The rule and why: docs/architecture.md, "A wall holds no human".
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
