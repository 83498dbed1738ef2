"""Random grids for the evidence tests: seeded numpy generators and hypothesis strategies."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from numpy.typing import NDArray

from evlog.evidence import PERCEPTION_SETS, SimpleSupportGrid

__all__ = ["perception_grids", "random_perception", "random_sensor_grid"]


def random_sensor_grid(
    rng: np.random.Generator, shape: tuple[int, int], focal_sets: tuple[int, ...]
) -> SimpleSupportGrid:
    """Simple support functions with focal sets drawn from ``focal_sets`` (7 = vacuous)."""
    focal = rng.choice(np.array(focal_sets, np.uint8), size=shape)
    mass = rng.uniform(0.0, 1.0, size=shape).astype(np.float32)
    return SimpleSupportGrid(focal, mass)


def random_perception(rng: np.random.Generator, shape: tuple[int, int]) -> NDArray[np.float64]:
    """``(rows, cols, 8)`` Omega masses on H, {H,O}, F, Omega; some cells vacuous, some
    with a single set, some mixed (Dirichlet)."""
    weights = rng.dirichlet(np.ones(len(PERCEPTION_SETS)), size=shape)
    kind = rng.integers(0, 3, size=shape)
    vacuous = np.zeros(len(PERCEPTION_SETS))
    vacuous[-1] = 1.0
    weights[kind == 0] = vacuous
    single = rng.integers(0, 3, size=shape)
    s = rng.uniform(0.3, 1.0, size=shape)
    simple = np.zeros((*shape, len(PERCEPTION_SETS)))
    np.put_along_axis(simple, single[..., None], s[..., None], -1)
    simple[..., -1] += 1.0 - s
    weights[kind == 1] = simple[kind == 1]
    out = np.zeros((*shape, 8))
    out[..., list(PERCEPTION_SETS)] = weights
    return out


@st.composite
def perception_grids(draw: st.DrawFn, shape: tuple[int, int] = (2, 3)) -> NDArray[np.float64]:
    """Hypothesis: perception grids over H, {H,O}, F, Omega that sum to 1 per cell."""
    raw = draw(
        hnp.arrays(
            np.float64,
            (*shape, len(PERCEPTION_SETS)),
            elements=st.sampled_from([0.0, 0.0, 0.05, 0.3, 0.5, 0.9, 1.0])
            | st.floats(0.0, 1.0, allow_subnormal=False),
        )
    )
    raw[..., -1] += 1e-3  # never all zero
    out = np.zeros((*shape, 8))
    out[..., list(PERCEPTION_SETS)] = raw / raw.sum(axis=-1, keepdims=True)
    return out
