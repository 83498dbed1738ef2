"""``--format png`` and ``gif``: label maps, cell plots and the animation, on disk.

The files: docs/export_check.md#evlog-export-timelines-arrays-and-pictures.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Final

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.figure import Figure
from numpy.typing import NDArray

from evlog.export.cell_plot import cell_plot
from evlog.export.label_map import DPI, LabelMapFigure
from evlog.measurements import GridGeometry, StaticMap
from evlog.output.atomic import OutputSet
from evlog.runs.grid_frames import GridFrame
from evlog.runs.selection import FrameRange

__all__ = ["write_animation", "write_pictures"]

_METADATA: Final = {"Software": None}


def _save(figure: Figure, path: Path) -> None:
    figure.savefig(path, format="png", dpi=DPI, metadata=_METADATA)


def _walls(static_map: StaticMap | None, geometry: GridGeometry) -> NDArray[np.bool_] | None:
    if static_map is None or static_map.geometry.shape != geometry.shape:
        return None
    return static_map.occupied


def _show(figure: LabelMapFigure, frame: GridFrame) -> None:
    source = frame.source
    figure.show(
        frame.index, frame.time_s, frame.stamp_ns, frame.label, source.sensor, source.field_of_view
    )


def write_pictures(
    outputs: OutputSet,
    out_dir: Path,
    frames: Iterable[GridFrame],
    chosen: FrameRange,
    geometry: GridGeometry,
    name: str,
    static_map: StaticMap | None,
    cells: Sequence[tuple[int, int]],
    *,
    crop: tuple[float, float, float, float] | None = None,
) -> tuple[list[Path], int]:
    """A label map per frame of ``frames`` in ``chosen``, a plot per cell of ``cells``.

    ``frames``: every frame of the run with a grid. The cell plots span them all, the
    chosen frames marked (unless all are chosen). Every file is written through
    ``outputs`` (put in place together, when all are written). Returns the files and
    the number of label maps.

    Drawn by matplotlib's Agg renderer at a fixed size and dpi, with no software tag or date
    in their metadata, so that the same run gives the same bytes.
    """
    written: list[Path] = []
    maps: list[float] = []
    figure = LabelMapFigure(geometry, name, _walls(static_map, geometry), cells, crop)
    rows = np.array([r for r, _ in cells], np.intp)
    cols = np.array([c for _, c in cells], np.intp)
    times: list[float] = []
    masses: list[NDArray[np.float32]] = []
    labels: list[NDArray[np.uint8]] = []
    for frame in frames:
        times.append(frame.time_s)
        masses.append(frame.masses[:, rows, cols].T)
        labels.append(frame.label[rows, cols])
        if frame.index not in chosen:
            continue
        _show(figure, frame)
        target = out_dir / f"label_map_{frame.index:04d}.png"
        _save(figure.figure, outputs.path(target))
        written.append(target)
        maps.append(frame.time_s)
    if not maps:
        return written, 0
    marked = () if len(maps) == len(times) else tuple(maps)
    t = np.array(times, np.float64)
    for i, (row, col) in enumerate(cells):
        x, y = geometry.centre_of(row, col)
        title = f"{name}: cell (row {row}, col {col}), centre x = {x:.2f} m, y = {y:.2f} m"
        plot = cell_plot(
            title, t, np.array([m[i] for m in masses]), np.array([lb[i] for lb in labels]),
            marked,
        )  # fmt: skip
        target = out_dir / f"cell_r{row}_c{col}.png"
        _save(plot, outputs.path(target))
        written.append(target)
    return written, len(maps)


def write_animation(
    path: Path,
    frames: Iterable[GridFrame],
    geometry: GridGeometry,
    name: str,
    static_map: StaticMap | None,
    cells: Sequence[tuple[int, int]],
    *,
    fps: int,
    crop: tuple[float, float, float, float] | None = None,
) -> int:
    """Write at ``path`` the label maps of ``frames`` at ``fps``; the number of frames.

    Pillow, through matplotlib's PillowWriter, keeps every frame in memory until the end.
    """
    figure = LabelMapFigure(geometry, name, _walls(static_map, geometry), cells, crop)
    count = 0
    writer = PillowWriter(fps=fps)
    writer.setup(figure.figure, str(path), dpi=DPI)
    for frame in frames:
        _show(figure, frame)
        writer.grab_frame()
        count += 1
    writer.finish()
    return count
