"""``sensor_msgs/PointCloud2`` to planar beams: a height band projected to a virtual scan.

The rules: :func:`point_cloud_beams`; docs/recordings.md#what-evlog-reads.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import numpy as np
from numpy.typing import NDArray

from evlog.errors import ConfigError
from evlog.recording._common import InvalidMessageError, stamp_ns
from evlog.recording.depth import BeamReading
from evlog.recording.transforms import Transform
from evlog.ros.message_types import RosMessage
from evlog.settings import check_record, setting

__all__ = [
    "FULL_TURN_GAP_DEG",
    "PLANAR_SPREAD_M",
    "CloudBins",
    "CloudOptions",
    "CloudPlacement",
    "CloudPoints",
    "CloudTally",
    "cloud_points",
    "cloud_report",
    "cloud_scan",
    "clouds_record",
    "is_optical_frame",
    "log_clouds",
    "point_cloud_beams",
    "project",
]

FloatArray = NDArray[np.float64]

_log = logging.getLogger(__name__)

FULL_TURN_GAP_DEG = 30.0
"""A gap wider than this between the bearings of a cloud's points ends its span."""

PLANAR_SPREAD_M = 0.05
"""A cloud whose finite points' heights all lie within this many metres is planar."""

_FLOAT_TYPES = {7: ("f4", 4), 8: ("f8", 8)}
"""``sensor_msgs/PointField`` datatypes evlog reads for x, y, z: FLOAT32, FLOAT64."""


@dataclass(frozen=True, slots=True)
class CloudOptions:
    """How a point cloud becomes a virtual scan (config ``inputs.cloud.*``).

    Each field declares its setting (:func:`evlog.settings.setting`); the rules
    across fields (the band and the ranges in order) are checked here.
    """

    min_height: float = field(
        default=0.1,
        metadata=setting(
            "inputs.cloud.min_height",
            "m, lowest cloud point kept (sensor frame)",
            what="finite metres",
        ),
    )
    """Lowest kept point, metres along the sensor frame's up axis."""
    max_height: float = field(
        default=1.8,
        metadata=setting(
            "inputs.cloud.max_height",
            "m, highest cloud point kept (sensor frame)",
            what="finite metres",
        ),
    )
    """Highest kept point, metres along the sensor frame's up axis."""
    angle_increment_deg: float = field(
        default=0.25,
        metadata=setting(
            "inputs.cloud.angle_increment",
            "degrees per virtual beam, (0, 10]",
            low=0.0,
            high=10.0,
            low_open=True,
            unit="degrees",
        ),
    )
    """Width of a virtual beam's bin, degrees (rounded so that bins divide a turn)."""
    range_min: float = field(
        default=0.1,
        metadata=setting(
            "inputs.cloud.range_min",
            "m, nearer cloud points are dropped",
            low=0.0,
            what="a finite number",
            unit="metres",
        ),
    )
    """Points nearer than this (metres, in the plane) are dropped: the robot itself."""
    range_max: float = field(
        default=30.0,
        metadata=setting(
            "inputs.cloud.range_max",
            "m, farther points dropped; empty bin: free",
            what="finite metres",
        ),
    )
    """Points farther than this are dropped; a bin with no point is free up to it."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)
        if not self.min_height < self.max_height:
            raise ConfigError(
                f"inputs.cloud.max_height must be above inputs.cloud.min_height "
                f"({self.min_height!r}), got {self.max_height!r}"
            )
        if not self.range_max > self.range_min:
            raise ConfigError(
                "inputs.cloud.range_max must be finite metres above inputs.cloud.range_min "
                f"({self.range_min!r}), got {self.range_max!r}"
            )

    @property
    def bins(self) -> int:
        """Bins in a full turn."""
        return max(round(360.0 / self.angle_increment_deg), 1)


@dataclass(frozen=True, slots=True)
class CloudPoints:
    """The planar view of a cloud's points: heights and planar coordinates."""

    forward: FloatArray
    """``(n,)`` along the sensor's forward axis (NaN where a coordinate is NaN)."""
    left: FloatArray
    """``(n,)`` along the sensor's left axis."""
    up: FloatArray
    """``(n,)`` along the sensor's up axis: the height in the sensor's frame."""


@dataclass(frozen=True, slots=True)
class CloudPlacement:
    """Where a cloud's points are projected from: a level frame at the sensor.

    ``transform`` takes points of the cloud's frame into the level frame (the base
    frame's axes: ``z`` up, heights from the ground); ``origin`` is the sensor's
    ``(x, y)`` in it, where the virtual beams start.
    """

    frame: str
    """The level frame's name (the robot's base frame, or the world frame)."""
    transform: Transform
    origin: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, slots=True)
class CloudBins:
    """What one cloud's bins held, for the report."""

    bins: int
    """Bins of the virtual scan's span."""
    empty: int
    """Bins with no point in the band (no return): none at all, or only outside it."""
    out_of_band: int
    """Of those, bins whose points in range all lie above or below the band (no
    return clear only to the nearest of them)."""
    planar: bool
    """The cloud was planar: read as a scan, whatever the band."""


EMPTY_REPORT_SHARE = 0.5
"""Share of a cloud topic's bins empty beyond which the report warns."""


@dataclass(slots=True)
class CloudTally:
    """A cloud topic's bins over a run (:class:`CloudBins` summed)."""

    clouds: int = 0
    planar: int = 0
    bins: int = 0
    empty: int = 0
    out_of_band: int = 0
    level: str = ""
    """The level frame the clouds were projected in ("": their own, no TF)."""

    def __iadd__(self, more: CloudBins) -> CloudTally:
        self.clouds += 1
        self.planar += int(more.planar)
        self.bins += more.bins
        self.empty += more.empty
        self.out_of_band += more.out_of_band
        return self


def clouds_record(tallies: Mapping[str, CloudTally]) -> dict[str, str]:
    """The run's ``evlog.readings`` metadata for clouds: ``clouds`` as JSON, per topic."""
    clouds = {topic: asdict(tally) for topic, tally in sorted(tallies.items())}
    return {"clouds": json.dumps(clouds)} if clouds else {}


def cloud_report(topic: str, tally: CloudTally) -> list[str]:
    """Lines for the closing report on a cloud topic's bins (none when unremarkable)."""
    lines = []
    if tally.planar:
        lines.append(
            f"{topic}: {tally.planar} of {tally.clouds} clouds planar (heights within "
            f"{100 * PLANAR_SPREAD_M:g} cm), read as scans whatever inputs.cloud.min_height "
            "and inputs.cloud.max_height"
        )
    out_of_band = 100 * tally.out_of_band / tally.bins if tally.bins else 0.0
    how = "free up to the nearest of them, unknown beyond (not up to inputs.cloud.range_max)"
    if tally.bins and tally.empty > EMPTY_REPORT_SHARE * tally.bins:
        share = (
            f"{topic}: {100 * tally.empty / tally.bins:.1f} % of the clouds' bins hold no "
            "point in the band"
        )
        if tally.planar == tally.clouds:
            lines.append(
                f"{share}: no return, free up to inputs.cloud.range_max (a cloud carries "
                "no range limit: set it to the sensor's reach)"
            )
        else:
            lines.append(
                f"{share}; {out_of_band:.1f} % hold points only above or below it, {how}: "
                "if obstacles lie outside the band, set "
                "inputs.cloud.min_height and inputs.cloud.max_height (metres above the "
                "ground where TF gives the sensor's height, else in the cloud's frame)"
            )
    elif tally.bins and tally.out_of_band > NOTE_SHARE * tally.bins:
        lines.append(
            f"{topic}: {out_of_band:.1f} % of the clouds' bins hold points only above or "
            f"below the band: {how}; if obstacles are there, widen the band"
        )
    return lines


def log_clouds(tallies: Mapping[str, CloudTally]) -> None:
    """A debug line per cloud topic: its clouds, level frame and bins."""
    for topic, t in sorted(tallies.items()):
        _log.debug(
            "%s: %d clouds (%d planar) projected in %s: %d bins, %d with no point in the "
            "band, %d of them with points only outside it (free up to the nearest, unknown "
            "beyond)",
            topic, t.clouds, t.planar, repr(t.level) if t.level else "their own frame",
            t.bins, t.empty, t.out_of_band,
        )  # fmt: skip


NOTE_SHARE = 0.05
"""Share of a cloud topic's bins out of the band beyond which the report says so."""


def is_optical_frame(frame_id: str) -> bool:
    """Whether ``frame_id`` names a camera optical frame (REP 103's ``_optical`` suffix)."""
    name = frame_id.rstrip("/")
    return name.endswith(("optical_frame", "_optical"))


def _field_view(
    msg: RosMessage, name: str, rows: int, cols: int, data: NDArray[np.uint8]
) -> FloatArray:
    """Field ``name`` of every point as ``(rows * cols,)`` float64, from a strided view."""
    found = [f for f in msg.fields if str(f.name) == name]
    if not found:
        present = ", ".join(repr(str(f.name)) for f in msg.fields) or "none"
        raise InvalidMessageError("missing x/y/z field", f"no {name!r} among {present}")
    field = found[0]
    kind = _FLOAT_TYPES.get(int(field.datatype))
    if kind is None:
        raise InvalidMessageError(
            "x/y/z not FLOAT32 or FLOAT64", f"field {name!r} has datatype {int(field.datatype)}"
        )
    code, size = kind
    offset, step = int(field.offset), int(msg.point_step)
    if offset + size > step:
        raise InvalidMessageError(
            "field beyond point_step", f"{name!r} at offset {offset} of a {step}-byte point"
        )
    order = ">" if int(msg.is_bigendian) else "<"
    view = np.ndarray(
        (rows, cols),
        dtype=np.dtype(order + code),
        buffer=data,
        offset=offset,
        strides=(int(msg.row_step) if rows > 1 else step * cols, step),
    )
    with np.errstate(invalid="ignore"):  # a signalling NaN stays a NaN
        return view.astype(np.float64).ravel()


def cloud_points(msg: RosMessage, placement: CloudPlacement | None = None) -> CloudPoints:
    """The points of a ``sensor_msgs/PointCloud2`` in the planar axes of its frame.

    ``placement``: in the level frame it gives instead, from its origin.

    Raises:
        InvalidMessageError: a zero ``point_step``; a ``row_step`` shorter than a row;
            data shorter than ``width x height x point_step``; no point; a missing
            ``x``, ``y`` or ``z`` field, one that is not FLOAT32 / FLOAT64, or one
            beyond the point.

    """
    rows, cols = int(msg.height), int(msg.width)
    step, row_step = int(msg.point_step), int(msg.row_step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step <= 0:
        raise InvalidMessageError("zero point_step", f"point_step {step}")
    if rows * cols == 0:
        raise InvalidMessageError("empty cloud", f"{cols} x {rows} points")
    if rows > 1 and row_step < cols * step:
        raise InvalidMessageError(
            "row_step shorter than a row", f"row_step {row_step} < {cols} x {step}"
        )
    needed = max(rows * cols * step, (rows - 1) * row_step + cols * step)
    if data.size < needed:
        raise InvalidMessageError(
            "data shorter than width x height x point_step",
            f"{data.size} bytes for {cols} x {rows} points of {step} bytes",
        )
    x, y, z = (_field_view(msg, name, rows, cols, data) for name in ("x", "y", "z"))
    if placement is not None:
        level = placement.transform.apply(np.stack([x, y, z], axis=1))
        ox, oy = placement.origin
        return CloudPoints(forward=level[:, 0] - ox, left=level[:, 1] - oy, up=level[:, 2])
    if is_optical_frame(str(msg.header.frame_id)):
        return CloudPoints(forward=z, left=-x, up=-y)
    return CloudPoints(forward=x, left=y, up=z)


def _span(occupied: NDArray[np.bool_], gap_bins: int) -> tuple[int, int]:
    """``(first bin, number of bins)`` of the smallest arc holding the occupied bins.

    The whole turn ``(0, bins)`` when no run of empty bins (around the circle) is
    longer than ``gap_bins``.
    """
    bins = occupied.size
    full = np.flatnonzero(occupied)
    if full.size == 0:
        return 0, bins
    # empty runs between consecutive occupied bins, the last one wrapping around
    gaps = np.diff(np.append(full, full[0] + bins)) - 1
    widest = int(np.argmax(gaps))
    if gaps[widest] <= gap_bins:
        return 0, bins
    first = int(full[(widest + 1) % full.size])
    return first, bins - int(gaps[widest])


def project(
    points: CloudPoints, options: CloudOptions
) -> tuple[FloatArray, FloatArray, float, float]:
    """The virtual scan of ``points``: ``(angles, ranges, angle_min, angle_max)``.

    ``angles`` are the bins' centres, strictly increasing (they may pass ``pi`` for a
    span across the back); ``ranges`` the nearest kept point per bin, ``+inf`` where
    a bin holds none;
    ``angle_min`` / ``angle_max`` the span's outer bin edges.

    Raises:
        InvalidMessageError: the cloud has no point with finite coordinates.

    """
    angles, ranges, _, low, high, _ = _virtual_scan(points, options)
    return angles, ranges, low, high


def _scan_bins(bearings: FloatArray, bins: int) -> int:
    """Bins in a turn for a planar cloud, at most ``bins``.

    As wide as the median gap between its points' bearings: a projected scan's beams.
    """
    if bearings.size < 2:
        return bins
    gaps = np.diff(np.unique(bearings))
    gap = float(np.median(gaps[gaps > 1e-6])) if (gaps > 1e-6).any() else 0.0
    return max(1, min(bins, round(math.tau / gap))) if gap > 0.0 else bins


def _virtual_scan(
    points: CloudPoints, options: CloudOptions
) -> tuple[FloatArray, FloatArray, FloatArray, float, float, CloudBins]:
    """:func:`project`'s scan, how far each bin is clear, and what the bins held.

    ``(angles, ranges, clear_to, angle_min, angle_max, bins)``; ``clear_to`` is
    ``+inf`` but where a bin's points all lie outside the band: the nearest of them.
    """
    bins = options.bins
    increment = math.tau / bins
    forward, left, up = points.forward, points.left, points.up
    # ranges compared squared (a pass less); a square beyond float64 (1e154 m) counts
    # as a non-finite point, like NaN and inf, which propagate
    with np.errstate(over="ignore", invalid="ignore"):
        squared = forward * forward + left * left
        finite = np.isfinite(squared + up)
    with np.errstate(invalid="ignore"):  # arctan2(inf, inf): a non-finite point, masked
        bearings = np.arctan2(left, forward)
        in_range = finite & (squared >= options.range_min**2) & (squared <= options.range_max**2)
        heights = up[finite]
        planar = heights.size > 0 and float(np.ptp(heights)) <= PLANAR_SPREAD_M
        keep = (
            in_range
            if planar
            else (in_range & (up >= options.min_height) & (up <= options.max_height))
        )
        if planar:  # the scan it came from: bins as wide as its beams are apart
            bins = _scan_bins(bearings[keep], bins)
            increment = math.tau / bins
        # NaN bearings cast to garbage indices: they are masked out just below
        index = ((bearings + math.pi) * (1.0 / increment)).astype(np.intp)
    if not finite.any():
        raise InvalidMessageError("no finite point in the cloud")
    np.clip(index, 0, bins - 1, out=index)  # bearing pi exactly falls in the last bin
    # the extra bin ``bins`` takes the points left out (NaN, out of the band), dropped
    occupied = np.bincount(np.where(finite, index, bins), minlength=bins + 1)[:bins] > 0
    nearest = np.full(bins + 1, np.inf)
    with np.errstate(invalid="ignore"):  # NaN points meet in the dropped bin
        np.minimum.at(nearest, np.where(keep, index, bins), squared)
    # bins holding points in range, none of them in the band: the nearest such point
    # proves the line of sight clear to it, and says nothing past it
    outside = np.full(bins + 1, np.inf)
    with np.errstate(invalid="ignore"):
        np.minimum.at(outside, np.where(in_range & ~keep, index, bins), squared)
    first, count = _span(occupied, math.floor(math.radians(FULL_TURN_GAP_DEG) / increment))
    taken = (first + np.arange(count)) % bins
    start = -math.pi + first * increment
    angles = start + (np.arange(count, dtype=np.float64) + 0.5) * increment
    ranges = np.sqrt(nearest[taken])
    no_return = np.isinf(ranges)
    out_of_band = no_return & np.isfinite(outside[taken])
    # no return, clear only to the nearest point outside the band; +inf: to range_max
    clear_to = np.where(out_of_band, np.sqrt(outside[taken]), np.inf)
    counted = CloudBins(count, int(no_return.sum()), int(out_of_band.sum()), planar=bool(planar))
    return angles, ranges, clear_to, start, start + count * increment, counted


def cloud_scan(
    msg: RosMessage, options: CloudOptions, placement: CloudPlacement | None = None
) -> tuple[BeamReading, CloudBins]:
    """The virtual scan of a ``sensor_msgs/PointCloud2`` and what its bins held.

    ``placement``: the level frame TF gives (heights from the ground); None: the
    cloud's own frame (a fixed sensor, no TF).

    Raises:
        InvalidMessageError: the cloud cannot be read (:func:`cloud_points`) or holds
            no finite point.

    """
    points = cloud_points(msg, placement)
    angles, ranges, clear_to, low, high, counted = _virtual_scan(points, options)
    frame = str(msg.header.frame_id) if placement is None else placement.frame
    beams = BeamReading(
        frame,
        stamp_ns(msg.header.stamp),
        angles,
        ranges,
        options.range_min,
        options.range_max,
        low,
        high,
        optical=placement is None and is_optical_frame(frame),
        clear_to=clear_to if counted.out_of_band else None,
    )
    return beams, counted


def point_cloud_beams(msg: RosMessage, options: CloudOptions) -> BeamReading:
    """The virtual scan of a ``sensor_msgs/PointCloud2`` in its own frame.

    What ``pointcloud_to_laserscan`` does, over numpy views of the raw buffer (never a
    Python loop per point):

    - fields: ``x``, ``y`` and ``z`` are read where the cloud's ``fields`` say (any
      ``point_step``, ``row_step``, offset, ``is_bigendian``; ``FLOAT32`` or ``FLOAT64``)
      through one strided view per field, so padding and other fields cost nothing;
    - frame: in a body frame (REP 103: ``x`` forward, ``y`` left, ``z`` up) the height
      of a point is its ``z`` and its planar position ``(x, y)``; in a camera optical
      frame (a frame id ending in ``optical_frame`` or ``_optical``: ``z`` forward, ``x``
      right, ``y`` down) the height is ``-y`` and the planar position ``(z, -x)``, and
      the beams are placed with the optical frame's forward axis;
    - placement: where TF places the cloud's frame, its points are first expressed in a
      level frame (:class:`CloudPlacement`: the robot's base frame's axes, at the
      sensor's position; at the base's own origin for a cloud already in the world
      frame), so that heights are measured from the ground and bearings from the robot's
      heading whatever the sensor's tilt;
    - band: points whose height lies in ``[min_height, max_height]`` and whose planar
      range lies in ``[range_min, range_max]`` are kept; points with a NaN coordinate are
      skipped; a nearly planar cloud (every height within :data:`PLANAR_SPREAD_M`: a
      projected laser scan) keeps every point in range, whatever the band;
    - bins: the plane is cut in bins of ``angle_increment`` (rounded to divide a turn),
      each bin's range is the nearest kept point in it; a bin with no point at all is
      ``+inf``: no return (free up to ``range_max`` for the inverse sensor model, REP
      117); a bin whose points in range all lie outside the band is no return clear only
      to the nearest of them (``clear_to``: free up to it, unknown beyond), and counted;
    - span: a full turn, unless the bearings of the cloud's finite points (in the band
      or not) leave a gap wider than :data:`FULL_TURN_GAP_DEG` (a camera, a lidar with a
      limited field of view); the scan then covers the smallest arc holding them all,
      so that what the sensor does not look at stays unknown instead of free.

    The result is the :class:`~evlog.recording.depth.BeamReading` a LaserScan gives, so
    the same inverse sensor model applies. See docs/recordings.md, "Point clouds".

    Raises:
        InvalidMessageError: the cloud cannot be read (:func:`cloud_points`) or holds
            no finite point.

    """
    return cloud_scan(msg, options)[0]
