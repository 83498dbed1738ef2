"""The evidential filter over time, eqs (5)-(19): its state, its parameters, its step.

docs/architecture.md#what-it-computes-and-where.
"""

from __future__ import annotations

import functools
import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from evlog.errors import EvidenceError
from evlog.evidence import _cell_kernels
from evlog.evidence.focal_sets import THETA, THETA_SIZE
from evlog.evidence.perception import PerceptionGrid
from evlog.evidence.readings import DECISION_MARGIN, LABEL_TIE_TOLERANCE
from evlog.settings import check_record, setting

__all__ = ["FILTER_SETS", "CellReadings", "Decay", "EvidentialFilter", "FilterParams", "StepReport"]

FILTER_SETS: Final = _cell_kernels.FILTER_SETS

Decay = Literal["per_frame", "per_second"]


@dataclass(frozen=True, slots=True)
class FilterParams:
    """The filter's parameters; the defaults are the paper's (section 5.2), per second.

    Spec 1.1 (section 5): ``decay: per_second`` by default, so that the filter's
    memory and the staticity delay are in seconds whatever the sensor's rate (the
    paper steps once per second, where both readings agree). ``per_frame`` is the
    paper's step taken literally, for evenly spaced observations.

    Each field declares its config setting (:func:`evlog.settings.setting`); the
    configuration's table, defaults and checks are derived from these declarations.
    """

    gamma: float = field(
        default=0.4,
        metadata=setting(
            "filter.gamma", "discount rate toward ignorance, eq (7)", low=0.0, finite=False
        ),
    )
    """Rate of the discount toward ignorance, eq (7): per second or per frame
    (``inf``: forget everything at once)."""
    delta: float = field(
        default=0.5,
        metadata=setting(
            "filter.delta", "occupancy threshold of the staticity check, eq (16)", low=0.0, high=1.0
        ),
    )
    """Occupancy threshold of the staticity check, eq (16)."""
    delta_t: float = field(
        default=6,
        metadata=setting(
            "filter.delta_t", "seconds (or frames) occupied before static", low=0.0, finite=False
        ),
    )
    """How long a cell must stay occupied before mobile mass turns static: seconds
    with ``decay: per_second``, frames with ``per_frame`` (``inf``: never)."""
    decay: Decay = field(
        default="per_second", metadata=setting("filter.decay", "what gamma and delta_t count")
    )

    def __post_init__(self) -> None:
        check_record(self, EvidenceError)


@dataclass(frozen=True, slots=True)
class StepReport:
    """What one step moved, summed over the grid's cells."""

    conflict_to_mobile: float
    """Mass moved by eq (13): cells believed free, now seen occupied."""
    conflict_to_free: float
    """Mass moved by eq (14): cells believed occupied, now seen free."""


@dataclass(frozen=True, slots=True)
class CellReadings:
    """Per-cell readings of the estimate (spec section 6), each ``(rows, cols)``."""

    label: NDArray[np.uint8]
    """Bitmask of the max-mass focal set."""
    decision: NDArray[np.uint8]
    """A :class:`~evlog.evidence.readings.Decision` value."""
    occupancy: NDArray[np.int8]
    """0..100 from the pignistic probability of F, -1 where ignorance dominates."""


_DEFAULTS: Final = FilterParams()
"""The defaults of :class:`EvidentialFilter`'s parameters: :class:`FilterParams`'s."""
_THETA_SLOT: Final = FILTER_SETS.index(THETA)
_CHUNK: Final = 1 << 14
"""Cells per kernel call: the conflict sums need a scratch buffer this long, not one
as long as the grid."""


@functools.cache
def _helper() -> ThreadPoolExecutor | None:
    """One thread that steps half of a grid's chunks beside the caller; None on one core."""
    if (os.cpu_count() or 1) < 2:
        return None
    return ThreadPoolExecutor(1, thread_name_prefix="evlog-filter")


class EvidentialFilter:
    """The temporal evidential filter on a grid of cells.

    >>> f = EvidentialFilter((rows, cols), gamma=0.4, delta=0.5, delta_t=6)
    >>> f.step(m_p, stamp=t)  # m_p: (rows, cols, 8) masses over Omega; t in seconds
    >>> f.masses()           # (rows, cols, 32) masses over Theta, a copy

    The state starts vacuous (``m(Theta) = 1``, counters 0). Internally each cell
    holds the eight focal sets of :data:`FILTER_SETS` as float32 planes and a
    float64 staticity counter: 40 bytes per cell.
    """

    def __init__(
        self,
        shape: tuple[int, int],
        gamma: float = _DEFAULTS.gamma,
        delta: float = _DEFAULTS.delta,
        delta_t: float = _DEFAULTS.delta_t,
        decay: Decay = _DEFAULTS.decay,
    ) -> None:
        if (
            len(shape) != 2
            or not all(isinstance(n, int | np.integer) for n in shape)
            or min(shape) < 1
        ):
            raise EvidenceError(f"the grid shape must be two positive integers, got {shape!r}")
        self.params: Final = FilterParams(gamma, delta, delta_t, decay)
        self.shape: Final = (int(shape[0]), int(shape[1]))
        cells = self.shape[0] * self.shape[1]
        self._state = np.zeros((len(FILTER_SETS), cells), np.float32)
        self._state[_THETA_SLOT] = 1.0
        self._counter = np.zeros(cells, np.float64)
        self._conflict = np.zeros((2, min(cells, _CHUNK)), np.float32)
        self._conflict_2 = np.zeros_like(self._conflict)
        """The helper thread's scratch for the conflict (:func:`_helper`)."""
        self._live = np.zeros(-(-cells // _CHUNK), np.bool_)
        self._moved = np.zeros((self._live.size, 2))
        """Per chunk: the mass its last step moved by eqs (13) and (14)."""
        self._evidence = np.zeros(cells, np.uint8)
        """Per chunk of :data:`_CHUNK` cells: whether any of its cells is not vacuous."""
        self._last_stamp: float | None = None
        self._readings: CellReadings | None = None
        """The readings of the state as it is, once asked for (:meth:`readings`)."""
        self.frames = 0
        """How many steps the filter has taken."""

    @classmethod
    def from_params(cls, shape: tuple[int, int], params: FilterParams) -> EvidentialFilter:
        """A filter on a grid of ``shape`` with a config's ``filter`` section."""
        return cls(shape, params.gamma, params.delta, params.delta_t, params.decay)

    @property
    def state_bytes_per_cell(self) -> int:
        """Bytes of state per cell (masses and counter)."""
        return (self._state.nbytes + self._counter.nbytes) // self._counter.size

    def _time_step(self, stamp: float | None) -> tuple[float, float]:
        """The discount ``alpha`` and the counter increment for a step at ``stamp``."""
        gamma = self.params.gamma
        if stamp is not None:
            if not math.isfinite(stamp):
                raise EvidenceError(f"stamp must be a finite number of seconds, got {stamp!r}")
            if self._last_stamp is not None and stamp < self._last_stamp:
                raise EvidenceError(
                    f"stamps must not go backwards: got {stamp!r} after {self._last_stamp!r}"
                )
        if self.params.decay == "per_frame":
            return math.exp(-gamma), 1.0
        if stamp is None:
            raise EvidenceError("filter.decay 'per_second' needs the stamp of every frame")
        seconds = 0.0 if self._last_stamp is None else stamp - self._last_stamp
        return math.exp(-gamma * seconds), seconds

    def step(
        self, m_p: NDArray[np.floating] | PerceptionGrid, stamp: float | None = None
    ) -> StepReport:
        """Advance by one frame with perception ``m_p``, observed at ``stamp`` seconds.

        ``m_p``: a ``(rows, cols, 8)`` grid of masses over Omega in the interchange
        layout (focal sets among H, {H,O}, F, Omega), or a :class:`PerceptionGrid`.
        ``stamp`` is needed with ``decay: per_second`` and must not decrease.
        """
        grid = m_p if isinstance(m_p, PerceptionGrid) else PerceptionGrid.from_masses(m_p)
        if grid.shape != self.shape:
            raise EvidenceError(
                f"m_p covers a {grid.shape} grid but the filter's grid is {self.shape}"
            )
        alpha, dtau = self._time_step(stamp)
        self._readings = None
        perception = grid.planes.reshape(grid.planes.shape[0], -1)
        seen_from, seen_to = self._seen_cells(grid)
        cells = self._counter.size
        chunks = [
            chunk
            for chunk, start in enumerate(range(0, cells, _CHUNK))
            # a chunk that is vacuous and sees nothing stays exactly vacuous, its
            # counters 0, and moves no mass: it is left out
            if self._live[chunk] or (start < seen_to and start + _CHUNK > seen_from)
        ]
        step = (perception, alpha, dtau)
        helper = _helper() if len(chunks) > 1 else None
        if helper is None:
            self._step_chunks(chunks, step, self._conflict)
        else:
            # the first chunk here (it compiles the kernel on a first call), the second
            # half on the helper thread, the rest here: the kernel releases the GIL
            half = (len(chunks) + 1) // 2
            self._step_chunks(chunks[:1], step, self._conflict)
            other = helper.submit(self._step_chunks, chunks[half:], step, self._conflict_2)
            self._step_chunks(chunks[1:half], step, self._conflict)
            other.result()
        moved = np.zeros(2)
        for chunk in chunks:  # summed in the chunks' order, however they were stepped
            moved += self._moved[chunk]
        if stamp is not None:
            self._last_stamp = stamp
        self.frames += 1
        return StepReport(float(moved[0]), float(moved[1]))

    def _step_chunks(
        self,
        chunks: list[int],
        step: tuple[NDArray[np.float32], float, float],
        conflict: NDArray[np.float32],
    ) -> None:
        """Step the cells of ``chunks`` (eqs 7-19); each chunk's moved mass to ``_moved``."""
        perception, alpha, dtau = step
        cells = self._counter.size
        for chunk in chunks:
            start = chunk * _CHUNK
            stop = min(start + _CHUNK, cells)
            self._live[chunk] = _cell_kernels.filter_step(
                self._state,
                self._counter,
                perception,
                alpha,
                self.params.delta,
                float(self.params.delta_t),
                dtau,
                conflict,
                self._evidence,
                start,
                stop,
            )
            self._moved[chunk] = conflict[:, : stop - start].sum(axis=1, dtype=np.float64)

    def _seen_cells(self, grid: PerceptionGrid) -> tuple[int, int]:
        """The flat cells ``[first, end)`` of the rows where ``grid`` may say something."""
        if grid.bounds is None:
            return 0, self._counter.size
        first_row, end_row, first_col, end_col = grid.bounds
        if end_row <= first_row or end_col <= first_col:
            return 0, 0
        cols = self.shape[1]
        return first_row * cols, end_row * cols

    def evidence(self) -> NDArray[np.uint8]:
        """``(rows, cols)``: 1 where the estimate's cell is not exactly vacuous, else 0.

        Vacuous is ``m(Theta) = 1`` bit for bit (every other mass +0). A read-only view
        that the next :meth:`step` changes.
        """
        view = self._evidence.reshape(self.shape).view()
        view.flags.writeable = False
        return view

    def masses(self) -> NDArray[np.float64]:
        """The estimate: ``(rows, cols, 32)`` float64 masses over Theta, a copy."""
        out = np.zeros((self._counter.size, THETA_SIZE))
        out[:, list(FILTER_SETS)] = self._state.T
        return out.reshape(*self.shape, THETA_SIZE)

    def planes(self, *, copy: bool = True) -> NDArray[np.float32]:
        """The estimate as stored: ``(8, rows, cols)`` float32 planes.

        One plane per focal set of :data:`FILTER_SETS`, in that order. A copy, or
        with ``copy=False`` a read-only view that the next :meth:`step` changes.
        """
        planes = self._state.reshape(len(FILTER_SETS), *self.shape)
        if copy:
            return planes.copy()
        view = planes.view()
        view.flags.writeable = False
        return view

    def counter(self) -> NDArray[np.int64] | NDArray[np.float64]:
        """Staticity counters ``(rows, cols)``: frames (int64) or seconds (float64)."""
        counter = self._counter.reshape(self.shape)
        if self.params.decay == "per_frame":
            return counter.astype(np.int64)
        return counter.copy()

    def counter_at(self, cells: NDArray[np.intp]) -> NDArray[np.float64]:
        """The staticity counters (frames or seconds) of flat cell indices ``cells``."""
        return self._counter[cells]

    def readings(self) -> CellReadings:
        """Max-mass label, decision and occupancy of every cell (spec section 6).

        Read once per step: the same arrays until the next :meth:`step`.
        """
        if self._readings is not None:
            return self._readings
        cells = self._counter.size
        label = np.empty(cells, np.uint8)
        decision = np.empty(cells, np.uint8)
        occupancy = np.empty(cells, np.int8)
        _cell_kernels.read_cells(
            self._state, LABEL_TIE_TOLERANCE, DECISION_MARGIN, label, decision, occupancy
        )
        self._readings = CellReadings(
            label.reshape(self.shape), decision.reshape(self.shape), occupancy.reshape(self.shape)
        )
        return self._readings
