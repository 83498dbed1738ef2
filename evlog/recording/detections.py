"""Human detections: ``vision_msgs`` 3D and 2D detection arrays to positions."""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.recording._common import stamp_ns
from evlog.ros.message_types import RosMessage

__all__ = [
    "CameraDetections",
    "SpatialDetections",
    "detections_2d",
    "detections_3d",
    "range_along",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SpatialDetections:
    """Detected people as 3D points in a sensor frame."""

    frame_id: str
    stamp_ns: int
    points: FloatArray
    """``(k, 3)`` positions in ``frame_id``."""
    dropped: int = 0
    """Detections with a non-finite position, left out."""


@dataclass(frozen=True, slots=True)
class CameraDetections:
    """Detected people as pixels of a camera image."""

    frame_id: str
    stamp_ns: int
    pixels: FloatArray
    """``(k, 2)`` ``(u, v)`` box centres, in pixels."""
    dropped: int = 0


def _class_ids(detection: RosMessage) -> set[str]:
    ids: set[str] = set()
    for result in detection.results:
        hypothesis = getattr(result, "hypothesis", None)
        ids.add(str(hypothesis.class_id if hypothesis is not None else result.id))
    return ids


def _wanted(detection: RosMessage, classes: Collection[str]) -> bool:
    return not classes or bool(_class_ids(detection) & set(classes))


def detections_3d(msg: RosMessage, classes: Collection[str] = ()) -> SpatialDetections:
    """The people of a ``vision_msgs/Detection3DArray`` (``classes`` empty: all).

    A detection is the centre of its bounding box, in the array header's frame. ROS 2
    (vision_msgs 4: ``bbox.center.position.x``, ``results[].hypothesis.class_id``) and ROS 1
    noetic (``bbox.center.x``, ``results[].id``) layouts are both read.
    """
    points = [
        (d.bbox.center.position.x, d.bbox.center.position.y, d.bbox.center.position.z)
        for d in msg.detections
        if _wanted(d, classes)
    ]
    array = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    finite = np.isfinite(array).all(axis=1)
    return SpatialDetections(
        msg.header.frame_id, stamp_ns(msg.header.stamp), array[finite], int((~finite).sum())
    )


def _centre(detection: RosMessage) -> tuple[float, float]:
    centre = detection.bbox.center
    position = getattr(centre, "position", None)
    if position is not None:  # vision_msgs 4 (ROS 2): vision_msgs/Pose2D
        return float(position.x), float(position.y)
    return float(centre.x), float(centre.y)  # noetic: geometry_msgs/Pose2D


def detections_2d(msg: RosMessage, classes: Collection[str] = ()) -> CameraDetections:
    """The people of a ``vision_msgs/Detection2DArray`` (``classes`` empty: all).

    A detection is the pixel of its box centre; the pixel's column gives a bearing from the
    camera (its ``CameraInfo``), and the range along it comes from the frame's depth scan
    (:func:`range_along`).
    """
    pixels = [_centre(d) for d in msg.detections if _wanted(d, classes)]
    array = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    finite = np.isfinite(array).all(axis=1)
    return CameraDetections(
        msg.header.frame_id, stamp_ns(msg.header.stamp), array[finite], int((~finite).sum())
    )


def range_along(
    origin: tuple[float, float],
    bearing: float,
    hits: FloatArray,
    tolerance: float,
) -> float | None:
    """The distance from ``origin`` to the depth hit nearest to world ``bearing``.

    ``hits`` is ``(n, 2)`` world points of the depth scan's beams (NaN for beams
    without a valid return); the nearest one in bearing, seen from ``origin``, is
    taken if it lies within ``tolerance`` radians of ``bearing``; else None.
    """
    offsets = hits - np.asarray(origin, dtype=np.float64)
    finite = np.isfinite(offsets).all(axis=1)
    if not finite.any():
        return None
    offsets = offsets[finite]
    seen = np.arctan2(offsets[:, 1], offsets[:, 0])
    gaps = np.abs(np.angle(np.exp(1j * (seen - bearing))))
    best = int(np.argmin(gaps))
    if gaps[best] > tolerance:
        return None
    return float(math.hypot(offsets[best, 0], offsets[best, 1]))
