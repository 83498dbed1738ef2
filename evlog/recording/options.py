"""How a recording is read: the settings of roles, synchronization and adapters."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Final, Literal, get_args

from evlog.errors import ConfigError
from evlog.recording.dropouts import InfIs
from evlog.recording.point_cloud import CloudOptions
from evlog.settings import check_record, setting

__all__ = ["NAN_IS", "POSE_JUMP_SLACK_M", "InputTopics", "NanIs", "RecordingOptions"]

NanIs = Literal["invalid", "no_return"]
NAN_IS: Final = get_args(NanIs)
"""What a NaN depth range may be taken for (config ``video.nan_is``)."""

POSE_JUMP_SLACK_M = 0.1
"""A move of up to this many metres between two frames is never a pose jump, however
close their stamps (pose noise over a few milliseconds is no jump)."""


def _frozen(mapping: Mapping[str, str] | None) -> Mapping[str, str] | None:
    return None if mapping is None else MappingProxyType(dict(mapping))


@dataclass(frozen=True, slots=True)
class InputTopics:
    """The topic of each role, as the config's ``inputs`` section picks it.

    None: detected by message type; ``""``: none (for the optional roles ``humans``,
    ``sound`` and ``map``). :meth:`chosen` is what :attr:`RecordingOptions.topics`
    takes.
    """

    depth: str | None = field(
        default=None,
        metadata=setting(
            "inputs.depth", "depth topic (LaserScan, depth Image or PointCloud2); null: by type"
        ),
    )
    camera_info: str | None = field(
        default=None, metadata=setting("inputs.camera_info", "CameraInfo topic of the depth camera")
    )
    humans: str | None = field(
        default=None,
        metadata=setting("inputs.humans", "detections topic; null: by type; '': none"),
    )
    sound: str | None = field(
        default=None,
        metadata=setting("inputs.sound", "sound-localization topic; null: by type; '': none"),
    )
    pose: str | None = field(
        default=None,
        metadata=setting(
            "inputs.pose",
            "pose topic (Odometry, PoseStamped); null: TF or by type, with none the "
            "scans tell fixed from moving; '': a fixed sensor; scan_match: from the scans",
        ),
    )
    map: str | None = field(
        default=None,
        metadata=setting("inputs.map", "OccupancyGrid topic; null: by type; '': none"),
    )

    def __post_init__(self) -> None:
        check_record(self, ConfigError)

    def chosen(self) -> dict[str, str]:
        """Role -> topic for the roles given a topic (``""`` included)."""
        picked = {item.name: getattr(self, item.name) for item in fields(self)}
        return {role: topic for role, topic in picked.items() if topic is not None}


@dataclass(frozen=True, slots=True)
class RecordingOptions:
    """Settings for reading a recording into frames.

    Durations are in seconds. Validation raises :class:`~evlog.errors.ConfigError`
    naming the config key (``inputs.*``, ``sync.*`` or ``audio.hark_power_full``).
    """

    topics: Mapping[str, str] | None = None
    """Role name -> topic, overriding auto-detection: ``depth``, ``humans``, ``sound``,
    ``pose``, ``map``. A role absent here is detected by message type; the topic
    ``""`` disables an optional role (``humans``, ``sound``, ``map``)."""
    sync_tolerance_s: float = field(
        default=0.05,
        metadata=setting(
            "sync.tolerance",
            "seconds: detections and sound join a depth frame",
            low=0.0,
            what="a finite number",
            unit="seconds",
        ),
    )
    """Detections and sound whose stamp is within this of a depth stamp join its frame."""
    reorder_window_s: float = field(
        default=0.5,
        metadata=setting(
            "sync.reorder_window",
            "seconds a header stamp may lag log time",
            low=0.0,
            what="a finite number",
            unit="seconds",
        ),
    )
    """How much later than its topic's usual delay (header stamp to log time, measured
    per topic: :mod:`evlog.recording.clocks`) a message may arrive. Frames are emitted
    once every input topic has passed their stamp by this plus the tolerance, in its
    header time."""
    pose_timeout_s: float = field(
        default=2.0,
        metadata=setting(
            "sync.pose_timeout",
            "seconds a frame waits for a pose sample",
            low=0.0,
            what="a finite number",
            unit="seconds",
        ),
    )
    """How long (in the depth's header time) a frame waits for a pose sample at or
    after its stamp before it is skipped: poses are interpolated, never extrapolated.
    With the reorder window, also how far apart two clocks may be (a stream further
    from the depth's is on another clock)."""
    world_frame: str | None = field(
        default=None,
        metadata=setting("inputs.world_frame", "the grid's frame; null: the map's frame"),
    )
    """The grid's frame, the ``frame_id`` of every output. None: the OccupancyGrid's
    frame, else ``map`` when the TF tree holds it, else the root of the depth sensor's
    TF chain (a fixed sensor: its own frame), below any link on another clock."""
    base_frame: str = field(
        default="base_link",
        metadata=setting("inputs.base_frame", "child frame of PoseStamped poses"),
    )
    """The child frame of ``geometry_msgs/PoseStamped`` poses (they name none)."""
    depth_image_rows: int = field(
        default=5,
        metadata=setting(
            "inputs.depth_image_rows",
            "rows around cy reduced to one beam",
            low=1,
            what="an integer",
        ),
    )
    """A depth image is reduced to one beam per column over this many rows centred on
    the principal point's row ``cy``: the nearest valid reading of the band."""
    hark_power_full: float = field(
        default=30.0,
        metadata=setting(
            "audio.hark_power_full",
            "HARK power that counts as energy 1",
            low=0.0,
            low_open=True,
            what="a finite number",
        ),
    )
    """HARK ``power`` (MUSIC spectrum) that maps to energy 1; energy is
    ``clip(power / hark_power_full, 0, 1)``."""
    detection_classes: tuple[str, ...] = field(
        default=(),
        metadata=setting("inputs.detection_classes", "class_ids counted as humans; []: all"),
    )
    """Detections count as humans when a hypothesis has one of these ``class_id``s;
    empty: every detection is a human (the detector is a people detector)."""
    max_gap_s: float = field(
        default=5.0,
        metadata=setting(
            "sync.max_gap",
            "seconds between frames counted as a time gap",
            low=0.0,
            low_open=True,
            finite=False,
            what="a number",
            note=".inf: no limit",
        ),
    )
    """Two consecutive frames further apart than this are counted as a time gap
    (``inf``: never)."""
    max_speed_mps: float = field(
        default=5.0,
        metadata=setting(
            "sync.max_speed",
            "m/s of the depth sensor counted as a pose jump",
            low=0.0,
            low_open=True,
            finite=False,
            what="a number",
            note=".inf: no limit",
        ),
    )
    """The depth sensor moving faster than this between two consecutive frames (and
    by more than :data:`POSE_JUMP_SLACK_M`) is counted as a pose jump (``inf``: never)."""
    cloud: CloudOptions = field(default_factory=CloudOptions)
    """How a ``sensor_msgs/PointCloud2`` depth input becomes a virtual scan
    (``inputs.cloud.*``, declared and checked by :class:`CloudOptions` itself)."""
    nan_is: NanIs = field(
        default="invalid",
        metadata=setting("video.nan_is", "a NaN range: invalid (REP 117) or no_return"),
    )
    """Config ``video.nan_is``: a NaN range is ``invalid`` (REP 117: its cells stay
    vacuous) or ``no_return`` (as ``+inf``: free up to the range, for drivers such as
    Hokuyo's that write NaN when nothing echoes). Ranges below ``range_min`` (error
    codes) stay invalid either way."""

    inf_is: InfIs = field(
        default="auto",
        metadata=setting(
            "video.inf_is", "a +inf range: auto (dropout or open space), no_return or invalid"
        ),
    )
    """Config ``video.inf_is``: a reading ``+inf`` or beyond ``range_max`` is, with
    ``auto``, a dropout (unknown) when returns surround it within a few degrees or,
    from a fixed sensor, when its bearing usually returns, else open space
    (:class:`~evlog.recording.dropouts.DropoutRule`); ``no_return``: always open
    space (REP 117, free up to the range); ``invalid``: always unknown."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "topics", _frozen(self.topics))
        check_record(self, ConfigError)

    def topic_for(self, role: str) -> str | None:
        """The topic the options give ``role``, or None when it is to be detected."""
        return None if self.topics is None else self.topics.get(role)
