"""The three figures of a run against annotated people, with thresholds.

Their definitions: docs/export_check.md#checks-against-annotated-people.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.check.expectations import MetricExpectation
from evlog.check.outcome import FrameView, Outcome, bounds, share_outcome
from evlog.check.people_truth import AnnotatedPeople, PeopleSource
from evlog.evidence.focal_sets import THETA_F, THETA_MOBILE
from evlog.measurements import GridGeometry

__all__ = ["PeopleScore", "disc", "mobile_labels", "occupied_labels"]

WALL_RETURNS: Final = 5
"""Static structure holds a return of the depth scan in at least this many frames."""
_OFFSETS: Final = ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0))


def mobile_labels(label: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """Where the max-mass label is a mobile set: Hm, Om or {Hm, Om}."""
    mobile: NDArray[np.bool_] = (label != 0) & ((label & ~np.uint8(THETA_MOBILE)) == 0)
    return mobile


def occupied_labels(label: NDArray[np.uint8]) -> NDArray[np.bool_]:
    """Where the max-mass label is occupied: a non-empty subset of {Hs, Hm, Os, Om}."""
    occupied: NDArray[np.bool_] = (label != 0) & ((label & np.uint8(THETA_F)) == 0)
    return occupied


def disc(
    geometry: GridGeometry, x: float, y: float, radius: float
) -> tuple[slice, slice, NDArray[np.bool_]]:
    """The cells whose centre is within ``radius`` of ``(x, y)``, and the cell holding it.

    ``(rows, cols, mask)``: a window of the grid and which of its cells count.
    """
    res = geometry.resolution
    c0 = max(int(np.floor((x - radius - geometry.origin_x) / res)), 0)
    c1 = min(int(np.floor((x + radius - geometry.origin_x) / res)) + 1, geometry.cols)
    r0 = max(int(np.floor((y - radius - geometry.origin_y) / res)), 0)
    r1 = min(int(np.floor((y + radius - geometry.origin_y) / res)) + 1, geometry.rows)
    cx = geometry.origin_x + (np.arange(c0, c1) + 0.5) * res
    cy = geometry.origin_y + (np.arange(r0, r1) + 0.5) * res
    mask = (cx[np.newaxis, :] - x) ** 2 + (cy[:, np.newaxis] - y) ** 2 <= radius**2 + 1e-12
    own = geometry.cell_of(x, y)
    if own is not None and r0 <= own[0] < r1 and c0 <= own[1] < c1:
        mask[own[0] - r0, own[1] - c0] = True
    return slice(r0, r1), slice(c0, c1), mask


class PeopleScore:
    """One figure against annotated people, accumulated frame by frame.

    ``people_mobile``: the annotated positions in view whose cells (within
    ``radius``) hold a mobile label on one of them. ``control_mobile``: the same for
    each position moved by ``control_offset`` along +x, -x, +y and -y, where that
    place is in view and no annotated person of the instant is nearer.
    ``static_mobile``: over the frames of the annotated span, of the cells of static
    structure in view with an occupied label, the share labelled mobile. Static
    structure: farther than ``clearance`` from every annotated position, and holding
    the end point of a return of the frame's depth scan (placed at the run's sensor
    pose) in at least :data:`WALL_RETURNS` frames: what the scans show, whatever the
    model made of it.
    """

    def __init__(
        self,
        expectation: MetricExpectation,
        people: AnnotatedPeople,
        source: PeopleSource,
        geometry: GridGeometry,
        tolerance_s: float,
    ) -> None:
        self.expectation = expectation
        self.people = people
        self.source = source
        self.geometry = geometry
        self.hits = self.counted = self.frames = 0
        self.off_grid = self.out_of_view = 0
        span = (people.instants[0].stamp_ns, people.instants[-1].stamp_ns)
        slack = round(tolerance_s * 1e9)
        self._span = (span[0] - slack, span[1] + slack)
        self._far: NDArray[np.bool_] | None = None
        if expectation.metric == "static_mobile":
            far = np.ones(geometry.shape, dtype=np.bool_)
            for x, y in people.all_positions():
                rows, cols, mask = disc(geometry, float(x), float(y), source.clearance)
                far[rows, cols] &= ~mask
            self._far = far
            self._returns = np.zeros(geometry.shape, dtype=np.int32)
            self._occupied = np.zeros(geometry.shape, dtype=np.int32)
            self._mobile = np.zeros(geometry.shape, dtype=np.int32)

    def _places(self, view: FrameView) -> list[tuple[float, float]]:
        instant = view.people
        assert instant is not None
        positions = instant.positions
        if self.expectation.metric == "people_mobile":
            return [(float(x), float(y)) for x, y in positions]
        d = self.source.control_offset
        places = []
        for x, y in positions:
            for ux, uy in _OFFSETS:
                px, py = float(x) + d * ux, float(y) + d * uy
                nearest = np.hypot(positions[:, 0] - px, positions[:, 1] - py).min()
                if nearest >= d - 1e-9:
                    places.append((px, py))
        return places

    def offer(self, view: FrameView) -> None:
        """Count the frame, if it is one of the expectation's and has people (or is in the span)."""
        if view.grid.index not in self.expectation.frames:
            return
        if self._far is not None:
            if self._span[0] <= view.grid.stamp_ns <= self._span[1]:
                self._offer_static(view)
            return
        if view.people is None:
            return
        self.frames += 1
        in_view = view.in_view()
        mobile = mobile_labels(view.grid.label)
        for x, y in self._places(view):
            cell = self.geometry.cell_of(x, y)
            if cell is None:
                self.off_grid += 1
                continue
            if not in_view[cell]:
                self.out_of_view += 1
                continue
            rows, cols, mask = disc(self.geometry, x, y, self.source.radius)
            self.counted += 1
            self.hits += bool((mobile[rows, cols] & mask).any())

    def _offer_static(self, view: FrameView) -> None:
        occupied = occupied_labels(view.grid.label) & view.in_view()
        self._occupied += occupied
        self._mobile += occupied & mobile_labels(view.grid.label)
        self.frames += 1
        returns = self.people.returns
        pose = view.grid.source.sensor
        scan = None if returns is None else returns.get(view.grid.stamp_ns)
        if scan is None or pose is None:
            self.out_of_view += 1  # a frame whose returns are not known
            return
        g = self.geometry
        x = pose.x + scan[:, 1] * np.cos(pose.yaw + scan[:, 0])
        y = pose.y + scan[:, 1] * np.sin(pose.yaw + scan[:, 0])
        col = np.floor((x - g.origin_x) / g.resolution).astype(np.intp)
        row = np.floor((y - g.origin_y) / g.resolution).astype(np.intp)
        on = (col >= 0) & (col < g.cols) & (row >= 0) & (row < g.rows)
        ends = np.zeros(g.shape, dtype=np.bool_)
        ends[row[on], col[on]] = True
        self._returns += ends

    def _static_counts(self) -> tuple[int, int, int, str]:
        assert self._far is not None
        walls = self._far & (self._returns >= WALL_RETURNS)
        far = self._far & (self._occupied > 0)
        far_share = (
            f"{self._mobile[far].sum() / self._occupied[far].sum():.3f}"
            if self._occupied[far].sum()
            else "undefined"
        )
        detail = (
            f"{int(walls.sum())} cells of static structure over {self.frames} frames of the "
            f"annotated span ({self.out_of_view} without their scan's returns); every "
            f"occupied cell in view farther than {self.source.clearance:g} m from the "
            f"people: {far_share} mobile"
        )
        return (
            int(self._mobile[walls].sum()),
            int(self._occupied[walls].sum()),
            int(walls.sum()),
            detail,
        )

    def value(self) -> float | None:
        """The figure (None: nothing to count)."""
        if self._far is not None:
            hits, base, _, _ = self._static_counts()
            return hits / base if base else None
        return self.hits / self.counted if self.counted else None

    def outcome(self) -> Outcome:
        """The figure against ``min`` / ``max`` (a check without them always passes)."""
        e = self.expectation
        threshold = "" if e.minimum is None and e.maximum is None else bounds(e.minimum, e.maximum)
        if self._far is not None:
            hits, base, _, detail = self._static_counts()
            what = "occupied cell-frames of static structure"
        else:
            hits, base = self.hits, self.counted
            what = "people in view" if e.metric == "people_mobile" else "control places in view"
            detail = (
                f"{self.frames} frames with annotated people, radius {self.source.radius:g} m; "
                f"left out: {self.out_of_view} out of view, {self.off_grid} off the grid"
            )
            if e.metric == "control_mobile":
                detail += f"; offset {self.source.control_offset:g} m"
        return share_outcome(e.name, hits, base, what, (e.minimum, e.maximum), threshold, detail)
