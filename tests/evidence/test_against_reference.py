"""The compact float32 kernel against the dense float64 reference, on seeded runs."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from evlog.evidence import (
    FILTER_SETS,
    EvidentialFilter,
    decision,
    fuse_perception,
    fuse_sensor_grids,
    max_mass_label,
    occupancy,
)
from tests.evidence import dense_reference as dense
from tests.evidence.strategies import random_perception, random_sensor_grid

# Per frame: these runs have no stamps (per_second is tested on its own below).
PARAMS = [
    {"gamma": 0.4, "delta": 0.5, "delta_t": 6, "decay": "per_frame"},
    {"gamma": 0.0, "delta": 0.3, "delta_t": 2, "decay": "per_frame"},
    {"gamma": 2.0, "delta": 0.8, "delta_t": 0, "decay": "per_frame"},
    {"gamma": 0.05, "delta": 0.5, "delta_t": 10, "decay": "per_frame"},
]


@pytest.mark.parametrize("params", PARAMS)
@pytest.mark.parametrize("seed", [1, 2])
def test_filter_matches_dense_reference(params: dict[str, Any], seed: int) -> None:
    rng = np.random.default_rng(seed)
    shape = (12, 17)
    f = EvidentialFilter(shape, **params)
    reference = dense.DenseFilter(shape, **params)
    for _ in range(40):
        # runs of repeated perception so that cells stay occupied and turn static
        m_p = random_perception(rng, shape)
        for _ in range(int(rng.integers(1, 9))):
            f.step(m_p)
            reference.step(m_p)
            np.testing.assert_allclose(f.masses(), reference.m, atol=1e-4)
            np.testing.assert_array_equal(f.counter(), reference.counter)


def test_per_second_matches_dense_reference() -> None:
    rng = np.random.default_rng(7)
    shape = (9, 11)
    params = {"gamma": 0.8, "delta": 0.5, "delta_t": 0.7, "decay": "per_second"}
    f = EvidentialFilter(shape, **params)  # type: ignore[arg-type]
    reference = dense.DenseFilter(shape, **params)  # type: ignore[arg-type]
    stamp = 100.0
    for _ in range(150):
        stamp += float(rng.choice([0.0, 0.05, 0.1, 0.1, 0.1, 0.33, 2.0]))
        m_p = random_perception(rng, shape)
        f.step(m_p, stamp=stamp)
        reference.step(m_p, stamp=stamp)
        np.testing.assert_allclose(f.masses(), reference.m, atol=1e-4)
        np.testing.assert_allclose(f.counter(), reference.counter, atol=1e-9)


def test_state_never_leaves_the_filter_sets() -> None:
    """The closure argument behind the compact state, checked on the dense reference."""
    rng = np.random.default_rng(3)
    reference = dense.DenseFilter((10, 10), gamma=0.3, delta=0.4, delta_t=2, decay="per_frame")
    outside = [s for s in range(32) if s not in FILTER_SETS]
    for _ in range(200):
        reference.step(random_perception(rng, (10, 10)))
        assert np.abs(reference.m[..., outside]).max() == 0.0


@pytest.mark.parametrize("audio_sets", [(1, 7), (1, 3, 7)])  # closed form, general kernel
def test_sensor_grid_fusion_matches_the_general_rule(audio_sets: tuple[int, ...]) -> None:
    rng = np.random.default_rng(5)
    audio = random_sensor_grid(rng, (20, 30), audio_sets)
    video = random_sensor_grid(rng, (20, 30), (1, 3, 4, 7))
    grid, conflict = fuse_sensor_grids(audio, video)
    expected = fuse_perception(audio.to_masses(), video.to_masses())
    np.testing.assert_allclose(grid.to_masses(), expected, atol=1e-6)
    # the conflict of eq (2) is audio H or {H,O} against video F
    a, v = audio.to_masses(), video.to_masses()
    expected_conflict = ((a[..., 1] + a[..., 3]) * v[..., 4]).sum()
    assert conflict == pytest.approx(float(expected_conflict), rel=1e-5)


def test_fast_readings_match_the_definitions() -> None:
    rng = np.random.default_rng(11)
    f = EvidentialFilter((30, 40), gamma=0.2, delta=0.5, delta_t=3, decay="per_frame")
    for _ in range(25):
        f.step(random_perception(rng, (30, 40)))
        masses = f.masses()
        readings = f.readings()
        np.testing.assert_array_equal(readings.label, max_mass_label(masses.astype(np.float32)))
        np.testing.assert_array_equal(readings.decision, decision(masses))
        np.testing.assert_array_equal(readings.occupancy, occupancy(masses))


def test_readings_are_read_once_per_step_and_follow_every_step() -> None:
    rng = np.random.default_rng(12)
    f = EvidentialFilter((20, 25), gamma=0.2, delta=0.5, delta_t=3, decay="per_frame")
    for frame in range(30):
        f.step(random_perception(rng, (20, 25)))
        if frame % 4:
            continue  # as a run whose grid is written every 4th frame reads them
        readings = f.readings()
        assert f.readings() is readings
        masses = f.masses()
        np.testing.assert_array_equal(readings.label, max_mass_label(masses.astype(np.float32)))
        np.testing.assert_array_equal(readings.decision, decision(masses))
        np.testing.assert_array_equal(readings.occupancy, occupancy(masses))
