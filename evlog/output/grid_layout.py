"""The two cell layouts of ``/evlog/grid``: float32 masses (exact) or uint16 (compact).

Readers decode either by the message's own ``fields``: docs/outputs.md#compact-grids-opt-in-lossy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import FILTER_SETS
from evlog.output._pack import pack_grid, pack_grid_window, unpack_grid
from evlog.output._quantize import MASS_SCALE, pack_grid_uint16, unpack_grid_uint16
from evlog.output.output_params import GridMasses
from evlog.output.run_messages import COMPACT_GRID_CELL, COMPACT_GRID_FIELDS, GRID_CELL, GRID_FIELDS
from evlog.ros.message_types import RosMessage

__all__ = [
    "MASS_SCALE",
    "METADATA_KEY",
    "QUANTIZATION_TOLERANCE",
    "GridLayout",
    "grid_layout",
    "layout_of",
]

METADATA_KEY: Final = "grid_masses"
"""The key of the run's ``evlog`` metadata that describes compact masses (absent in a
float32 run, whose metadata stays as it was)."""

QUANTIZATION_TOLERANCE: Final = 1 / MASS_SCALE + 1e-6
"""How far a decoded uint16 mass may lie from the filter's float32 mass: less than
one step (1/65535) from the mass normalised by its cell's sum, plus the distance of
that float32 sum from 1 (a few float32 ulps, bounded here by 1e-6) and the float32
rounding of the decoded value. Comparisons against a compact run count differences
up to this as none."""


@dataclass(frozen=True, slots=True)
class GridLayout:
    """How one run's ``/evlog/grid`` cells hold the masses and the layers."""

    masses: GridMasses
    cell: np.dtype[np.void]
    """One cell's record: ``masses`` (8,), ``label``, ``decision``, ``occupancy``, pad."""
    fields: tuple[tuple[str, int, int], ...]
    """The Grid's ``fields``: (name, offset, PackedElementField type)."""
    tolerance: float
    """How far a decoded mass may be from the filter's (0: exact)."""

    @property
    def metadata(self) -> dict[str, str]:
        """What the run's ``evlog`` metadata record says of this layout (float32: nothing)."""
        if self.masses == "float32":
            return {}
        return {
            METADATA_KEY: (
                f"uint16: /evlog/grid's m:<set> fields hold q with mass = q / {MASS_SCALE}; "
                f"a cell's eight sum to {MASS_SCALE} (largest-remainder rounding, each "
                f"within 1/{MASS_SCALE} of the float32 mass normalised by its sum); "
                "label, decision and occupancy are the exact filter's; "
                "/evlog/perception is float32"
            )
        }

    def pack(
        self,
        planes: NDArray[np.float32],
        label: NDArray[np.uint8],
        decision: NDArray[np.uint8],
        occupancy: NDArray[np.int8],
        cells: NDArray[np.uint8],
    ) -> None:
        """Pack ``planes`` ``(8, n)`` and the readings ``(n,)`` into ``cells`` (bytes)."""
        n = planes.shape[1]
        raw = cells.reshape(n, self.cell.itemsize)
        if self.masses == "uint16":
            pack_grid_uint16(planes, label, decision, occupancy, raw.view(np.uint16), raw)
        else:
            pack_grid(planes, label, decision, occupancy, raw.view(np.float32), raw)

    def pack_window(
        self,
        planes: NDArray[np.float32],
        readings: tuple[NDArray[np.uint8], NDArray[np.uint8], NDArray[np.int8]],
        window: tuple[int, int, int, int],
        cells: NDArray[np.uint8],
    ) -> None:
        """Pack a window of ``planes`` ``(8, R, C)`` and the readings into ``cells``.

        ``window``: ``(row, col, rows, cols)``; ``readings``: label, decision and
        occupancy ``(R, C)``. ``cells``: the window's bytes, row-major.
        """
        row, col, rows, cols = window
        n = rows * cols
        raw = cells.reshape(n, self.cell.itemsize)
        if self.masses == "float32":
            label, decision, occupancy = readings
            pack_grid_window(
                planes, label, decision, occupancy, row, col, cols, raw.view(np.float32), raw
            )
            return
        rows_, cols_ = slice(row, row + rows), slice(col, col + cols)
        flat = np.ascontiguousarray(planes[:, rows_, cols_]).reshape(planes.shape[0], n)
        label, decision, occupancy = readings
        pack_grid_uint16(
            flat,
            np.ascontiguousarray(label[rows_, cols_]).reshape(n),
            np.ascontiguousarray(decision[rows_, cols_]).reshape(n),
            np.ascontiguousarray(occupancy[rows_, cols_]).reshape(n),
            raw.view(np.uint16),
            raw,
        )

    def unpack(
        self,
        cells: NDArray[np.uint8],
        planes: NDArray[np.float32],
        label: NDArray[np.uint8],
        decision: NDArray[np.uint8],
        occupancy: NDArray[np.int8],
    ) -> None:
        """The inverse of :meth:`pack`: ``planes`` ``(8, n)`` float32 and the readings."""
        n = planes.shape[1]
        raw = cells.reshape(n, self.cell.itemsize)
        if self.masses == "uint16":
            unpack_grid_uint16(raw.view(np.uint16), raw, planes, label, decision, occupancy)
        else:
            unpack_grid(raw.view(np.float32), raw, planes, label, decision, occupancy)

    def stored(self, planes: NDArray[np.float32]) -> NDArray[np.float32]:
        """The masses a reader gets back for ``planes`` ``(8, ...)``: rounded as stored.

        ``planes`` itself for float32 (exact); a new array for uint16.
        """
        if self.masses == "float32":
            return planes
        flat = np.ascontiguousarray(planes).reshape(len(FILTER_SETS), -1)
        n = flat.shape[1]
        cells = np.empty(n * self.cell.itemsize, np.uint8)
        layers = np.zeros(n, np.uint8), np.zeros(n, np.uint8), np.zeros(n, np.int8)
        self.pack(flat, *layers, cells)
        back = np.empty_like(flat)
        self.unpack(cells, back, *layers)
        return back.reshape(planes.shape)


_LAYOUTS: Final = {
    "float32": GridLayout("float32", GRID_CELL, GRID_FIELDS, 0.0),
    "uint16": GridLayout("uint16", COMPACT_GRID_CELL, COMPACT_GRID_FIELDS, QUANTIZATION_TOLERANCE),
}


def grid_layout(masses: GridMasses) -> GridLayout:
    """The layout of ``output.grid_masses`` = ``masses``."""
    return _LAYOUTS[masses]


def layout_of(fields: Sequence[RosMessage]) -> GridLayout:
    """The layout a decoded Grid's ``fields`` (PackedElementField messages) declare.

    The compact layout only when its fields are exactly the compact ones, in any
    order (runs list the masses first or the scene first); any other Grid is read as
    float32 cells (runs of every evlog version so far), whose size the reader checks.
    """
    declared = {(str(f.name), int(f.offset), int(f.type)) for f in fields}
    return _LAYOUTS["uint16"] if declared == set(COMPACT_GRID_FIELDS) else _LAYOUTS["float32"]
