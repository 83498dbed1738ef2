"""Invalid inputs raise EvidenceError with the bad value and what is allowed."""

from __future__ import annotations

import numpy as np
import pytest

from evlog.errors import EvidenceError
from evlog.evidence import (
    EvidentialFilter,
    fuse_perception,
    omega_set,
    refine,
    theta_name,
    theta_set,
)


def vacuous(shape: tuple[int, ...] = (2, 2)) -> np.ndarray:
    m = np.zeros((*shape, 8))
    m[..., 7] = 1.0
    return m


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: m[..., :7], r"last axis of 8 masses"),
        (lambda m: np.where(np.arange(8) == 7, np.nan, m), r"NaN"),
        (lambda m: m + np.eye(8)[1] * 0.5 - np.eye(8)[7] * 1.5, r"negative mass -0\.5"),
        (lambda m: m * 1.1, r"sum to 1\.1"),
        (lambda m: m + np.eye(8)[0] * 0.2 - np.eye(8)[7] * 0.2, r"empty set"),
        (lambda m: m + np.eye(8)[2] * 0.3 - np.eye(8)[7] * 0.3, r"mass 0\.3 on O"),
    ],
)
def test_bad_perception_is_refused(change, message: str) -> None:  # type: ignore[no-untyped-def]
    f = EvidentialFilter((2, 2))
    with pytest.raises(EvidenceError, match=message):
        f.step(change(vacuous()))


def test_wrong_grid_shape_is_refused() -> None:
    with pytest.raises(EvidenceError, match=r"\(3, 2\) grid but the filter's grid is \(2, 2\)"):
        EvidentialFilter((2, 2)).step(vacuous((3, 2)))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gamma": -0.1}, r"filter\.gamma must be >= 0, got -0\.1"),
        ({"delta": 1.5}, r"filter\.delta must be in \[0, 1\], got 1\.5"),
        ({"delta": float("nan")}, r"filter\.delta must be in \[0, 1\], got nan"),
        ({"delta_t": -1}, r"filter\.delta_t must be >= 0, got -1"),
        ({"decay": "hourly"}, r"filter\.decay must be 'per_frame' or 'per_second', got 'hourly'"),
        ({"gamma": "0.4"}, r"filter\.gamma must be a number, got '0\.4'"),
    ],
)
def test_bad_parameters_are_refused(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(EvidenceError, match=message):
        EvidentialFilter((2, 2), **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize("shape", [(0, 3), (2,), (2, -1), (2.5, 3)])
def test_bad_grid_shapes_are_refused(shape: tuple[int, ...]) -> None:
    with pytest.raises(EvidenceError, match="two positive integers"):
        EvidentialFilter(shape)  # type: ignore[arg-type]


def test_per_second_needs_increasing_stamps() -> None:
    f = EvidentialFilter((2, 2), decay="per_second")
    with pytest.raises(EvidenceError, match="needs the stamp"):
        f.step(vacuous())
    f.step(vacuous(), stamp=10.0)
    with pytest.raises(EvidenceError, match=r"backwards: got 9\.5 after 10\.0"):
        f.step(vacuous(), stamp=9.5)


def test_fusion_and_refinement_check_their_inputs() -> None:
    with pytest.raises(EvidenceError, match="m_video"):
        fuse_perception(vacuous(), vacuous() * 2)
    with pytest.raises(EvidenceError, match="one shape"):
        fuse_perception(vacuous((2, 2)), vacuous((1, 2)))
    with pytest.raises(EvidenceError, match="m_omega"):
        refine(np.ones((2, 8)))


def test_set_names_round_trip() -> None:
    for mask in range(32):
        assert theta_set(theta_name(mask)) == mask
    assert omega_set("H+O") == 3
    with pytest.raises(ValueError, match="not canonical"):
        theta_set("Hm+Hs")
    with pytest.raises(ValueError, match="not a subset name"):
        omega_set("X")
