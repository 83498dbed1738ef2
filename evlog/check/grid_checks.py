"""Expectations on the grid: labels, decisions and field ranges of cells at a frame.

docs/export_check.md#evlog-check-a-ci-gate-on-runs.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
from numpy.typing import NDArray

from evlog.check.expectations import DECISIONS, GridExpectation, Place
from evlog.check.outcome import FrameView, Outcome
from evlog.errors import ConfigError
from evlog.evidence import theta_name, theta_set
from evlog.measurements import GridGeometry
from evlog.output.grid_fields import field_values

__all__ = ["GridCheck", "place_cells"]

_TOLERANCE = 1e-6
_DECISION_NAMES = {value: name for name, value in DECISIONS.items()}


def place_cells(
    place: Place, geometry: GridGeometry, where: str
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(rows, cols)`` index arrays of the cells of ``place`` on ``geometry``.

    A region in metres holds the cells whose centre lies in it, edges included.
    """
    if place.kind == "point":
        cell = geometry.cell_of(*place.a)
        if cell is None:
            raise ConfigError(f"{where}: {place} lies outside the run's grid")
        return np.array([cell[0]]), np.array([cell[1]])
    if place.kind == "cell":
        row, col = int(place.a[0]), int(place.a[1])
        if row >= geometry.rows or col >= geometry.cols:
            raise ConfigError(
                f"{where}: {place} lies outside the run's {geometry.rows} x {geometry.cols} grid"
            )
        return np.array([row]), np.array([col])
    assert place.b is not None
    if place.kind == "cells":
        (r0, r1), (c0, c1) = (int(v) for v in place.a), (int(v) for v in place.b)
        if r1 >= geometry.rows or c1 >= geometry.cols:
            raise ConfigError(
                f"{where}: region {place} goes beyond the run's {geometry.rows} x "
                f"{geometry.cols} grid"
            )
        rows, cols = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
        return rows.ravel(), cols.ravel()
    xs, ys = geometry.cell_centres()
    eps = 1e-9
    in_x = np.flatnonzero((xs >= place.a[0] - eps) & (xs <= place.a[1] + eps))
    in_y = np.flatnonzero((ys >= place.b[0] - eps) & (ys <= place.b[1] + eps))
    if not in_x.size or not in_y.size:
        raise ConfigError(f"{where}: region {place} holds no cell centre of the run's grid")
    rows, cols = np.meshgrid(in_y, in_x, indexing="ij")
    return rows.ravel(), cols.ravel()


class GridCheck:
    """Evaluates one :class:`GridExpectation` while the run's frames go by."""

    def __init__(self, expectation: GridExpectation, geometry: GridGeometry) -> None:
        self.expectation = expectation
        self.rows, self.cols = place_cells(expectation.place, geometry, expectation.where)
        self._labels = {theta_set(name) for name in expectation.condition.labels}
        self._decisions = {DECISIONS[name] for name in expectation.condition.decisions}
        self._best: tuple[float, Outcome] | None = None
        self._stamps: list[int] = []
        self._last_index = -1

    def _distance(self, view: FrameView) -> float:
        when = self.expectation.when
        if when.kind == "frame":
            return 0.0 if view.grid.index == int(when.value) else math.inf
        if when.kind == "time":
            return abs(view.grid.time_s - when.value)
        return abs(view.grid.stamp_ns * 1e-9 - when.value)

    def offer(self, view: FrameView) -> None:
        """Evaluate the frame if it is nearer the expectation's time than the best yet."""
        self._stamps.append(view.grid.stamp_ns)
        self._last_index = view.grid.index
        distance = self._distance(view)
        if math.isfinite(distance) and (self._best is None or distance < self._best[0]):
            self._best = (distance, self._evaluate(view))

    def _evaluate(self, view: FrameView) -> Outcome:
        grid = view.grid
        rows, cols = self.rows, self.cols
        ok = np.ones(rows.size, dtype=bool)
        measured: list[str] = []
        label = grid.label[rows, cols]
        if self._labels:
            ok &= np.isin(label, list(self._labels))
        if self._decisions:
            ok &= np.isin(grid.decision[rows, cols], list(self._decisions))
        masses = grid.masses[:, rows, cols]
        layers = tuple(layer[rows, cols] for layer in grid.layers())
        values = {}
        for name, lo, hi in self.expectation.condition.ranges:
            value = np.asarray(field_values(name, masses, layers), dtype=np.float64)
            values[name] = value
            ok &= (value >= lo - _TOLERANCE) & (value <= hi + _TOLERANCE)
        frame = f"frame {grid.index}, t = {grid.time_s:.2f} s"
        if rows.size == 1:
            if self._labels:
                measured.append(f"label {theta_name(int(label[0]))}")
            if self._decisions:
                measured.append(f"decision {_DECISION_NAMES[int(grid.decision[rows, cols][0])]}")
            measured += [f"{name} {value[0]:.3f}" for name, value in values.items()]
            return Outcome(
                self.expectation.name, bool(ok[0]), f"{', '.join(measured)} at frame {grid.index}",
                str(self.expectation.condition), frame,
            )  # fmt: skip
        count = int(ok.sum())
        low, high = self.expectation.count or (rows.size, rows.size)
        passed = (low is None or count >= low) and (high is None or count <= high)
        common = Counter(theta_name(int(m)) for m in label).most_common(3)
        labels = ", ".join(f"{name} {n}" for name, n in common)
        return Outcome(
            self.expectation.name, passed, f"{count} of {rows.size} cells at frame {grid.index}",
            f"{_bounds(low, high, rows.size)} cells with {self.expectation.condition}",
            f"{frame}; most common labels: {labels}",
        )  # fmt: skip

    def outcome(self) -> Outcome:
        """The outcome at the chosen frame, or a failure naming why there was none."""
        e = self.expectation
        if self._best is None:
            return Outcome(
                e.name,
                passed=False,
                measured=f"no {e.when}",
                threshold=str(e.condition),
                detail=f"the run's frames with a grid go up to {self._last_index}",
            )
        distance, outcome = self._best
        periods = np.diff(self._stamps) * 1e-9
        slack = 0.5 * float(np.median(periods)) if periods.size else 0.5
        if e.when.kind != "frame" and distance > slack + 1e-9:
            return Outcome(
                e.name,
                passed=False,
                measured=f"no frame near {e.when}",
                threshold=outcome.threshold,
                detail=f"the nearest frame is {distance:.3f} s away",
            )
        return outcome


def _bounds(low: int | None, high: int | None, size: int) -> str:
    if low == high == size:
        return f"all {size}"
    if low == high:
        return f"exactly {low}"
    if high is None:
        return f">= {low}"
    if low is None:
        return f"<= {high}"
    return f"{low}..{high}"
