"""``evlog export``: a run's timelines, grids or pictures, for plotting."""

from __future__ import annotations

from pathlib import Path
from typing import Final

import click

from evlog.cli._options import cell_pairs, point_pairs

__all__ = ["FORMATS", "export"]

FORMATS: Final = ("csv", "npz", "png", "gif", "foxglove-layout")
"""The values of :class:`evlog.export.ExportFormat`, named here so that building the
command line loads no matplotlib (a test checks that the two agree)."""


def _crop(value: str | None) -> tuple[float, float, float, float] | None:
    if value is None:
        return None
    try:
        x0, y0, x1, y1 = (float(v) for v in value.split(","))
    except ValueError:
        raise click.BadParameter(f"{value!r} is not X0,Y0,X1,Y1", param_hint="--crop") from None
    if not (x0 < x1 and y0 < y1):
        raise click.BadParameter(f"{value!r} needs X0 < X1 and Y0 < Y1", param_hint="--crop")
    return (x0, y0, x1, y1)


@click.command("export")
@click.argument("run", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False, path_type=Path),
    help="The folder to write into (made if missing).",
)
@click.option(
    "--format",
    "fmt",
    required=True,
    type=click.Choice(FORMATS),
    help="csv: timeline.csv of the cells; npz: grids.npz; png: label maps and cell "
    "plots; gif: label_map.gif; foxglove-layout: foxglove_layout.json, a Foxglove layout "
    "that colours the run's grids by decision and by label.",
)
@click.option(
    "--cell",
    "cells",
    multiple=True,
    metavar="ROW,COL",
    help="A cell to export (repeatable); none: the cells the run tracked.",
)
@click.option(
    "--point",
    "points",
    multiple=True,
    metavar="X,Y",
    help="The cell holding a world point, in metres (repeatable).",
)
@click.option(
    "--frames",
    "frames",
    metavar="LIST",
    help="Frame indices and ranges, comma-separated: N, A:B (A <= frame < B), A:, :B, "
    "A:B:S (every S-th), last (the run's last frame); e.g. 0,10,20:40:5 or 0,last. "
    "Default: all.",
)
@click.option(
    "--field",
    "fields",
    multiple=True,
    metavar="NAME",
    help="npz: a field to store, e.g. m:Hs, bel:Hs+Hm, pl:F, label (repeatable); "
    "default: every m:<set>, label, decision, occupancy.",
)
@click.option(
    "--crop",
    metavar="X0,Y0,X1,Y1",
    help="png and gif: show only this part of the world (metres); default: what the run "
    "observed (the depth sensor's positions and field of view), with a margin.",
)
@click.option("--full", is_flag=True,
              help="png and gif: the whole grid (default: what the run observed).")  # fmt: skip
@click.option("--fps", type=click.IntRange(1, 50), default=4, show_default=True,
              help="gif: frames per second.")  # fmt: skip
@click.option("--force", is_flag=True, help="Replace existing files.")
def export(
    run: Path,
    out_dir: Path,
    fmt: str,
    cells: tuple[str, ...],
    points: tuple[str, ...],
    frames: str | None,
    fields: tuple[str, ...],
    crop: str | None,
    full: bool,
    fps: int,
    force: bool,
) -> None:
    """Export a run for plotting: CSV timelines, npz arrays, PNG or GIF pictures.

    RUN is a run MCAP written by evlog process (or replay). The label maps show each
    cell's max-mass focal set, as the paper's figures 4 and 5 do, with the static
    map's walls, the depth sensor and its field of view; the cell plots show a
    cell's masses over the whole run (the chosen frames marked). Frames are the
    run's frame indices, from 0; a few chosen frames are found through the file's
    index, not read through. Pictures show what the run observed (the depth
    sensor's positions and field of view over the run, with a margin): --full for
    the whole grid, --crop for any part.

    \b
    Examples:
      evlog export out/paper.run.mcap -o out/export --format png --frames 9 --cell 36,28
      evlog export out/paper.run.mcap -o out/export --format gif --full
      evlog export out/check/corridor.run.mcap -o out/c --format png --frames 0,300:600:50
      evlog export out/check/corridor.run.mcap -o out/c --format png --frames 550 --crop 9,9,17,16
      evlog export out/paper.run.mcap -o out/export --format csv --point 0.6,2.2
      evlog export out/paper.run.mcap -o out/export --format npz --field m:Hs --field label
      evlog export out/paper.run.mcap -o out/export --format foxglove-layout
    """
    from evlog.export import ExportFormat, ExportRequest, chosen_fields, export_run, parse_frames

    if fields and fmt != ExportFormat.NPZ.value:
        raise click.UsageError("--field applies to --format npz only")
    if fmt == ExportFormat.FOXGLOVE_LAYOUT.value and (cells or points or frames or crop or full):
        raise click.UsageError(
            "--format foxglove-layout takes no --cell, --point, --frames, --crop or --full: "
            "the layout is the whole run's"
        )
    if full and crop is not None:
        raise click.UsageError("--full and --crop exclude each other: the whole grid, or a part")
    request = ExportRequest(
        run=run,
        out_dir=out_dir,
        fmt=ExportFormat(fmt),
        cells=cell_pairs(cells),
        points=point_pairs(points),
        frames=parse_frames(frames),
        fields=chosen_fields(fields),
        force=force,
        fps=fps,
        crop=_crop(crop),
        full=full,
    )
    result = export_run(request)
    for note in result.notes:
        click.echo(f"  {note}", err=True)
    for path in result.files:
        click.echo(str(path))
    if request.fmt is ExportFormat.FOXGLOVE_LAYOUT:
        click.echo(f"{run}: open it in Foxglove, then import this layout", err=True)
        return
    click.echo(f"{run}: {result.frames} frame(s) exported as {fmt}", err=True)
