"""Checks on the mass grids that callers hand to the evidence layer, raising EvidenceError."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from evlog.errors import EvidenceError

__all__ = ["check_masses", "sum_tolerance"]


def sum_tolerance(dtype: np.dtype[np.generic]) -> float:
    """How far from 1 a cell's masses may sum for arrays of ``dtype``."""
    return 1e-5 if dtype == np.float32 else 1e-6


def _cell(flat_index: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(int(i) for i in np.unravel_index(flat_index, shape))


def check_masses(
    masses: NDArray[np.floating], size: int, name: str, frame: str
) -> NDArray[np.floating]:
    """Check a grid of mass functions in the interchange layout and return it.

    ``masses``: ``(..., size)`` float array, last axis indexed by bitmask over
    ``frame`` (``size`` is 8 for Omega, 32 for Theta). Every mass must be finite and
    non-negative, the empty set must hold nothing and each cell's masses must sum
    to 1 within :func:`sum_tolerance`. Raises :class:`EvidenceError` naming ``name``,
    the first offending cell and the value found.
    """
    array = np.asarray(masses)
    if array.ndim < 1 or array.shape[-1] != size:
        raise EvidenceError(
            f"{name} must have a last axis of {size} masses (one per subset of {frame}, "
            f"indexed by bitmask), got shape {array.shape}"
        )
    if not np.issubdtype(array.dtype, np.floating):
        raise EvidenceError(f"{name} must hold floats, got dtype {array.dtype}")
    cells = array.shape[:-1]
    tolerance = sum_tolerance(array.dtype)
    finite = np.isfinite(array)
    if not finite.all():
        bad = int(np.argmin(finite.all(axis=-1).ravel()))
        raise EvidenceError(f"{name} holds NaN or infinite masses at cell {_cell(bad, cells)}")
    lowest = array.min(axis=-1)
    if (lowest < -tolerance).any():
        bad = int(np.argmin(lowest.ravel()))
        raise EvidenceError(
            f"{name} holds a negative mass {float(lowest.ravel()[bad])!r} "
            f"at cell {_cell(bad, cells)}; masses must be >= 0"
        )
    empty = array[..., 0]
    if (np.abs(empty) > tolerance).any():
        bad = int(np.argmax(np.abs(empty).ravel()))
        raise EvidenceError(
            f"{name} puts mass {float(empty.ravel()[bad])!r} on the empty set "
            f"at cell {_cell(bad, cells)}; the empty set must hold nothing"
        )
    error = np.abs(array.sum(axis=-1) - 1.0)
    if (error > tolerance).any():
        bad = int(np.argmax(error.ravel()))
        total = float(array.reshape(-1, size)[bad].sum())
        raise EvidenceError(
            f"{name} masses sum to {total!r} at cell {_cell(bad, cells)}; "
            f"each cell must sum to 1 (within {tolerance:g})"
        )
    return array
