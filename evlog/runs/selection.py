"""What an export covers: a selection of frames, a list of cells, a list of fields."""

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
    "FrameSpan",
    "chosen_cells",
    "chosen_fields",
    "parse_frames",
]

DEFAULT_FIELDS: Final = (*MASS_FIELDS, *LAYER_FIELDS)
"""What npz holds unless ``--field`` says otherwise: every mass, and the layers."""


@dataclass(frozen=True, slots=True)
class FrameSpan:
    """Frames ``start, start + step, ...`` below ``stop`` (``stop`` None: to the end)."""

    start: int = 0
    stop: int | None = None
    step: int = 1

    def __contains__(self, index: object) -> bool:
        return (
            isinstance(index, int)
            and index >= self.start
            and (self.stop is None or index < self.stop)
            and (index - self.start) % self.step == 0
        )

    def __str__(self) -> str:
        if self.stop == self.start + 1:
            return str(self.start)
        text = f"{self.start}:{'' if self.stop is None else self.stop}"
        return text if self.step == 1 else f"{text}:{self.step}"


_ALL: Final = (FrameSpan(),)


@dataclass(frozen=True, slots=True)
class FrameRange:
    """The frames ``--frames`` chose: those of any of ``spans`` (default: every frame)."""

    spans: tuple[FrameSpan, ...] = _ALL
    last: bool = False
    """The run's last frame too (``last``): a frame index once :meth:`resolved` knows
    how many frames the run has."""

    def __contains__(self, index: object) -> bool:
        return any(index in span for span in self.spans)

    def __str__(self) -> str:
        return ",".join([*(str(span) for span in self.spans), *(["last"] if self.last else [])])

    def resolved(self, frames: int) -> FrameRange:
        """The same frames in a run of ``frames`` frames, ``last`` made an index."""
        if not self.last or frames < 1:
            return self
        return FrameRange((*self.spans, FrameSpan(frames - 1, frames)))

    @property
    def everything(self) -> bool:
        """Whether every frame is chosen."""
        return any(s.start == 0 and s.stop is None and s.step == 1 for s in self.spans)

    @property
    def start(self) -> int:
        """The first frame that can be chosen."""
        return min((span.start for span in self.spans), default=0)

    @property
    def stop(self) -> int | None:
        """One past the last frame that can be chosen (None: no end)."""
        if self.last or any(span.stop is None for span in self.spans):
            return None
        return max((span.stop or 0 for span in self.spans), default=0)

    def indices(self, frames: int) -> list[int]:
        """The chosen indices of a run of ``frames`` frames, in order."""
        return [index for index in range(frames) if index in self]


def _span(part: str, text: str) -> FrameSpan:
    pieces = part.split(":")
    if len(pieces) > 3 or not part.strip():
        raise ValueError(part)
    numbers = [int(p) if p.strip() else None for p in pieces]
    if len(numbers) == 1:
        assert numbers[0] is not None
        span = FrameSpan(numbers[0], numbers[0] + 1)
    else:
        start, stop = numbers[0] or 0, numbers[1]
        step = numbers[2] if len(numbers) == 3 and numbers[2] is not None else 1
        span = FrameSpan(start, stop, step)
    if span.start < 0 or span.step < 1 or (span.stop is not None and span.stop <= span.start):
        raise ConfigError(
            f"--frames {text!r}: {part!r} selects no frame: indices start at 0, A:B means "
            "A <= frame < B, and a step S (A:B:S) is at least 1"
        )
    return span


def parse_frames(text: str | None) -> FrameRange:
    """``'0,10,20:40:5'``: frame indices and ``A:B[:S]`` ranges, as a :class:`FrameRange`.

    None, ``''`` and ``':'``: every frame.

    A comma-separated list of indices and ranges over the run's frame indices (from 0, as in
    ``timeline.csv``): ``N`` is frame ``N``; ``A:B`` is ``A <= frame < B`` (Python's slices:
    ``:5`` the first five, ``20:`` from frame 20 on); ``A:B:S`` every ``S``-th from ``A``.
    ``0,10,20:40:5`` is frames 0, 10, 20, 25, 30 and 35. ``last`` is the run's last frame
    (whose grid is always written): ``0,last``.
    """
    if text is None or text.strip() in {"", ":"}:
        return FrameRange()
    parts = [part.strip() for part in text.split(",")]
    last = "last" in (part.lower() for part in parts)
    try:
        spans = tuple(_span(part, text) for part in parts if part.lower() != "last")
    except ConfigError:
        raise
    except ValueError:
        raise ConfigError(
            f"--frames must be frame indices and ranges separated by commas (N, A:B, A:, :B, "
            f"A:B:S, last; e.g. 0,10,20:40:5), got {text!r}"
        ) from None
    return FrameRange(spans, last)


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
