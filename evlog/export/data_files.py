"""``--format csv`` and ``npz``: the chosen cells' timeline, the chosen frames' arrays.

What the files hold: docs/export_check.md#evlog-export-timelines-arrays-and-pictures.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import FILTER_SETS, theta_name
from evlog.measurements import GridGeometry
from evlog.output.csv_tables import TimelineTable
from evlog.output.grid_fields import field_values
from evlog.runs.grid_frames import GridFrame
from evlog.runs.run_reader import RunInfo

__all__ = ["write_npz", "write_timeline_csv"]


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


_EPOCH: Final = (1980, 1, 1, 0, 0, 0)


def _write_member(archive: zipfile.ZipFile, key: str, array: NDArray[np.generic]) -> None:
    member = zipfile.ZipInfo(f"{key}.npy", date_time=_EPOCH)
    member.compress_type = zipfile.ZIP_DEFLATED
    with archive.open(member, "w", force_zip64=True) as stream:
        np.lib.format.write_array(stream, np.asanyarray(array), allow_pickle=False)


def write_npz(
    path: Path,
    frames: Iterable[GridFrame],
    info: RunInfo,
    fields: Sequence[str],
) -> int:
    """Write at ``path`` the ``fields`` of ``frames``; the number of frames written."""
    stacks: dict[str, list[NDArray[np.generic]]] = {name: [] for name in fields}
    indices: list[int] = []
    stamps: list[int] = []
    times: list[float] = []
    for frame in frames:
        indices.append(frame.index)
        stamps.append(frame.stamp_ns)
        times.append(frame.time_s)
        for name in fields:
            stacks[name].append(np.asarray(field_values(name, frame.masses, frame.layers())))
    geometry = info.geometry
    extra: dict[str, NDArray[np.generic]] = {
        "frames": np.array(indices, np.int64),
        "stamps": np.array(stamps, np.int64),
        "times": np.array(times, np.float64),
        "fields": np.array(list(fields), dtype=str),
        "sets": np.array([theta_name(s) for s in FILTER_SETS], dtype=str),
        "set_masks": np.array(FILTER_SETS, np.uint8),
        "resolution": np.array(geometry.resolution, np.float64),
        "origin": np.array([geometry.origin_x, geometry.origin_y], np.float64),
        "frame_id": np.array(info.frame_id, dtype=str),
    }
    with zipfile.ZipFile(path, "w", allowZip64=True) as archive:
        for name in fields:
            _write_member(archive, name, np.stack(stacks[name]))
        for key, array in extra.items():
            _write_member(archive, key, array)
    return len(indices)
