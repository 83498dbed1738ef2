"""``--format csv``: ``timeline.csv`` of the chosen cells, from the run's grids.

The same table as ``evlog process --csv`` writes (:class:`~evlog.output.csv_tables.
TimelineTable`: frame, stamp_ns, t, row, col, x, y, every ``m:<set>``, ``bel:``/``pl:``
of the main sets, label, decision, staticity counter), but for any cells, read from
the stored grids. ``t`` counts from the run's first frame, whichever frames are
exported, so that it matches the run's other tables. The staticity counter is not
part of the grid: it comes from the run's ``/evlog/timeline`` for cells the run
tracked, and is ``nan`` for the others.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from evlog.measurements import GridGeometry
from evlog.output.csv_tables import TimelineTable
from evlog.runs.grid_frames import GridFrame

__all__ = ["write_timeline_csv"]


def _counters(frame: GridFrame, cells: Sequence[tuple[int, int]]) -> np.ndarray:
    """``(k,)`` float64 staticity counters of ``cells`` from the frame's timeline."""
    counters = np.full(len(cells), np.nan)
    timeline = frame.source.timeline
    if timeline is None:
        return counters
    tracked = {(int(c.row), int(c.col)): float(c.staticity_counter) for c in timeline.cells}
    for i, cell in enumerate(cells):
        counters[i] = tracked.get(cell, np.nan)
    return counters


def write_timeline_csv(
    path: Path,
    frames: Iterable[GridFrame],
    geometry: GridGeometry,
    cells: Sequence[tuple[int, int]],
) -> int:
    """Write at ``path`` the table of ``cells`` over ``frames``; the number of frames."""
    rows = np.array([r for r, _ in cells], np.intp)
    cols = np.array([c for _, c in cells], np.intp)
    written = 0
    with path.open("w", newline="", encoding="utf-8") as stream:
        table: TimelineTable | None = None
        for frame in frames:
            if table is None:
                # time_s is (stamp_ns - first) * 1e-9: rounding back is exact to
                # within days of recording (float64 keeps 15 digits)
                first = frame.stamp_ns - round(frame.time_s * 1e9)
                table = TimelineTable(stream, geometry, cells, first_stamp_ns=first)
            table.write_cells(
                frame.index,
                frame.stamp_ns,
                frame.masses[:, rows, cols].T,
                frame.label[rows, cols],
                frame.decision[rows, cols],
                _counters(frame, cells),
            )
            written += 1
        if table is None:  # no frame: the header alone
            TimelineTable(stream, geometry, cells)
    return written
