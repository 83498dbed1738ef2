"""``--format npz``: the chosen fields of the chosen frames, as numpy arrays.

``grids.npz`` (read with ``numpy.load``) holds:

=================  ===========================  ========================================
key                shape, dtype                 content
=================  ===========================  ========================================
one per field      ``(k, rows, cols)``          ``m:<set>`` float32, ``bel:``/``pl:``
(``m:Hs``, ...)                                 float64, ``label`` / ``decision`` uint8,
                                                ``occupancy`` int8
``frames``         ``(k,)`` int64               the frames' indices in the run
``stamps``         ``(k,)`` int64               their stamps, nanoseconds
``times``          ``(k,)`` float64             seconds since the run's first frame
``fields``         ``(f,)`` str                 the field keys above, in order
``sets``           ``(8,)`` str                 the focal sets' names, FILTER_SETS order
``set_masks``      ``(8,)`` uint8               their bitmasks (what ``label`` holds)
``resolution``     ``()`` float64               metres per cell
``origin``         ``(2,)`` float64             ``x, y`` of the grid's corner (cell
                                                ``(0, 0)``'s lower left), metres
``frame_id``       ``()`` str                   the grid's frame
=================  ===========================  ========================================

Rows follow y and columns x (the OccupancyGrid convention). The archive is written
with fixed member dates, so the same run gives the same bytes.
"""

from __future__ import annotations

import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.evidence import FILTER_SETS, theta_name
from evlog.output.grid_fields import field_values
from evlog.runs.grid_frames import GridFrame
from evlog.runs.run_reader import RunInfo

__all__ = ["write_npz"]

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
