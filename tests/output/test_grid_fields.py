"""The fields of a run's grid by name: checked names, and values against the spec's readings."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.errors import ConfigError
from evlog.evidence import FILTER_SETS, belief, plausibility, theta_name
from evlog.evidence.focal_sets import THETA
from evlog.output.grid_fields import (
    LAYER_FIELDS,
    MASS_FIELDS,
    SET_NAMES,
    check_field,
    field_values,
)

SUBSETS = [theta_name(s) for s in range(1, THETA + 1)]
"""Every non-empty subset of Theta, written canonically."""


def planes(cells: int, seed: int = 0) -> NDArray[np.float32]:
    """``(8, cells)`` float32 masses over FILTER_SETS, summing to 1 per cell."""
    rng = np.random.default_rng(seed)
    raw = rng.random((len(FILTER_SETS), cells))
    masses: NDArray[np.float32] = (raw / raw.sum(axis=0)).astype(np.float32)
    return masses


def test_the_names_a_grid_has_are_accepted() -> None:
    readings = [f"{kind}:{subset}" for kind in ("bel", "pl") for subset in SUBSETS]
    for name in (*MASS_FIELDS, *LAYER_FIELDS, *readings):
        assert check_field(name, "--field") == name
    assert tuple(f"m:{name}" for name in SET_NAMES) == MASS_FIELDS


@pytest.mark.parametrize("name", ["m:F+Hs", "m:Os", "bel:", "pl:X", "belief:F", "labels", "m"])
def test_other_names_are_refused_saying_what_is_allowed(name: str) -> None:
    with pytest.raises(ConfigError) as caught:
        check_field(name, "--field")
    message = str(caught.value)
    assert message.startswith(f"--field: {name!r} is not a field of a run's grid")
    assert all(s in message for s in SET_NAMES)
    assert "label, decision, occupancy" in message


def test_masses_and_layers_are_the_stored_planes() -> None:
    masses = planes(7)
    layers = [np.arange(7, dtype=np.uint8), np.ones(7, np.uint8), np.full(7, -1, np.int8)]
    for i, name in enumerate(MASS_FIELDS):
        got = field_values(name, masses, layers)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, masses[i])
    for name, layer in zip(LAYER_FIELDS, layers, strict=True):
        assert field_values(name, masses, layers) is layer


def test_belief_and_plausibility_are_the_specs() -> None:
    """Against :func:`evlog.evidence.belief` / ``plausibility`` over all 32 sets."""
    masses = planes(11, seed=3)
    interchange = np.zeros((11, THETA + 1), np.float64)
    interchange[:, list(FILTER_SETS)] = masses.T
    for kind, reading in (("bel", belief), ("pl", plausibility)):
        for subset, name in zip(range(1, THETA + 1), SUBSETS, strict=True):
            got = np.asarray(field_values(f"{kind}:{name}", masses, []), np.float64)
            assert field_values(f"{kind}:{name}", masses, []).dtype == np.float64
            np.testing.assert_allclose(got, reading(interchange, subset), rtol=0, atol=1e-12)
