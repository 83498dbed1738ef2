"""The sensor models' parameters, spec section 2's defaults: config sections video, audio, map."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from evlog.errors import ConfigError
from evlog.sensors.end_points import DepthModel
from evlog.settings import check_record, setting

__all__ = ["AudioParams", "MapParams", "VideoParams"]


def _mass(key: str, doc: str) -> Mapping[str, object]:
    return setting(key, doc, low=0.0, high=1.0, what="a mass")


def _length(key: str, doc: str) -> Mapping[str, object]:
    return setting(key, doc, low=0.0, low_open=True, what="a finite length", unit="metres")


@dataclass(frozen=True, slots=True)
class VideoParams:
    """The video + depth sensor model ``m_v`` (spec section 2, paper section 3.2)."""

    human: float = field(
        default=0.9,
        metadata=_mass("video.human", "mass on H in a cell holding a detection"),
    )
    """Mass on H in a cell holding a human detection."""
    occupied: float = field(
        default=0.9, metadata=_mass("video.occupied", "mass on {H,O} at a depth hit")
    )
    """Mass on {H,O} in a cell at a depth hit."""
    free: float = field(default=0.9, metadata=_mass("video.free", "mass on F before the hit"))
    """Mass on F in a cell seen free before the hit."""
    max_range: float | None = field(
        default=None,
        metadata=_length("video.max_range", "metres; null: the sensor's range_max"),
    )
    """In metres; None: each scan's own ``range_max``."""
    depth_model: DepthModel = field(
        default="spec",
        metadata=setting(
            "video.depth_model",
            "spec: spec 1.1 (each cell asks its nearest beam); end_points: a cell holding "
            "a return's end point is a hit; end_points_guarded: and no free cell next to one",
        ),
    )
    """Spec 1.1's depth model, or an opt-in variant (:mod:`evlog.sensors.end_points`)."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)


@dataclass(frozen=True, slots=True)
class AudioParams:
    """The audio sensor model ``m_a``: cones of sound-source bearings (spec section 2)."""

    human: float = field(
        default=0.6, metadata=_mass("audio.human", "mass on H inside a sound cone")
    )
    """Mass on H in every cell of a detection's cone."""
    cone: float = field(
        default=20.0,
        metadata=setting(
            "audio.cone",
            "the cone's full width in degrees, (0, 360]",
            low=0.0,
            high=360.0,
            low_open=True,
            unit="degrees",
        ),
    )
    """The cone's full angular width in degrees, in ``(0, 360]``."""
    max_range: float | None = field(
        default=None,
        metadata=_length("audio.max_range", "metres; null: to the grid's edge"),
    )
    """In metres; None: the cone runs to the grid's edge."""
    min_energy: float = field(
        default=0.1,
        metadata=setting(
            "audio.min_energy", "sources weaker than this are ignored", low=0.0, high=1.0
        ),
    )
    """A source counts as a detection when its energy is at least this."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)

    @property
    def half_cone(self) -> float:
        """Half the cone's width, in radians: a cell is inside when within this of θ."""
        return math.radians(self.cone) / 2.0


@dataclass(frozen=True, slots=True)
class MapParams:
    """How the static map bears on the sensor grids (config section ``map``)."""

    walls_exclude_humans: bool = field(
        default=False,
        metadata=setting("map.walls_exclude_humans", "wall cells never hold mass on H"),
    )
    """Wall cells never receive mass on H (see :mod:`evlog.sensors.walls` for
    what they get instead)."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)
