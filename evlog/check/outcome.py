"""The outcome of one expectation, and the frame view every check looks at."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from matplotlib.path import Path as Polygon
from numpy.typing import NDArray

from evlog.check.ground_truth import TruthFrame
from evlog.export.request import GridFrame
from evlog.measurements import GridGeometry

__all__ = ["Check", "FrameView", "Outcome"]


@dataclass(frozen=True, slots=True)
class Outcome:
    """Whether an expectation held, what was measured, and against what."""

    name: str
    passed: bool
    measured: str
    threshold: str
    detail: str = ""
    """More on the measure (which frame, which agent, counts), for reports."""


class FrameView:
    """One frame of the run with what checks derive from it, computed at most once."""

    def __init__(self, geometry: GridGeometry, grid: GridFrame, truth: TruthFrame | None) -> None:
        self.geometry = geometry
        self.grid = grid
        self.truth = truth
        self._classes: NDArray[np.uint8] | None = None
        self._in_view: NDArray[np.bool_] | None = None

    def classes(self) -> NDArray[np.uint8]:
        """``(rows, cols)`` true CellClass of each cell (the frame must have truth)."""
        assert self.truth is not None
        if self._classes is None:
            self._classes = self.truth.classes()
        return self._classes

    def in_view(self) -> NDArray[np.bool_]:
        """``(rows, cols)`` True where a cell's centre is in the stored field of view.

        All False when the run stores no field of view (made before it did).
        """
        if self._in_view is None:
            corners = self.grid.source.field_of_view
            mask = np.zeros(self.geometry.shape, dtype=bool)
            if corners is not None and len(corners) >= 3:
                xs, ys = self.geometry.cell_centres()
                centres = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
                mask = Polygon(corners).contains_points(centres).reshape(self.geometry.shape)
            self._in_view = mask
        return self._in_view


class Check(Protocol):
    """An expectation being evaluated: it sees every frame, then gives its outcome."""

    def offer(self, view: FrameView) -> None:
        """Look at one frame of the run (frames come in order)."""

    def outcome(self) -> Outcome:
        """The verdict, once every frame has been offered."""
