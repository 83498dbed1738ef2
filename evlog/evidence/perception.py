"""The perception grid: audio and video fused by the modified conjunctive rule, eqs (1)-(2).

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.errors import EvidenceError
from evlog.evidence import _cell_kernels
from evlog.evidence.focal_sets import OMEGA, OMEGA_SIZE, F, H, O, omega_name
from evlog.evidence.support import Bounds, SimpleSupportGrid, union_bounds
from evlog.evidence.validation import check_masses, sum_tolerance

__all__ = ["PERCEPTION_SETS", "PerceptionGrid", "fuse_perception", "fuse_sensor_grids"]

PERCEPTION_SETS: Final = (H, H | O, F, OMEGA)
"""The Omega focal sets a perception grid holds, in the order of its last axis."""

_SLOT: Final = np.full(OMEGA_SIZE, -1, np.int8)
_SLOT[list(PERCEPTION_SETS)] = np.arange(len(PERCEPTION_SETS))


def fuse_perception(
    m_audio: NDArray[np.floating], m_video: NDArray[np.floating]
) -> NDArray[np.float64]:
    """Fuse an audio and a video grid over Omega, eqs (1)-(2).

    ``m_audio``, ``m_video``: ``(..., 8)`` masses over Omega in the interchange layout
    (any focal sets). Returns ``(..., 8)`` float64: their unnormalized conjunctive
    combination with the conflict added to F and nothing left on the empty set.
    The rule is symmetric in its two sources.
    """
    audio = check_masses(m_audio, OMEGA_SIZE, "m_audio", "Omega").astype(np.float64)
    video = check_masses(m_video, OMEGA_SIZE, "m_video", "Omega").astype(np.float64)
    if audio.shape != video.shape:
        raise EvidenceError(
            f"m_audio and m_video must have one shape, got {audio.shape} and {video.shape}"
        )
    fused = np.zeros_like(audio)
    audio_sets = [b for b in range(1, OMEGA_SIZE) if audio[..., b].any()]
    video_sets = [c for c in range(1, OMEGA_SIZE) if video[..., c].any()]
    for b in audio_sets:
        for c in video_sets:
            # (1) m(A) = sum over B & C = A of m_a(B) m_v(C), A = empty included
            fused[..., b & c] += audio[..., b] * video[..., c]
    # (2) the conflict goes to F: vision is trusted over audio
    fused[..., F] += fused[..., 0]
    fused[..., 0] = 0.0
    return fused


@dataclass(frozen=True, slots=True)
class PerceptionGrid:
    """A perception grid stored compactly: the masses of H, {H,O}, F and Omega.

    ``planes``: ``(4, rows, cols)`` float32, one plane per set in
    :data:`PERCEPTION_SETS` order (``m:H``, ``m:H+O``, ``m:F``, ``m:Omega``); each
    cell sums to 1. Planes, not interleaved cells, so that kernels vectorize.
    """

    planes: NDArray[np.float32]
    bounds: Bounds | None = None
    """A box outside which every cell is exactly ``m(Omega) = 1``; ``None``: anywhere."""

    @classmethod
    def vacuous(cls, shape: tuple[int, int]) -> PerceptionGrid:
        """A grid that says nothing: ``m(Omega) = 1`` everywhere."""
        planes = np.zeros((len(PERCEPTION_SETS), *shape), np.float32)
        planes[-1] = 1.0
        return cls(planes, (0, 0, 0, 0))

    @classmethod
    def from_masses(cls, masses: NDArray[np.floating], name: str = "m_p") -> PerceptionGrid:
        """Check a ``(rows, cols, 8)`` Omega grid and keep its four perception sets.

        Raises :class:`EvidenceError` if a cell holds mass on another subset of Omega:
        the temporal filter is built for the focal sets that the perception rule
        gives from evlog's sensor grids.
        """
        array = check_masses(masses, OMEGA_SIZE, name, "Omega")
        if array.ndim != 3:
            raise EvidenceError(f"{name} must be a (rows, cols, 8) grid, got shape {array.shape}")
        tolerance = sum_tolerance(array.dtype)
        for subset in range(1, OMEGA_SIZE):
            if _SLOT[subset] >= 0:
                continue
            stray = array[..., subset]
            if (stray > tolerance).any():
                bad = np.unravel_index(int(np.argmax(stray)), stray.shape)
                allowed = ", ".join(omega_name(s) for s in PERCEPTION_SETS)
                raise EvidenceError(
                    f"{name} puts mass {float(stray[bad])!r} on {omega_name(subset)} at cell "
                    f"{tuple(int(i) for i in bad)}; the filter takes perception focal sets "
                    f"{allowed}"
                )
        planes = np.moveaxis(array[..., list(PERCEPTION_SETS)], -1, 0)
        return cls(np.ascontiguousarray(planes, dtype=np.float32))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        _, rows, cols = self.planes.shape
        return rows, cols

    def to_masses(self) -> NDArray[np.float64]:
        """The grid in the interchange layout: ``(rows, cols, 8)`` float64 over Omega."""
        out = np.zeros((*self.shape, OMEGA_SIZE))
        out[..., list(PERCEPTION_SETS)] = np.moveaxis(self.planes, 0, -1)
        return out

    def interleaved(self) -> NDArray[np.float32]:
        """``(rows, cols, 4)`` float32: the cell layout of the ``/evlog/perception`` grid."""
        return np.ascontiguousarray(np.moveaxis(self.planes, 0, -1))


def fuse_sensor_grids(
    audio: SimpleSupportGrid, video: SimpleSupportGrid, into: PerceptionGrid | None = None
) -> tuple[PerceptionGrid, float]:
    """Fuse two grids of simple support functions, eqs (1)-(2), in closed form.

    With audio ``A`` (mass ``a``) and video ``B`` (mass ``b``) in a cell, the four
    products go to ``A & B`` (``a b``; F if empty, eq 2), ``A`` (``a (1 - b)``),
    ``B`` (``(1 - a) b``) and Omega (``(1 - a)(1 - b)``). Returns the perception grid
    and the total conflict mass moved onto F by eq (2), summed over cells. Only the
    box of cells that either grid's ``bounds`` holds is fused: elsewhere both are Omega.

    ``into``: a perception grid of the same shape, with bounds, that is no longer
    needed (the previous frame's): its planes are reused, only its box set vacuous
    again, instead of filling a new grid's every cell.
    """
    if audio.shape != video.shape:
        raise EvidenceError(
            f"the audio and video grids must have one shape, got {audio.shape} and {video.shape}"
        )
    bounds = union_bounds(audio.bounds, video.bounds)
    r0, r1, c0, c1 = bounds
    planes = _vacuous_planes(audio.shape, into)
    if r1 <= r0 or c1 <= c0:
        return PerceptionGrid(planes, (0, 0, 0, 0)), 0.0
    # every cell outside the box fuses Omega with Omega: m(Omega) = 1, no conflict
    grids = (*_in_box(audio, bounds), *_in_box(video, bounds))
    whole_rows = c0 == 0 and c1 == audio.shape[1]
    if whole_rows:  # the box's cells are a run of the planes' cells: fused in place
        fused, first = planes.reshape(len(PERCEPTION_SETS), -1), r0 * audio.shape[1]
    else:
        fused, first = np.empty((len(PERCEPTION_SETS), grids[0].size), np.float32), 0
    conflict = np.empty(grids[0].size, np.float32)
    bad = -1
    if not _cell_kernels.fuse_sensor_sets(*grids, fused, first, conflict):
        bad = _cell_kernels.fuse_simple(*grids, _SLOT, fused, first, conflict)
    if bad >= 0:
        row, col = divmod(bad, c1 - c0)
        cell = (r0 + row, c0 + col)
        sets = (omega_name(int(audio.focal[cell])), omega_name(int(video.focal[cell])))
        raise EvidenceError(
            f"fusing audio {sets[0]} with video {sets[1]} at cell {cell} gives a focal set "
            "that perception grids do not hold ("
            + ", ".join(omega_name(s) for s in PERCEPTION_SETS)
            + ")"
        )
    if not whole_rows:
        planes[:, r0:r1, c0:c1] = fused.reshape(len(PERCEPTION_SETS), r1 - r0, c1 - c0)
    return PerceptionGrid(planes, bounds), float(conflict.sum(dtype=np.float64))


def _vacuous_planes(shape: tuple[int, int], into: PerceptionGrid | None) -> NDArray[np.float32]:
    """Perception planes of ``shape`` that say nothing: ``into``'s, made vacuous, or new."""
    if into is None or into.shape != shape or into.bounds is None:
        return PerceptionGrid.vacuous(shape).planes
    r0, r1, c0, c1 = into.bounds
    planes = into.planes
    planes[:-1, r0:r1, c0:c1] = 0.0
    planes[-1, r0:r1, c0:c1] = 1.0
    return planes


def _in_box(
    grid: SimpleSupportGrid, bounds: Bounds
) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """``grid``'s focal sets and masses over ``bounds``, flat (which holds its own box)."""
    if grid.bounds == bounds:
        focal, mass = grid.box_focal, grid.box_mass
    else:
        r0, r1, c0, c1 = bounds
        g0, g1, h0, h1 = grid.bounds
        focal = np.full((r1 - r0, c1 - c0), OMEGA, np.uint8)
        mass = np.zeros((r1 - r0, c1 - c0), np.float32)
        if g1 > g0 and h1 > h0:
            box = slice(g0 - r0, g1 - r0), slice(h0 - c0, h1 - c0)
            focal[box], mass[box] = grid.box_focal, grid.box_mass
    return (
        np.ascontiguousarray(focal).ravel(),
        np.ascontiguousarray(mass, dtype=np.float32).ravel(),
    )
