"""One filter step on a 400 x 400 grid, against references measured in the same run.

The perception grids are realistic: mostly vacuous, a 60 degree field of view of free
cells up to 4 m, occupied cells where the beams hit a wall, a person, and a 20 degree
audio cone to the grid's edge; the robot turns a little every frame so that the
state keeps changing. Figures:

- evlog's step on a :class:`PerceptionGrid` (the pipeline's path) and on an
  interchange ``(rows, cols, 8)`` array (the public API, input checks included);
- the dense reference of ``tests/evidence/dense_reference.py`` (float64, 32 x 32
  pairs of focal sets, sets with no mass anywhere skipped);
- ``numpy.copyto`` of evlog's own state arrays: the memory-bandwidth floor of a pass.
"""

from __future__ import annotations

import itertools
import math
import statistics
import time
from collections.abc import Callable

import numpy as np

from evlog.evidence import EvidentialFilter, PerceptionGrid, SimpleSupportGrid, fuse_sensor_grids
from tests.evidence.dense_reference import DenseFilter

ROWS = COLS = 400
RESOLUTION = 0.05
FRAME_SECONDS = 0.1
"""A 10 Hz sensor: the default decay is per second, so every step has its stamp."""


def _median_seconds(run: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def perception_sequence(frames: int, shape: tuple[int, int] = (ROWS, COLS)) -> list[PerceptionGrid]:
    """Perception grids of a robot at the centre, turning 2 degrees a frame."""
    rows, cols = shape
    ys, xs = np.mgrid[0:rows, 0:cols]
    dx = (xs - cols / 2 + 0.5) * RESOLUTION
    dy = (ys - rows / 2 + 0.5) * RESOLUTION
    r = np.hypot(dx, dy)
    bearing = np.arctan2(dy, dx)
    grids = []
    for t in range(frames):
        heading = math.radians(2.0 * t)
        phi = np.angle(np.exp(1j * (bearing - heading)))
        in_view = np.abs(phi) <= math.radians(30)
        wall = 3.0 + 0.5 * np.cos(3 * phi)  # a wavy wall 2.5 to 3.5 m away
        video_focal = np.full(shape, 7, np.uint8)
        video_focal[in_view & (r < wall - RESOLUTION / 2)] = 4
        video_focal[in_view & (np.abs(r - wall) <= RESOLUTION / 2)] = 3
        person = (np.abs(phi - math.radians(10)) < 0.03) & (np.abs(r - 1.5) < 0.1)
        video_focal[person] = 1
        video = SimpleSupportGrid(video_focal, np.full(shape, 0.9, np.float32))
        cone = np.abs(np.angle(np.exp(1j * (phi + math.radians(60))))) <= math.radians(10)
        audio_focal = np.where(cone & (t % 3 != 2), 1, 7).astype(np.uint8)
        audio = SimpleSupportGrid(audio_focal, np.full(shape, 0.6, np.float32))
        grids.append(fuse_sensor_grids(audio, video)[0])
    return grids


def main(repeats: int = 30, shape: tuple[int, int] = (ROWS, COLS)) -> dict[str, float]:
    """Measure and print; return the figures (seconds per frame, bytes per cell)."""
    rows, cols = shape
    grids = perception_sequence(repeats + 10, shape)
    interchange = [g.to_masses() for g in grids[:10]]
    f = EvidentialFilter(shape)
    clock = itertools.count(0.0, FRAME_SECONDS)  # decay per second needs the stamps
    for grid in grids[:10]:  # compile and warm up: the state is no longer vacuous
        f.step(grid, next(clock))
    frames = iter(grids[10:])
    step = _median_seconds(lambda: f.step(next(frames), next(clock)), repeats)
    inputs = iter(interchange * 2)
    step_api = _median_seconds(lambda: f.step(next(inputs), next(clock)), 10)

    # the floor is a copy of the state: its planes and its staticity counters
    state, counter = f.planes(copy=False), f.counter()
    state_copy, counter_copy = np.empty_like(state), np.empty_like(counter)

    def copy_state() -> None:
        np.copyto(state_copy, state)
        np.copyto(counter_copy, counter)

    copy = _median_seconds(copy_state, repeats * 3)

    dense = DenseFilter(shape, decay="per_second")
    dense_clock = itertools.count(0.0, FRAME_SECONDS)
    for m_p in interchange[:3]:
        dense.step(m_p, next(dense_clock))
    dense_inputs = iter(interchange[3:])
    reference = _median_seconds(lambda: dense.step(next(dense_inputs), next(dense_clock)), 5)

    figures = {
        "step_s": step,
        "step_api_s": step_api,
        "dense_reference_s": reference,
        "state_copy_s": copy,
        "bytes_per_cell": float(f.state_bytes_per_cell),
    }
    print(f"filter step, {rows} x {cols} cells ({rows * cols:,}), median per frame")
    print(f"  evlog step (PerceptionGrid)      {step * 1e3:9.3f} ms")
    print(f"  evlog step (interchange, checked){step_api * 1e3:9.3f} ms")
    print(f"  dense reference (float64, 32x32) {reference * 1e3:9.3f} ms")
    print(f"  numpy.copyto of evlog's state    {copy * 1e3:9.3f} ms")
    print(f"  state                            {f.state_bytes_per_cell:9d} bytes per cell")
    print(f"  dense reference / evlog step     {reference / step:9.0f} x   (goal >= 100)")
    print(f"  evlog step / state copy          {step / copy:9.2f} x   (goal <= 10, then 5)")
    return figures


if __name__ == "__main__":
    main()
