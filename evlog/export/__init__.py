"""Exporting a run for plotting: timelines as CSV, grids as arrays, pictures, a layout.

``evlog export``'s formats: docs/export_check.md#evlog-export-timelines-arrays-and-pictures.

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
