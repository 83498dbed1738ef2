"""A Foxglove layout for a run: the decisions and the labels side by side, coloured.

What it sets that the run cannot: docs/outputs.md#viewing-a-run-in-foxglove.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Final

from evlog.output.run_writer import TOPICS
from evlog.runs.run_reader import RunInfo

__all__ = ["FIELD_RANGES", "LAYOUT_FILE", "foxglove_layout", "write_foxglove_layout"]

LAYOUT_FILE: Final = "foxglove_layout.json"

FIELD_RANGES: Final = {
    "decision": (0, 3),
    "label": (0, 31),
    "occupancy": (-1, 100),
}
"""Each integer field's values (decision 0 unknown .. 3 free; label a bitmask of Θ's five
elements; occupancy -1 unknown, 0..100): a viewer would spread them over the whole
range of their type (0..255) and show one flat colour."""

_PANELS: Final = (("3D!evlog-decision", "decision"), ("3D!evlog-label", "label"))


def _panel(info: RunInfo, field: str) -> dict[str, object]:
    """A 3D panel seen from above the grid's centre, ``/evlog/grid`` coloured by ``field``."""
    geometry = info.geometry
    width, height = geometry.cols * geometry.resolution, geometry.rows * geometry.resolution
    low, high = FIELD_RANGES[field]
    hidden: dict[str, object] = {"visible": False}
    topics: dict[str, dict[str, object]] = {
        TOPICS["grid"]: {
            "visible": True,
            "frameLocked": True,
            "colorMode": "colormap",
            "colorMap": "turbo",
            "colorField": field,
            "minValue": low,
            "maxValue": high,
        },
        TOPICS["robot"]: {"visible": True, "type": "arrow"},
        TOPICS["field_of_view"]: {"visible": True},
        # drawn in the grid's plane, they would hide it: one click shows them
        TOPICS["perception"]: hidden,
        TOPICS["occupancy"]: hidden,
        TOPICS["map"]: hidden,
    }
    return {
        "cameraState": {
            "perspective": False,
            "distance": round(1.2 * max(width, height), 3),
            "phi": 0,
            "thetaOffset": 0,
            "target": [
                round(geometry.origin_x + width / 2, 3),
                round(geometry.origin_y + height / 2, 3),
                0,
            ],
            "targetOffset": [0, 0, 0],
            "targetOrientation": [0, 0, 0, 1],
            "fovy": 45,
            "near": 0.5,
            "far": 5000,
        },
        "followMode": "follow-none",
        "followTf": info.frame_id,
        "scene": {},
        "transforms": {},
        "topics": {topic: settings for topic, settings in topics.items() if topic in info.messages},
        "layers": {},
        "publish": {},
        "imageMode": {},
    }


def foxglove_layout(info: RunInfo) -> dict[str, object]:
    """The layout of the run ``info``: two 3D panels, by decision and by label."""
    return {
        "configById": {panel: _panel(info, field) for panel, field in _PANELS},
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {
            "first": _PANELS[0][0],
            "second": _PANELS[1][0],
            "direction": "row",
            "splitPercentage": 50,
        },
    }


def write_foxglove_layout(path: Path, info: RunInfo) -> None:
    """Write :func:`foxglove_layout` of ``info`` as JSON to ``path``."""
    path.write_text(json.dumps(foxglove_layout(info), indent=2) + "\n", encoding="utf-8")
