"""Exporting a run for plotting: timelines as CSV, grids as arrays, pictures.

``evlog export`` reads a run MCAP (:mod:`evlog.runs.run_reader`) and writes one
format into a folder: ``timeline.csv`` (:mod:`~evlog.export.tables`), ``grids.npz``
(:mod:`~evlog.export.arrays`), max-mass label maps and per-cell mass plots as PNG,
or the label maps as a GIF animation (:mod:`~evlog.export.pictures`, drawn by
:mod:`~evlog.export.label_map` and :mod:`~evlog.export.cell_plot` in the colours of
:mod:`~evlog.export.palette`).

>>> from evlog.export import ExportFormat, ExportRequest, export_run, parse_frames
>>> export_run(ExportRequest(Path("out/paper.run.mcap"), Path("out/pictures"),
...                          ExportFormat.PNG, cells=[(36, 28)], frames=parse_frames("9")))
"""

from evlog.export.exporter import ExportFormat, ExportRequest, ExportResult, export_run
from evlog.export.palette import SET_STYLES, SetStyle, style_of
from evlog.runs.selection import DEFAULT_FIELDS, FrameRange, chosen_fields, parse_frames

__all__ = [
    "DEFAULT_FIELDS",
    "SET_STYLES",
    "ExportFormat",
    "ExportRequest",
    "ExportResult",
    "FrameRange",
    "SetStyle",
    "chosen_fields",
    "export_run",
    "parse_frames",
    "style_of",
]
