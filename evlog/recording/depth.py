"""Depth messages (``LaserScan``, a depth ``Image``) to planar beams in the sensor's frame.

The rules: :func:`depth_image_beams`; docs/recordings.md#what-evlog-reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from evlog.recording._common import InvalidMessageError, stamp_ns
from evlog.ros.message_types import RosMessage

__all__ = [
    "NAN_REPORT_SHARE",
    "BeamReading",
    "PinholeCamera",
    "depth_image_beams",
    "laser_scan_beams",
    "nan_as_no_return",
    "nan_report",
]

FloatArray = NDArray[np.float64]

NAN_REPORT_SHARE = 0.05
"""Share of a recording's beams beyond which NaN ranges are worth a line in the report."""


@dataclass(frozen=True, slots=True)
class BeamReading:
    """Planar beams of one depth message, in its sensor's frame."""

    frame_id: str
    stamp_ns: int
    angles: FloatArray
    """``(n,)`` bearings, strictly increasing."""
    ranges: FloatArray
    """``(n,)`` ranges in metres, raw."""
    range_min: float
    range_max: float
    angle_min: float
    angle_max: float
    optical: bool
    """True for a camera optical frame (forward is ``+z``), False for ``+x`` forward."""
    clear_to: FloatArray | None = None
    """``(n,)`` or None: how far each no-return beam is known clear
    (:attr:`evlog.measurements.DepthScan.clear_to`: a cloud's bins whose points all
    lie outside the band)."""


@dataclass(frozen=True, slots=True)
class PinholeCamera:
    """The intrinsics of a ``sensor_msgs/CameraInfo`` that evlog uses."""

    frame_id: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_msg(cls, msg: RosMessage) -> PinholeCamera:
        """From a CameraInfo message (its ``k`` matrix; ROS 1's ``K``)."""
        k = np.asarray(getattr(msg, "k", None) if hasattr(msg, "k") else msg.K, dtype=np.float64)
        fx, fy, cx, cy = float(k[0]), float(k[4]), float(k[2]), float(k[5])
        if not (math.isfinite(fx) and fx > 0 and math.isfinite(fy) and fy > 0):
            raise InvalidMessageError("camera info without focal length", f"fx={fx!r}, fy={fy!r}")
        return cls(msg.header.frame_id, int(msg.width), int(msg.height), fx, fy, cx, cy)

    def bearing(self, u: FloatArray | float) -> FloatArray:
        """Planar bearing (x forward, y left) of pixel column(s) ``u``."""
        return np.arctan2(-(np.asarray(u, dtype=np.float64) - self.cx), self.fx)


def laser_scan_beams(msg: RosMessage) -> BeamReading:
    """The beams of a ``sensor_msgs/LaserScan``.

    Raises:
        InvalidMessageError: no beams; an angle increment of 0 or not finite, or
            beams that do not fit in a turn; a non-finite ``angle_min``; range limits
            that are not ``0 <= range_min < range_max``.

    """
    with np.errstate(invalid="ignore"):  # a signalling NaN (a flipped bit) stays a NaN
        ranges = np.asarray(msg.ranges, dtype=np.float64)
    increment = float(msg.angle_increment)
    start = float(msg.angle_min)
    low, high = float(msg.range_min), float(msg.range_max)
    if ranges.size == 0:
        raise InvalidMessageError("empty scan")
    if not math.isfinite(increment) or (increment == 0.0 and ranges.size > 1):
        raise InvalidMessageError("bad angle_increment", f"{increment!r}")
    if abs(increment) * (ranges.size - 1) > math.tau + 1e-6:
        raise InvalidMessageError(
            "bad angle_increment",
            f"{ranges.size} beams {increment!r} rad apart span more than a turn",
        )
    if not math.isfinite(start):
        raise InvalidMessageError("bad angle_min", f"{start!r}")
    if not 0.0 <= low < high:  # NaN fails too; range_max may be +inf (video.max_range)
        raise InvalidMessageError("bad range limits", f"range_min={low!r}, range_max={high!r}")
    angles = start + increment * np.arange(ranges.size, dtype=np.float64)
    if increment < 0:  # clockwise scans: present them counter-clockwise
        angles, ranges = angles[::-1].copy(), ranges[::-1].copy()
    return BeamReading(
        msg.header.frame_id,
        stamp_ns(msg.header.stamp),
        angles,
        ranges,
        low,
        high,
        float(angles[0]),
        float(angles[-1]),
        optical=False,
    )


def _pixels(msg: RosMessage) -> FloatArray:
    """The image as ``(height, width)`` float64 metres (16UC1 zeros become NaN)."""
    encoding = str(msg.encoding).upper()
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    order = ">" if int(msg.is_bigendian) else "<"
    if encoding in {"16UC1", "MONO16"}:
        dtype, scale = np.dtype(f"{order}u2"), 1e-3
    elif encoding == "32FC1":
        dtype, scale = np.dtype(f"{order}f4"), 1.0
    else:
        raise InvalidMessageError(
            "not a depth image", f"encoding {msg.encoding!r} (expected 16UC1 or 32FC1)"
        )
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < width * dtype.itemsize or data.size < step * height:
        raise InvalidMessageError(
            "truncated image", f"{data.size} bytes for {height}x{width}, step {step}"
        )
    rows = data[: step * height].reshape(height, step)[:, : width * dtype.itemsize]
    with np.errstate(invalid="ignore"):  # signalling NaNs of 32FC1 images stay NaNs
        values = np.ascontiguousarray(rows).view(dtype).astype(np.float64)
    if scale != 1.0:
        values = np.where(values == 0, np.nan, values * scale)
    return values


def depth_image_beams(
    msg: RosMessage, camera: PinholeCamera, rows: int, range_min: float, range_max: float
) -> BeamReading:
    """One beam per column of a depth image.

    A depth ``sensor_msgs/Image`` (``16UC1`` millimetres, 0 = no data; ``32FC1``
    metres) with its ``sensor_msgs/CameraInfo`` becomes one beam per image column (a
    ``sensor_msgs/LaserScan`` gives its beams directly: :func:`laser_scan_beams`):

    - rows: a band of ``depth_image_rows`` rows centred on the principal point's row
      ``cy`` (the horizontal plane through the optical centre, for a level camera);
    - reduction: per column, the nearest valid (finite, > 0) depth of the band; a column
      with none is ``+inf`` (no return) when the band holds ``+inf``, else NaN (invalid);
    - geometry: column ``u`` looks along bearing ``atan2(-(u - cx), fx)`` in a planar
      frame whose ``x`` is the optical ``z`` (forward) and ``y`` the optical ``-x``
      (left); the range is the depth along the ray, ``z * sqrt(1 + ((u - cx) / fx)^2)``;
      columns are reversed so that bearings increase; the field of view spans the outer
      pixel edges.

    Ranges are kept raw (NaN, inf, negative): the sensor model decides, and the frame
    placer counts the invalid ones. A NaN is invalid (REP 117), unless the config says
    the driver writes NaN for "no return" (``video.nan_is: no_return``, as Hokuyo's do):
    then :func:`nan_as_no_return` makes it ``+inf`` before the sensor model sees it, and
    :func:`nan_report` says in the closing report when NaN were common either way. Ranges
    below ``range_min`` (drivers' error codes) stay invalid.

    Raises:
        InvalidMessageError: not a depth encoding, a truncated buffer, or a size that
            differs from the camera info's.

    """
    depth = _pixels(msg)
    height, width = depth.shape
    if (width, height) != (camera.width, camera.height) and camera.width and camera.height:
        raise InvalidMessageError(
            "image and camera info disagree",
            f"image {width}x{height}, camera info {camera.width}x{camera.height}",
        )
    if width == 0 or height == 0:
        raise InvalidMessageError("empty image")
    centre = min(max(round(camera.cy), 0), height - 1)
    first = max(centre - rows // 2, 0)
    band = depth[first : min(first + rows, height)]
    valid = np.isfinite(band) & (band > 0)
    nearest = np.where(valid, band, np.inf).min(axis=0)
    no_return = np.isposinf(band).any(axis=0)
    z = np.where(valid.any(axis=0), nearest, np.where(no_return, np.inf, np.nan))
    u = np.arange(width, dtype=np.float64)
    ranges = z * np.sqrt(1.0 + ((u - camera.cx) / camera.fx) ** 2)
    angles = camera.bearing(u)
    return BeamReading(
        msg.header.frame_id or camera.frame_id,
        stamp_ns(msg.header.stamp),
        angles[::-1].copy(),
        ranges[::-1].copy(),
        range_min,
        range_max,
        float(camera.bearing(width - 0.5)),
        float(camera.bearing(-0.5)),
        optical=True,
    )


def nan_as_no_return(beams: BeamReading) -> BeamReading:
    """``beams`` with every NaN range taken as no return (``+inf``): ``video.nan_is: no_return``."""
    nan = np.isnan(beams.ranges)
    if not nan.any():
        return beams
    return replace(beams, ranges=np.where(nan, np.inf, beams.ranges))


def nan_report(topic: str, beams: int, nan: int, nan_is: str) -> str | None:
    """A line for the closing report when over :data:`NAN_REPORT_SHARE` of the beams are NaN.

    ``beams``, ``nan``: the depth topic's beams and NaN ranges over the run; ``nan_is``:
    the ``video.nan_is`` setting in force. None when NaN were rare.
    """
    if beams == 0 or nan <= NAN_REPORT_SHARE * beams:
        return None
    share = f"{topic}: {100 * nan / beams:.1f} % of the {beams} beams are NaN"
    if nan_is == "no_return":
        return f"{share}, taken as no return (video.nan_is: no_return): free up to range_max"
    return (
        f"{share}, taken as invalid (REP 117): their cells stay unknown; if the driver "
        "writes NaN for no return (Hokuyo drivers do), set video.nan_is: no_return"
    )
