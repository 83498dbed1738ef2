"""What the pipeline needs of a sensor model, one Protocol per modality.

The pipeline holds one model per modality and asks it for one grid per frame;
:class:`~evlog.sensors.video.VideoDepthModel` and
:class:`~evlog.sensors.audio.AudioModel` are the spec's models (section 2), and any
other object with the same method can stand in for them (a finer depth model, a
model for a new localizer, a test double).
"""

from __future__ import annotations

from typing import Protocol

from evlog.measurements import DepthScan, GridGeometry, HumanDetections, SoundSources
from evlog.sensors.audio import AudioGrid
from evlog.sensors.video import VideoGrid

__all__ = ["AudioSensorModel", "VideoSensorModel"]


class VideoSensorModel(Protocol):
    """Turns a frame's depth scan and human detections into ``m_v``."""

    @property
    def geometry(self) -> GridGeometry:
        """The grid the model fills."""
        ...

    def grid(self, scan: DepthScan, humans: HumanDetections) -> VideoGrid:
        """The video + depth sensor grid of one frame."""
        ...


class AudioSensorModel(Protocol):
    """Turns a frame's sound sources (None: silence) into ``m_a``."""

    @property
    def geometry(self) -> GridGeometry:
        """The grid the model fills."""
        ...

    def grid(self, sound: SoundSources | None) -> AudioGrid:
        """The audio sensor grid of one frame."""
        ...
