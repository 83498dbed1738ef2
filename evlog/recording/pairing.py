"""What the synchronizer hands the placer: a depth message and what joined its frame.

A leaf, so that neither imports its sibling.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

from evlog.recording import detections as det
from evlog.recording import sound as snd
from evlog.ros.message_types import RosMessage

__all__ = ["Detections", "Pairing", "Stamped"]

Detections = det.SpatialDetections | det.CameraDetections
"""What a detection message's adapter makes of it (3D points, or pixels of a camera)."""

_Item = TypeVar("_Item")


@dataclass(frozen=True, slots=True)
class Stamped(Generic[_Item]):
    """A message (or what its adapter made of it) at its header stamp."""

    stamp_ns: int
    topic: str
    item: _Item


@dataclass(frozen=True, slots=True)
class Pairing:
    """A depth message and the detection and sound messages that joined its frame."""

    stamp_ns: int
    depth_topic: str
    depth_type: str
    depth: RosMessage
    """The decoded depth message (LaserScan, depth Image or PointCloud2)."""
    humans: Stamped[Detections] | None
    """Detections (:mod:`evlog.recording.detections`) within the tolerance, or None."""
    sound: Stamped[snd.SoundReading] | None
    """Sound sources (:class:`~evlog.recording.sound.SoundReading`) within it, or None."""
    final: bool = False
    """Emitted at the end of the recording (no later pose sample can come), not by the
    stream having passed it."""
