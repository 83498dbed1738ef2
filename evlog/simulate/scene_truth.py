"""Ground truth of a simulated scene: each cell's true class at one instant."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from evlog.cell_classes import CellClass, footprint
from evlog.measurements import GridGeometry
from evlog.simulate.world import AgentState

__all__ = ["class_grid"]


def class_grid(
    geometry: GridGeometry, static_map: NDArray[np.bool_], agents: Sequence[AgentState]
) -> NDArray[np.uint8]:
    """``(rows, cols)`` uint8 :class:`CellClass` of every cell at one instant.

    ``static_map``: ``(rows, cols)`` True on the map's obstacles.

    The static map's cells are static objects; an agent takes the cells of its footprint
    (:func:`evlog.cell_classes.footprint`) with the static or mobile class of its kind
    (:class:`~evlog.simulate.scenario.GroundTruthSpec` says when it is static). Humans are
    painted last: where a person and an object share a cell, the cell is human.
    """
    classes = np.where(static_map, CellClass.STATIC_OBJECT, CellClass.FREE).astype(np.uint8)
    painting_order = sorted(agents, key=lambda agent: agent.spec.kind == "human")
    for agent in painting_order:
        if agent.spec.kind == "human":
            value = CellClass.STATIC_HUMAN if agent.static else CellClass.MOBILE_HUMAN
        else:
            value = CellClass.STATIC_OBJECT if agent.static else CellClass.MOBILE_OBJECT
        for row, col in footprint(geometry, agent.x, agent.y, agent.spec.radius):
            classes[row, col] = value
    return classes
