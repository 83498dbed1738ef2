"""The compact grid's uint16 masses: largest-remainder rounding and what it loses."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from evlog.evidence import FILTER_SETS
from evlog.output._quantize import MASS_SCALE, pack_grid_uint16, unpack_grid_uint16
from evlog.output.grid_layout import QUANTIZATION_TOLERANCE, grid_layout, layout_of
from evlog.output.run_messages import COMPACT_GRID_CELL, COMPACT_GRID_FIELDS, GRID_FIELDS

STEP = 1 / MASS_SCALE


def reference_words(masses: list[float]) -> list[int]:
    """Largest-remainder rounding of one cell, plainly, in exact rational arithmetic."""
    kept = [Fraction(m) if m > 0 else Fraction(0) for m in masses]  # NaN > 0 is False
    total = sum(kept)
    if total == 0:
        return [0] * 7 + [MASS_SCALE]
    exact = [m * MASS_SCALE / total for m in kept]
    words = [math.floor(s) for s in exact]
    left = MASS_SCALE - sum(words)
    by_remainder = sorted(range(8), key=lambda k: (-(exact[k] - words[k]), k))
    for k in by_remainder[:left]:
        words[k] += 1
    return words


def packed(planes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``planes`` ``(8, n)`` float32 through the kernel: the cells and the words."""
    n = planes.shape[1]
    cells = np.zeros(n, COMPACT_GRID_CELL)
    raw = cells.view(np.uint8).reshape(n, -1)
    layers = np.zeros(n, np.uint8), np.zeros(n, np.uint8), np.zeros(n, np.int8)
    pack_grid_uint16(planes, *layers, raw.view(np.uint16), raw)
    return cells, cells["masses"].astype(np.int64)


# a cell's masses as the filter keeps them: float32, >= 0, summing to 1 within float32
# rounding; some sets often exactly 0, one often nearly all the mass
_weight = st.one_of(
    st.just(0.0),
    st.floats(0.0, 1.0),
    st.floats(1e-12, 1e-4),
    st.sampled_from([STEP / 2, STEP, 1.5 * STEP, 0.5, 1.0]),
)
cells_masses = st.lists(_weight, min_size=8, max_size=8).filter(lambda w: sum(w) > 0)


def _as_filter_masses(weights: list[float]) -> np.ndarray:
    masses = np.asarray(weights, np.float64)
    normalised: np.ndarray = (masses / masses.sum()).astype(np.float32)
    return normalised


@settings(max_examples=400, deadline=None)
@given(st.lists(cells_masses, min_size=1, max_size=20))
def test_rounded_masses_keep_the_invariants(cells: list[list[float]]) -> None:
    planes = np.stack([_as_filter_masses(w) for w in cells], axis=1)
    _, words = packed(planes)
    # each cell's eight integers sum to exactly 65535: decoded masses sum to 1
    assert (words.sum(axis=1) == MASS_SCALE).all()
    assert (words >= 0).all()
    back = np.empty_like(planes)
    n = planes.shape[1]
    cells_ = np.zeros(n, COMPACT_GRID_CELL)
    cells_["masses"] = words
    raw = cells_.view(np.uint8).reshape(n, -1)
    layers = np.zeros(n, np.uint8), np.zeros(n, np.uint8), np.zeros(n, np.int8)
    unpack_grid_uint16(raw.view(np.uint16), raw, back, *layers)
    assert (back >= 0).all()
    assert np.abs(back.sum(axis=0, dtype=np.float64) - 1).max() <= 8 * np.finfo(np.float32).eps
    # nothing on the empty set: it is not one of the eight stored sets
    assert 0 not in FILTER_SETS
    # what is lost: under one step from the normalised mass, within the tolerance of
    # the float32 mass itself
    for i, weights in enumerate(cells):
        masses = planes[:, i].astype(np.float64)
        normalised = masses / masses.sum()
        assert np.abs(words[i] - normalised * MASS_SCALE).max() < 1
        assert np.abs(back[:, i] - masses).max() <= QUANTIZATION_TOLERANCE
        assert words[i].tolist() == reference_words(planes[:, i].tolist()), weights


@settings(max_examples=200, deadline=None)
@given(cells_masses)
def test_units_go_to_the_largest_remainders(weights: list[float]) -> None:
    """No set rounded down has a larger remainder than one rounded up."""
    planes = _as_filter_masses(weights)[:, None]
    _, words = packed(planes)
    exact = planes[:, 0].astype(np.float64)
    exact = exact / exact.sum() * MASS_SCALE
    remainder = exact - np.floor(exact)
    up = words[0] > np.floor(exact)
    if up.any() and (~up).any():
        assert remainder[up].min() >= remainder[~up].max()


def test_the_error_per_mass_is_under_one_step_not_half() -> None:
    """Largest remainder keeps the sum at the price of up to (not quite) one step.

    Plain rounding errs by at most half a step, but its sums drift: remainders of
    0.4, 0.4 and 0.2 steps hand their one unit to a 0.4, which is then 0.6 of a step
    off. Over many cells the largest error is above half a step, never one.
    """
    rng = np.random.default_rng(11)
    planes = rng.random((8, 20000)) ** 3
    planes = (planes / planes.sum(axis=0)).astype(np.float32)
    _, words = packed(planes)
    normalised = planes.astype(np.float64) / planes.sum(axis=0, dtype=np.float64)
    error = np.abs(words.T - normalised * MASS_SCALE).max()
    assert 0.5 < error < 1
    plain = np.rint(normalised * MASS_SCALE).sum(axis=0)
    assert (plain != MASS_SCALE).any()  # what plain rounding would have lost instead


@pytest.mark.parametrize(
    "masses",
    [[0.0] * 8, [float("nan")] * 8, [-1.0] * 8, [float("inf")] + [0.0] * 7],
    ids=["zero", "nan", "negative", "inf"],
)
def test_a_cell_without_mass_is_stored_vacuous(masses: list[float]) -> None:
    _, words = packed(np.asarray(masses, np.float32)[:, None])
    assert words[0].tolist() == [0] * 7 + [MASS_SCALE]  # all on Theta
    assert FILTER_SETS[7] == max(FILTER_SETS)  # Theta: every bit


def test_negative_and_nan_masses_count_as_none() -> None:
    masses = np.array([0.5, -1e-9, float("nan"), 0.5, 0, 0, 0, 0], np.float32)
    _, words = packed(masses[:, None])
    assert words[0].tolist() == [32768, 0, 0, 32767, 0, 0, 0, 0]


def test_layers_are_copied_as_computed_not_recomputed() -> None:
    """label, decision and occupancy are the exact state's, whatever the rounding."""
    rng = np.random.default_rng(3)
    n = 500
    # two sets a hair apart: rounded, they tie or swap; the label given stays
    planes = np.zeros((8, n), np.float32)
    planes[0] = 0.5 + 1e-7
    planes[1] = 0.5 - 1e-7
    label = rng.integers(0, 32, n).astype(np.uint8)
    decision = rng.integers(0, 4, n).astype(np.uint8)
    occupancy = rng.integers(-1, 101, n).astype(np.int8)
    cells = np.full(n, 255, np.uint8).repeat(COMPACT_GRID_CELL.itemsize)
    layout = grid_layout("uint16")
    layout.pack(planes, label, decision, occupancy, cells)
    record = cells.view(COMPACT_GRID_CELL)
    np.testing.assert_array_equal(record["label"], label)
    np.testing.assert_array_equal(record["decision"], decision)
    np.testing.assert_array_equal(record["occupancy"], occupancy)
    assert (record["pad"] == 0).all()
    back = np.empty_like(planes), np.empty_like(label), np.empty_like(decision)
    occupancy_back = np.empty_like(occupancy)
    layout.unpack(cells, *back, occupancy_back)
    np.testing.assert_array_equal(back[1], label)
    np.testing.assert_array_equal(occupancy_back, occupancy)


@pytest.mark.parametrize("masses", ["float32", "uint16"])
def test_each_layout_reads_back_its_own_fields(masses: str) -> None:
    layout = grid_layout(masses)  # type: ignore[arg-type]

    class Field:
        def __init__(self, name: str, offset: int, kind: int) -> None:
            self.name, self.offset, self.type = name, offset, kind

    assert layout_of([Field(*f) for f in layout.fields]) is layout
    assert layout.cell.itemsize == (36 if masses == "float32" else 20)
    offsets = {name: offset for name, offset, _ in layout.fields}
    assert layout.cell.fields is not None
    assert offsets["label"] == layout.cell.fields["label"][1]
    assert [kind for _, _, kind in layout.fields][3:] == [7 if masses == "float32" else 3] * 8


def test_a_grid_with_its_fields_in_another_order_reads_the_same() -> None:
    """Runs written before listed the masses first; the layout goes by offsets."""

    class Field:
        def __init__(self, name: str, offset: int, kind: int) -> None:
            self.name, self.offset, self.type = name, offset, kind

    for masses in ("float32", "uint16"):
        layout = grid_layout(masses)
        older = sorted(layout.fields, key=lambda f: f[1])
        assert layout_of([Field(*f) for f in older]) is layout


def test_the_compact_fields_declare_uint16_masses_then_the_same_layers() -> None:
    assert [name for name, _, _ in COMPACT_GRID_FIELDS] == [name for name, _, _ in GRID_FIELDS]
    assert COMPACT_GRID_FIELDS[3:] == tuple((GRID_FIELDS[3 + k][0], 2 * k, 3) for k in range(8))
    assert COMPACT_GRID_FIELDS[:3] == (("occupancy", 18, 2), ("decision", 17, 1), ("label", 16, 1))


def test_stored_is_the_round_trip_and_float32_is_exact() -> None:
    rng = np.random.default_rng(5)
    planes = rng.random((8, 7, 9)).astype(np.float32)
    planes /= planes.sum(axis=0)
    assert grid_layout("float32").stored(planes) is planes
    rounded = grid_layout("uint16").stored(planes)
    assert rounded.shape == planes.shape
    assert 0 < np.abs(rounded - planes).max() <= QUANTIZATION_TOLERANCE
    # numpy's decoding gives the same float32 values: a foreign reader agrees
    _, words = packed(planes.reshape(8, -1))
    np.testing.assert_array_equal(rounded.reshape(8, -1), (words.T / MASS_SCALE).astype(np.float32))


@pytest.mark.parametrize(
    ("masses", "expected"),
    [
        ([0.25] * 4 + [0.0] * 4, [16384, 16384, 16384, 16383, 0, 0, 0, 0]),
        ([0.125] * 8, [8192] * 7 + [8191]),
        ([0.5, 0.5] + [0.0] * 6, [32768, 32767, 0, 0, 0, 0, 0, 0]),
        ([0.0] * 6 + [0.5, 0.5], [0, 0, 0, 0, 0, 0, 32768, 32767]),
        ([0.375, 0.125, 0.375, 0.125, 0, 0, 0, 0], [24576, 8192, 24575, 8192, 0, 0, 0, 0]),
    ],
)
def test_ties_go_to_the_first_set(masses: list[float], expected: list[int]) -> None:
    """Equal remainders (exact in float32 and float64): the first sets get the units."""
    assert reference_words(masses) == expected
    _, words = packed(np.asarray(masses, np.float32)[:, None])
    assert words[0].tolist() == expected


def test_cells_across_blocks_match_the_reference_each() -> None:
    """The kernel goes by blocks of cells: every cell of a grid spanning several, the
    last one partial, is rounded as alone, whatever kind its neighbours are."""
    rng = np.random.default_rng(17)
    n = 3 * 256 + 77
    planes = rng.random((8, n)) ** 4
    planes[rng.random((8, n)) < 0.5] = 0
    planes = (planes / np.maximum(planes.sum(axis=0), 1e-30)).astype(np.float32)
    kinds = rng.integers(0, 6, n)
    planes[:, kinds == 1] = 0  # no mass: vacuous
    planes[:, kinds == 2] = np.array([0.25] * 4 + [0] * 4, np.float32)[:, None]  # ties
    planes[:, kinds == 3] = np.array([0] * 7 + [1], np.float32)[:, None]  # all on Theta
    planes[:, kinds == 4] *= np.float32(3.7)  # a sum far from 1
    planes[0, kinds == 5] = np.nan
    _, words = packed(planes)
    for i in range(n):
        assert words[i].tolist() == reference_words(planes[:, i].tolist()), i
    assert (words[kinds == 1] == [0] * 7 + [MASS_SCALE]).all()
