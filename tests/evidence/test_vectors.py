"""The spec's independent vectors (shared/spec/vectors): a floor, not the whole suite."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from evlog.evidence import (
    EvidentialFilter,
    belief,
    fuse_perception,
    max_mass_label,
    pignistic,
    plausibility,
    refine,
    theta_name,
    theta_set,
)
from tests.evidence import dense_reference as dense
from tests.spec_vectors import load_vector

FLOAT32_ATOL = 1e-4  # the filter stores float32 masses
FLOAT64_ATOL = 1e-9


def test_perception_rule() -> None:
    case = load_vector("perception")
    fused = fuse_perception(np.array(case["m_audio"]), np.array(case["m_video"]))
    np.testing.assert_allclose(fused, case["expected"], atol=FLOAT64_ATOL)


def test_refinement() -> None:
    case = load_vector("refine")
    np.testing.assert_allclose(refine(np.array(case["m_omega"])), case["expected"], atol=1e-12)


@pytest.mark.parametrize("index", range(6))
def test_readings(index: int) -> None:
    cell = load_vector("readings")["cells"][index]
    masses = np.array(cell["masses"])
    for name, expected in cell["bel"].items():
        assert belief(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    for name, expected in cell["pl"].items():
        assert plausibility(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    for name, expected in cell["betp"].items():
        assert pignistic(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    assert theta_name(int(max_mass_label(masses))) == cell["max_label"]


def _filter_cases() -> list[tuple[str, dict[str, Any], list[dict[str, Any]]]]:
    cases = [
        (f"filter[{i}]", case["params"], case["frames"])
        for i, case in enumerate(load_vector("filter")["cases"])
    ]
    for name in ("staticity_boundary", "filter_per_second"):
        vector = load_vector(name)
        cases.append((name, vector["params"], vector["frames"]))
    return cases


@pytest.mark.parametrize(("name", "params", "frames"), _filter_cases(), ids=lambda v: str(v)[:24])
def test_filter(name: str, params: dict[str, Any], frames: list[dict[str, Any]]) -> None:
    first = np.array(frames[0]["m_perception"])
    f = EvidentialFilter(first.shape[:2], **params)
    reference = dense.DenseFilter(first.shape[:2], **params)
    for t, frame in enumerate(frames):
        m_p = np.array(frame["m_perception"])
        f.step(m_p, stamp=frame.get("stamp"))
        reference.step(m_p, stamp=frame.get("stamp"))
        expected = np.array(frame["expected_masses"])
        np.testing.assert_allclose(f.masses(), expected, atol=FLOAT32_ATOL, err_msg=f"{name} t={t}")
        np.testing.assert_allclose(reference.m, expected, atol=FLOAT64_ATOL, err_msg=f"t={t}")
        np.testing.assert_allclose(f.counter(), frame["expected_counter"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(reference.counter, frame["expected_counter"], atol=1e-12)
