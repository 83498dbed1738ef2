"""The spec's independent vectors (shared/spec/vectors): a floor, not the whole suite."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from evlog.evidence import (
    FILTER_SETS,
    Decision,
    EvidentialFilter,
    _cell_kernels,
    belief,
    decision,
    fuse_perception,
    max_mass_label,
    occupancy,
    pignistic,
    plausibility,
    refine,
    theta_name,
    theta_set,
)
from evlog.evidence.readings import DECISION_MARGIN, LABEL_TIE_TOLERANCE
from tests.evidence import dense_reference as dense
from tests.spec_vectors import load_vector, vector_params

FLOAT32_ATOL = 1e-4  # the filter stores float32 masses
FLOAT64_ATOL = 1e-9


def test_perception_rule() -> None:
    case = load_vector("perception")
    fused = fuse_perception(np.array(case["m_audio"]), np.array(case["m_video"]))
    np.testing.assert_allclose(fused, case["expected"], atol=FLOAT64_ATOL)


def test_refinement() -> None:
    case = load_vector("refine")
    np.testing.assert_allclose(refine(np.array(case["m_omega"])), case["expected"], atol=1e-12)


def _reading_cells() -> list[dict[str, Any]]:
    return list(load_vector("readings")["cells"])


@pytest.mark.parametrize(
    "cell", vector_params(["readings"], _reading_cells), ids=lambda c: f"{c['decision']}"
)
def test_readings(cell: dict[str, Any]) -> None:
    masses = np.array(cell["masses"])
    for name, expected in cell["bel"].items():
        assert belief(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    for name, expected in cell["pl"].items():
        assert plausibility(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    for name, expected in cell["betp"].items():
        assert pignistic(masses, theta_set(name)) == pytest.approx(expected, abs=1e-12), name
    assert theta_name(int(max_mass_label(masses))) == cell["max_label"]
    assert Decision(int(decision(masses))).name.lower() == cell["decision"]
    assert int(occupancy(masses)) == cell["occupancy"]


def test_the_compiled_readings_give_the_vectors_decisions_too() -> None:
    """The compiled readings of the filter's state give the vectors' decisions too.

    The cells are laid out as the filter's state (their focal sets are all among
    FILTER_SETS), in float32, and read by the kernel ``EvidentialFilter.readings``
    runs, :func:`evlog.evidence._cell_kernels.read_cells`, with the filter's tolerances.
    A kernel tested directly, as its module says: no filter step reaches these states.
    """
    cells = _reading_cells()
    masses = np.array([c["masses"] for c in cells])
    assert np.abs(np.delete(masses, list(FILTER_SETS), axis=1)).max() == 0.0
    state = np.ascontiguousarray(masses[:, list(FILTER_SETS)].T, dtype=np.float32)
    label = np.empty(len(cells), np.uint8)
    decided = np.empty(len(cells), np.uint8)
    occupied = np.empty(len(cells), np.int8)
    _cell_kernels.read_cells(state, LABEL_TIE_TOLERANCE, DECISION_MARGIN, label, decided, occupied)
    got = [Decision(int(d)).name.lower() for d in decided]
    assert got == [c["decision"] for c in cells]
    assert occupied.tolist() == [c["occupancy"] for c in cells]
    assert [theta_name(int(x)) for x in label] == [c["max_label"] for c in cells]


def _filter_cases() -> list[tuple[str, dict[str, Any], list[dict[str, Any]]]]:
    cases = [
        (f"filter[{i}]", case["params"], case["frames"])
        for i, case in enumerate(load_vector("filter")["cases"])
    ]
    for name in ("staticity_boundary", "filter_per_second"):
        vector = load_vector(name)
        cases.append((name, vector["params"], vector["frames"]))
    return cases


@pytest.mark.parametrize(
    ("name", "params", "frames"),
    vector_params(["filter", "staticity_boundary", "filter_per_second"], _filter_cases, width=3),
    ids=lambda v: str(v)[:24],
)
def test_filter(name: str, params: dict[str, Any], frames: list[dict[str, Any]]) -> None:
    first = np.array(frames[0]["m_perception"])
    # filter.json and staticity_boundary.json step per frame (no stamps) and say so
    # in their description; filter_per_second.json names its decay.
    params = {"decay": "per_frame", **params}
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
