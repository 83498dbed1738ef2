"""Which frames' grids a run writes: ``output.every``, a number or ``auto``.

``auto`` writes every frame's grid while the grid's cells times the depth stream's
frame rate stay within :data:`CELLS_PER_SECOND`, else every Nth frame with the
smallest N that keeps it there; the last frame's grid is always written. See
docs/outputs.md.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Final

from evlog.measurements import GridGeometry

__all__ = ["CELLS_PER_SECOND", "EVERY_METADATA_KEY", "GridEvery", "grid_every"]

CELLS_PER_SECOND: Final = 3_000_000
"""The grid cells per second of recording that ``output.every: auto`` writes at most.

Every frame of the recordings evlog was built on stays under it (400 x 400 cells at
10 Hz, 1.6 M; the Hokuyo bag's 506 x 318 at 10 Hz, 1.6 M). A written grid cell costs
the writer thread about 70 ns (zstd, the CRC, the copies: ``bench/README.md``), so 3 M
a second keeps the writer near 0.2 s per second of recording (5x real time on its
own) and a late, dense grid (about 0.4 bytes a cell compressed) near 1.3 MB a second.
"""

EVERY_METADATA_KEY: Final = "every"
"""The key of the run's ``evlog`` metadata that records the frames whose grid it wrote."""


@dataclass(frozen=True, slots=True)
class GridEvery:
    """The frames whose grid a run writes: every ``every``-th, and the last."""

    every: int
    setting: int | str
    """``output.every`` as set: a number, or ``"auto"``."""
    cells: int
    """The grid's cells."""
    rate_hz: float | None
    """The depth stream's frame rate the choice was made with (None: not needed)."""

    @property
    def short(self) -> str:
        """``auto: every 4 frames and the last``, for ``evlog info``."""
        which = "every frame" if self.every == 1 else f"every {self.every} frames and the last"
        return f"{self.setting}: {which}" if self.setting == "auto" else which

    @property
    def line(self) -> str:
        """The run's report line: what was chosen, why, and how to have every grid."""
        if self.setting != "auto":
            return f"grids: {self.short} (output.every {self.setting})"
        rate = f"{self.rate_hz:.1f} Hz" if self.rate_hz else "an unknown frame rate"
        load = f"{self.cells:,} cells at {rate}"
        if self.every == 1:
            return f"grids: every frame (output.every auto: {load}, within {_budget()})"
        return (
            f"grids: every {self.every} frames and the last (output.every auto: {load} is "
            f"over {_budget()}); every frame's perception is written, so replay RUN -o "
            "full.mcap --set output.every=1 rebuilds every grid exactly"
        )

    def record(self) -> str:
        """The run's ``every`` metadata, as JSON."""
        return json.dumps(
            {
                "every": self.every,
                "setting": self.setting,
                "cells": self.cells,
                "rate_hz": self.rate_hz,
                "cells_per_second": CELLS_PER_SECOND,
                "last": "the last frame's grid is always written",
            }
        )

    def writes(self, index: int) -> bool:
        """Whether frame ``index`` has its grid written by the rule alone (the last aside)."""
        return index % self.every == 0

    @classmethod
    def from_record(cls, text: str) -> GridEvery | None:
        """The choice a run recorded (:meth:`record`); None when unreadable."""
        try:
            data: dict[str, Any] = json.loads(text)
            rate = data.get("rate_hz")
            return cls(
                int(data["every"]),
                data["setting"],
                int(data["cells"]),
                None if rate is None else float(rate),
            )
        except (ValueError, KeyError, TypeError):
            return None


def _budget() -> str:
    return f"{CELLS_PER_SECOND / 1e6:g} M cells/s"


def grid_every(setting: int | str, geometry: GridGeometry, rate_hz: float | None) -> GridEvery:
    """The frames to write the grid of, for ``output.every`` = ``setting``.

    ``rate_hz``: the depth stream's frame rate (messages per second; None or 0 when
    unknown: then every frame). A number is taken as it is.
    """
    cells = geometry.rows * geometry.cols
    if setting != "auto":
        return GridEvery(int(setting), setting, cells, rate_hz)
    if not rate_hz or not math.isfinite(rate_hz):
        return GridEvery(1, setting, cells, None)
    return GridEvery(max(1, math.ceil(cells * rate_hz / CELLS_PER_SECOND)), setting, cells, rate_hz)
