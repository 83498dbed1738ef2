"""Measurements to sensor grids: the inverse sensor models of spec section 2.

For each frame, :class:`VideoDepthModel` turns the depth scan and the human
detections into the video + depth grid ``m_v`` (free before each hit, {H,O} at it,
vacuous behind it and out of view, H in the detections' cells) and
:class:`AudioModel` turns the sound sources into the audio grid ``m_a`` (H on the
union of the sources' cones). Both are :class:`~evlog.evidence.SimpleSupportGrid`
on the world grid, placed by the sensors' poses, vectorised with numpy over the
cells each sensor can reach. Parameters are :class:`VideoParams`,
:class:`AudioParams` and :class:`MapParams` (``map.walls_exclude_humans``).
"""

from evlog.sensors.audio import AudioGrid, AudioModel
from evlog.sensors.inverse_sensor_model import DepthReadingCounts
from evlog.sensors.model_params import AudioParams, MapParams, VideoParams
from evlog.sensors.video import DetectionCounts, VideoDepthModel, VideoGrid
from evlog.sensors.walls import cells_without_humans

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
