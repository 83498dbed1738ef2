"""What fusion, the filter and the windows leave unread: the same bits as reading it all.

A sensor grid's bounds, a perception grid's and the filter's live chunks say where every
cell is vacuous; skipping those cells must change nothing. docs/architecture.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from evlog.evidence import (
    FILTER_SETS,
    EvidentialFilter,
    PerceptionGrid,
    _cell_kernels,
    fuse_sensor_grids,
)
from evlog.evidence.focal_sets import OMEGA
from evlog.evidence.support import Bounds, SimpleSupportGrid
from evlog.output.windows import estimate_window, perception_window
from tests.evidence.strategies import random_perception, random_sensor_grid

SHAPE = (131, 290)
"""More cells than three of the filter's chunks, rows not a whole number of chunks."""


def _box(rng: np.random.Generator) -> Bounds:
    rows, cols = SHAPE
    r0, c0 = int(rng.integers(0, rows)), int(rng.integers(0, cols))
    return r0, int(rng.integers(r0, rows + 1)), c0, int(rng.integers(c0, cols + 1))


def _vacuous_outside(grid: SimpleSupportGrid, box: Bounds) -> SimpleSupportGrid:
    r0, r1, c0, c1 = box
    focal = np.full(SHAPE, OMEGA, np.uint8)
    mass = np.zeros(SHAPE, np.float32)
    focal[r0:r1, c0:c1] = grid.focal[r0:r1, c0:c1]
    mass[r0:r1, c0:c1] = grid.mass[r0:r1, c0:c1]
    return SimpleSupportGrid(focal, mass, box)


class _EveryCell:
    """The filter's kernel run over every cell at each step: nothing skipped."""

    def __init__(self, gamma: float, delta_t: float) -> None:
        cells = SHAPE[0] * SHAPE[1]
        self.state = np.zeros((len(FILTER_SETS), cells), np.float32)
        self.state[-1] = 1.0
        self.counter = np.zeros(cells)
        self.alpha, self.delta_t = float(np.exp(-gamma)), delta_t
        self.conflict = np.zeros((2, cells), np.float32)
        self.evidence = np.zeros(cells, np.uint8)

    def step(self, grid: PerceptionGrid) -> tuple[float, float]:
        perception = grid.planes.reshape(grid.planes.shape[0], -1)
        cells = self.counter.size
        _cell_kernels.filter_step(
            self.state, self.counter, perception, self.alpha, 0.5, self.delta_t, 1.0,
            self.conflict, self.evidence, 0, cells,
        )  # fmt: skip
        moved = self.conflict.sum(axis=1, dtype=np.float64)
        return float(moved[0]), float(moved[1])


def _perception(rng: np.random.Generator, box: Bounds) -> PerceptionGrid:
    r0, r1, c0, c1 = box
    planes = PerceptionGrid.vacuous(SHAPE).planes
    inside = PerceptionGrid.from_masses(random_perception(rng, SHAPE)).planes
    planes[:, r0:r1, c0:c1] = inside[:, r0:r1, c0:c1]
    return PerceptionGrid(planes, box)


@pytest.mark.parametrize("seed", range(6))
def test_fusing_inside_the_bounds_gives_the_bits_of_fusing_every_cell(seed: int) -> None:
    rng = np.random.default_rng(seed)
    audio = _vacuous_outside(random_sensor_grid(rng, SHAPE, (1, 7)), _box(rng))
    box = _box(rng)
    if seed % 2:  # whole rows: fused in place in the planes
        box = (box[0], box[1], 0, SHAPE[1])
    video = _vacuous_outside(random_sensor_grid(rng, SHAPE, (1, 3, 4, 7)), box)
    if seed % 3 == 0:  # silence: audio says nothing anywhere
        audio = SimpleSupportGrid.vacuous(SHAPE)
    fused, conflict = fuse_sensor_grids(audio, video)
    every, every_conflict = fuse_sensor_grids(
        SimpleSupportGrid(audio.focal, audio.mass), SimpleSupportGrid(video.focal, video.mass)
    )
    assert every.bounds == (0, SHAPE[0], 0, SHAPE[1])
    assert np.array_equal(fused.planes.view(np.uint32), every.planes.view(np.uint32))
    assert conflict == every_conflict
    # into the planes of a grid no longer needed: only its box is made vacuous again
    before = _vacuous_outside(random_sensor_grid(rng, SHAPE, (1, 3, 4, 7)), _box(rng))
    used, _ = fuse_sensor_grids(SimpleSupportGrid.vacuous(SHAPE), before)
    again, again_conflict = fuse_sensor_grids(audio, video, into=used)
    assert again.planes is used.planes
    assert np.array_equal(again.planes.view(np.uint32), every.planes.view(np.uint32))
    assert again_conflict == every_conflict


def test_a_grid_in_a_box_reads_as_the_whole_grid() -> None:
    focal = np.array([[1, 7], [4, 3]], np.uint8)
    mass = np.array([[0.5, 0.0], [0.25, 0.75]], np.float32)
    grid = SimpleSupportGrid.in_box((4, 5), (1, 3, 2, 4), focal, mass)
    assert grid.shape == (4, 5)
    expected = np.full((4, 5), OMEGA, np.uint8)
    expected[1:3, 2:4] = focal
    assert np.array_equal(grid.focal, expected)
    assert grid.mass.sum() == mass.sum()
    assert grid.to_masses()[0, 0, OMEGA] == 1.0


@pytest.mark.parametrize(
    ("gamma", "delta_t"),
    [(0.4, 6.0), (30.0, 2.0), (float("inf"), 0.0)],
    ids=["slow decay", "vacuous again within frames", "forget at once"],
)
def test_the_filter_skipping_dead_chunks_gives_the_bits_of_stepping_every_cell(
    gamma: float, delta_t: float
) -> None:
    rng = np.random.default_rng(11)
    skipping = EvidentialFilter(SHAPE, gamma=gamma, delta_t=delta_t, decay="per_frame")
    every = _EveryCell(gamma, delta_t)
    for frame in range(40):
        # a box that moves, and frames that see nothing at all
        box = (0, 0, 0, 0) if frame % 7 == 6 else _box(rng)
        grid = _perception(rng, box)
        report = skipping.step(grid)
        moved = every.step(grid)
        # the sums of the conflict only group their terms otherwise
        assert report.conflict_to_mobile == pytest.approx(moved[0], rel=1e-12, abs=1e-300)
        assert report.conflict_to_free == pytest.approx(moved[1], rel=1e-12, abs=1e-300)
        planes = skipping.planes()
        assert np.array_equal(planes.reshape(len(FILTER_SETS), -1).view(np.uint32),
                              every.state.view(np.uint32))  # fmt: skip
        assert np.array_equal(skipping.counter().reshape(-1), every.counter)
        evidence = skipping.evidence()
        vacuous = (planes[-1] == 1.0) & np.all(planes[:-1] == 0.0, axis=0)
        assert np.array_equal(evidence, (~vacuous).astype(np.uint8))
        assert estimate_window(planes, evidence) == estimate_window(planes)
        assert perception_window(grid.planes, grid.bounds) == perception_window(grid.planes)


def test_a_filter_that_never_saw_anything_holds_no_evidence() -> None:
    f = EvidentialFilter(SHAPE)
    f.step(PerceptionGrid.vacuous(SHAPE), stamp=1.0)
    assert not f.evidence().any()
    assert np.all(f.planes()[-1] == 1.0)
    assert estimate_window(f.planes(), f.evidence()) == estimate_window(f.planes())
