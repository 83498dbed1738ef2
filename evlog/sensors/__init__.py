"""Measurements to sensor grids: the inverse sensor models of spec section 2.

What each grid holds: docs/architecture.md#what-it-computes-and-where.
"""

from typing import TYPE_CHECKING

from evlog._lazy import export_lazily

if TYPE_CHECKING:
    from evlog.sensors.audio import AudioGrid, AudioModel
    from evlog.sensors.inverse_sensor_model import DepthReadingCounts
    from evlog.sensors.model_params import AudioParams, MapParams, VideoParams
    from evlog.sensors.video import DetectionCounts, VideoDepthModel, VideoGrid
    from evlog.sensors.walls import cells_without_humans

# each name's module is imported at its first use: docs/architecture.md#start-up
export_lazily(
    __name__,
    {
        "audio": ["AudioGrid", "AudioModel"],
        "inverse_sensor_model": ["DepthReadingCounts"],
        "model_params": ["AudioParams", "MapParams", "VideoParams"],
        "video": ["DetectionCounts", "VideoDepthModel", "VideoGrid"],
        "walls": ["cells_without_humans"],
    },
)

__all__ = [
    "AudioGrid",
    "AudioModel",
    "AudioParams",
    "DepthReadingCounts",
    "DetectionCounts",
    "MapParams",
    "VideoDepthModel",
    "VideoGrid",
    "VideoParams",
    "cells_without_humans",
]
