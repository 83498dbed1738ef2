"""What an export covers: a range of frames, a list of cells, a list of fields.

``--frames A:B`` follows Python's slices over the run's frame indices (the index of
each frame the filter saw, from 0, as in ``timeline.csv``): ``9:10`` is frame 9,
``:5`` the first five, ``20:`` from frame 20 on; a single ``N`` is frame ``N``.
Cells are ``(row, col)`` of the grid; world points ``(x, y)`` name the cell holding
them. Fields are named as in :mod:`evlog.output.grid_fields`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

from evlog.errors import ConfigError
from evlog.measurements import GridGeometry
from evlog.output.grid_fields import LAYER_FIELDS, MASS_FIELDS, check_field

__all__ = [
    "DEFAULT_FIELDS",
    "FrameRange",
    "chosen_cells",
    "chosen_fields",
    "parse_frames",
]

DEFAULT_FIELDS: Final = (*MASS_FIELDS, *LAYER_FIELDS)
"""What npz holds unless ``--field`` says otherwise: every mass, and the layers."""


@dataclass(frozen=True, slots=True)
class FrameRange:
    """Frames ``start <= index < stop`` (``stop`` None: to the end)."""

    start: int = 0
    stop: int | None = None

    def __contains__(self, index: object) -> bool:
        return (
            isinstance(index, int)
            and index >= self.start
            and (self.stop is None or index < self.stop)
        )

    def __str__(self) -> str:
        return f"{self.start}:{'' if self.stop is None else self.stop}"


def parse_frames(text: str | None) -> FrameRange:
    """``'A:B'``, ``'A:'``, ``':B'`` or ``'N'`` as a :class:`FrameRange` (None: all)."""
    if text is None or text.strip() in {"", ":"}:
        return FrameRange()
    start_text, sep, stop_text = text.partition(":")
    try:
        start = int(start_text) if start_text.strip() else 0
        stop = int(stop_text) if stop_text.strip() else None
    except ValueError:
        raise ConfigError(
            f"--frames must be A:B, A:, :B or N with frame indices, got {text!r}"
        ) from None
    if not sep:
        stop = start + 1
    if start < 0 or (stop is not None and stop <= start):
        raise ConfigError(
            f"--frames {text!r} selects no frame: indices start at 0 and A:B means A <= frame < B"
        )
    return FrameRange(start, stop)


def chosen_cells(
    geometry: GridGeometry,
    cells: Sequence[tuple[int, int]],
    points: Sequence[tuple[float, float]],
) -> list[tuple[int, int]]:
    """The ``(row, col)`` of ``cells`` and of the cells holding ``points``, deduplicated."""
    chosen: list[tuple[int, int]] = []
    for row, col in cells:
        if not (0 <= row < geometry.rows and 0 <= col < geometry.cols):
            raise ConfigError(
                f"--cell {row},{col} is outside the {geometry.rows} x {geometry.cols} grid "
                f"(rows 0..{geometry.rows - 1}, cols 0..{geometry.cols - 1})"
            )
        chosen.append((row, col))
    for x, y in points:
        cell = geometry.cell_of(x, y)
        if cell is None:
            x_hi = geometry.origin_x + geometry.cols * geometry.resolution
            y_hi = geometry.origin_y + geometry.rows * geometry.resolution
            raise ConfigError(
                f"--point {x:g},{y:g} is outside the grid (x in [{geometry.origin_x:g}, "
                f"{x_hi:g}), y in [{geometry.origin_y:g}, {y_hi:g}) metres)"
            )
        chosen.append(cell)
    return list(dict.fromkeys(chosen))


def chosen_fields(fields: Sequence[str]) -> tuple[str, ...]:
    """``fields`` checked against what a run's grid gives (none: the defaults)."""
    if not fields:
        return DEFAULT_FIELDS
    return tuple(dict.fromkeys(check_field(name, "--field") for name in fields))
