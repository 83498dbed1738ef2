"""``evlog export``: one run in, files for plotting out, put in place together.

The formats and the pictures' framing: docs/export_check.md.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Final

from evlog.errors import ConfigError
from evlog.export.data_files import write_npz, write_timeline_csv
from evlog.export.foxglove_layout import LAYOUT_FILE, write_foxglove_layout
from evlog.output.atomic import OutputSet, atomic_outputs
from evlog.runs.grid_frames import (
    GridFrame,
    chosen_frames,
    no_frame_error,
    run_frame_count,
    run_name,
    tracked_cells,
)
from evlog.runs.run_reader import RunInfo, read_run_info, run_frames, run_static_map
from evlog.runs.selection import DEFAULT_FIELDS, FrameRange, chosen_cells

__all__ = [
    "ExportFormat",
    "ExportRequest",
    "ExportResult",
    "export_run",
    "observed_extent",
]


class ExportFormat(enum.Enum):
    """What ``--format`` writes into the output folder."""

    CSV = "csv"
    """``timeline.csv``: the chosen cells' masses, bel and pl, label, every frame."""
    NPZ = "npz"
    """``grids.npz``: the chosen fields of the chosen frames as arrays."""
    PNG = "png"
    """``label_map_NNNN.png`` per frame and ``cell_rR_cC.png`` per chosen cell."""
    GIF = "gif"
    """``label_map.gif``: the label maps of the chosen frames as an animation."""
    FOXGLOVE_LAYOUT = "foxglove-layout"
    """``foxglove_layout.json``: a Foxglove layout that colours the run's grids."""


@dataclass(frozen=True, slots=True)
class ExportRequest:
    """One export: a run, a folder, a format and what to take from the run."""

    run: Path
    out_dir: Path
    fmt: ExportFormat
    cells: list[tuple[int, int]] = field(default_factory=list)
    """``--cell`` values; with ``points`` empty too, the cells the run tracked."""
    points: list[tuple[float, float]] = field(default_factory=list)
    frames: FrameRange = field(default_factory=FrameRange)
    fields: tuple[str, ...] = DEFAULT_FIELDS
    """npz only: the grid fields to store (:mod:`evlog.output.grid_fields`)."""
    force: bool = False
    fps: int = 4
    """gif only: frames per second of the animation."""
    crop: tuple[float, float, float, float] | None = None
    """png and gif: the part of the world the label maps show, ``(x0, y0, x1, y1)``
    in metres; None: what the run observed (:func:`observed_extent`), or the
    whole grid with ``full``."""
    full: bool = False
    """png and gif: draw the whole grid, not only what the run observed."""


@dataclass(slots=True)
class ExportResult:
    """What an export wrote."""

    files: list[Path] = field(default_factory=list)
    frames: int = 0
    """Frames of the run exported."""
    notes: list[str] = field(default_factory=list)
    """What the export could not do, or chose on its own."""


def export_run(request: ExportRequest) -> ExportResult:
    """Write what ``request`` asks for into ``request.out_dir``.

    Every file is written under a temporary name and all are put in place together
    once all are complete (:func:`~evlog.output.atomic.atomic_outputs`): a failure or
    an interrupt leaves the folder as it was, and no file replaces the run.

    Raises:
        ConfigError: a cell, point or frame range outside the run, a csv export with
            no cell to write, or an output that would replace the run.
        RecordingError: the run cannot be read.
        OutputError: a file exists already (without ``force``) or cannot be written.

    """
    info = read_run_info(request.run)
    with atomic_outputs(force=request.force, inputs=[request.run]) as outputs:
        return _export(request, info, outputs)  # put in place as the block ends


def _export(request: ExportRequest, info: RunInfo, outputs: OutputSet) -> ExportResult:
    result = ExportResult()
    request = replace(request, frames=request.frames.resolved(run_frame_count(info)))
    if request.fmt is ExportFormat.FOXGLOVE_LAYOUT:
        target = request.out_dir / LAYOUT_FILE
        write_foxglove_layout(outputs.path(target), info)
        result.files.append(target)
        result.frames = info.frames
        return result
    cells = _cells(request, info, result)
    frames = chosen_frames(info, request.frames)
    if request.fmt in (ExportFormat.CSV, ExportFormat.NPZ):
        _export_data(request, info, outputs, cells, frames, result)
    else:
        _export_pictures(request, info, outputs, cells, frames, result)
    return result


def _cells(request: ExportRequest, info: RunInfo, result: ExportResult) -> list[tuple[int, int]]:
    """The cells asked for; else, but for npz, the cells the run tracked (noted)."""
    cells = chosen_cells(info.geometry, request.cells, request.points)
    if not cells and request.fmt is not ExportFormat.NPZ:
        cells = tracked_cells(info)
        if cells:
            result.notes.append(f"cells: the {len(cells)} cell(s) the run tracked")
    return cells


def _export_data(
    request: ExportRequest,
    info: RunInfo,
    outputs: OutputSet,
    cells: list[tuple[int, int]],
    frames: Iterator[GridFrame],
    result: ExportResult,
) -> None:
    """The csv timeline of the cells, or the npz arrays of the frames."""
    out = request.out_dir
    if request.fmt is ExportFormat.CSV:
        if not cells:
            raise ConfigError(
                "--format csv writes cells' timelines: give --cell ROW,COL or --point X,Y "
                f"(the run {info.path} tracked no cell)"
            )
        target = out / "timeline.csv"
        result.frames = write_timeline_csv(outputs.path(target), frames, info.geometry, cells)
    else:
        target = out / "grids.npz"
        result.frames = write_npz(outputs.path(target), frames, info, request.fields)
    result.files.append(target)


MARGIN_M: Final = 1.0
"""Metres added around what was observed (at least; 5 % of its span on big scenes)."""

_NOT_THE_SCENE: Final = ("perception", "grid", "timeline", "frame_stats")


def observed_extent(info: RunInfo) -> tuple[float, float, float, float] | None:
    """``(x0, y0, x1, y1)`` metres: what the run observed, plus a margin, in the grid.

    Snapped outwards to cell edges. None when the run stores no scene (runs made
    before it did), or when what it observed is the whole grid anyway.
    """
    xs: list[float] = []
    ys: list[float] = []
    for frame in run_frames(info, skip=_NOT_THE_SCENE):
        if frame.field_of_view is not None:
            xs.extend(float(x) for x in frame.field_of_view[:, 0])
            ys.extend(float(y) for y in frame.field_of_view[:, 1])
        if frame.sensor is not None:
            xs.append(frame.sensor.x)
            ys.append(frame.sensor.y)
    points = [(x, y) for x, y in zip(xs, ys, strict=True) if math.isfinite(x + y)]
    if not points:
        return None
    g = info.geometry
    res = g.resolution
    grid = (g.origin_x, g.origin_y, g.origin_x + g.cols * res, g.origin_y + g.rows * res)
    lo_x, hi_x = min(p[0] for p in points), max(p[0] for p in points)
    lo_y, hi_y = min(p[1] for p in points), max(p[1] for p in points)
    margin = max(MARGIN_M, 0.05 * max(hi_x - lo_x, hi_y - lo_y))

    def snap(value: float, origin: float, *, up: bool) -> float:
        cells = (value - origin) / res
        return origin + (math.ceil(cells) if up else math.floor(cells)) * res

    box = (
        max(grid[0], snap(lo_x - margin, g.origin_x, up=False)),
        max(grid[1], snap(lo_y - margin, g.origin_y, up=False)),
        min(grid[2], snap(hi_x + margin, g.origin_x, up=True)),
        min(grid[3], snap(hi_y + margin, g.origin_y, up=True)),
    )
    if box[0] >= box[2] or box[1] >= box[3]:
        return None  # observed nothing inside the grid
    if all(math.isclose(a, b, abs_tol=res / 2) for a, b in zip(box, grid, strict=True)):
        return None
    return box


def _crop(
    request: ExportRequest, info: RunInfo, result: ExportResult
) -> tuple[float, float, float, float] | None:
    """The pictures' window: ``--crop``, else (but with ``--full``) what the run observed."""
    crop = request.crop
    if crop is None and not request.full:
        crop = observed_extent(info)
        if crop is not None:
            x0, y0, x1, y1 = crop
            result.notes.append(
                f"showing x {x0:g}..{x1:g} m, y {y0:g}..{y1:g} m: what the run observed, "
                "with a margin (--full: the whole grid)"
            )
    return crop


def _export_pictures(
    request: ExportRequest,
    info: RunInfo,
    outputs: OutputSet,
    cells: list[tuple[int, int]],
    frames: Iterator[GridFrame],
    result: ExportResult,
) -> None:
    """The png maps (and cell plots), or the gif animation of the frames."""
    # matplotlib only for pictures: loading it costs more than a small csv export
    from evlog.export.pictures import write_animation, write_pictures  # noqa: PLC0415

    out = request.out_dir
    static_map = run_static_map(info)
    if static_map is None:
        result.notes.append("no /evlog/map in the run: the pictures show no walls")
    name = run_name(info)
    crop = _crop(request, info, result)
    if request.fmt is ExportFormat.PNG:
        # the cell plots span the whole run: every grid then; else the chosen ones only
        read = chosen_frames(info, FrameRange() if cells else request.frames)
        files, maps = write_pictures(
            outputs, out, read, request.frames, info.geometry, name, static_map, cells,
            crop=crop,
        )  # fmt: skip
        if not maps:
            raise no_frame_error(info, request.frames, max(info.frames, info.grids))
        result.files += files
        result.frames = maps
        return
    target = out / "label_map.gif"
    result.frames = write_animation(
        outputs.path(target), frames, info.geometry, name, static_map, cells,
        fps=request.fps, crop=crop,
    )  # fmt: skip
    result.files.append(target)
