"""The sensor models' parameters: the config sections ``video``, ``audio`` and ``map``.

Spec section 2 fixes the defaults (0.9, 0.9, 0.9 for video and depth, 0.6 for
audio, a 20 degree cone, ``min_energy`` 0.1); the paper gives no numbers. Each
record checks its values when built and raises :class:`~evlog.errors.ConfigError`
naming the dotted config key, the bad value and what is allowed, so that the config
layer can build them straight from YAML.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from evlog.errors import ConfigError

__all__ = ["AudioParams", "MapParams", "VideoParams"]


def _check_real(key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key} must be a number, got {value!r}")
    return float(value)


def _check_mass(key: str, value: object) -> None:
    mass = _check_real(key, value)
    if not 0.0 <= mass <= 1.0:
        raise ConfigError(f"{key} must be a mass in [0, 1], got {value!r}")


def _check_range(key: str, value: object) -> None:
    if value is None:
        return
    length = _check_real(key, value)
    if not (length > 0.0 and math.isfinite(length)):
        raise ConfigError(f"{key} must be a finite length > 0 in metres, or null, got {value!r}")


@dataclass(frozen=True, slots=True)
class VideoParams:
    """The video + depth sensor model ``m_v`` (spec section 2, paper section 3.2)."""

    human: float = 0.9
    """``video.human``: mass on H in a cell holding a human detection."""
    occupied: float = 0.9
    """``video.occupied``: mass on {H,O} in a cell at a depth hit."""
    free: float = 0.9
    """``video.free``: mass on F in a cell seen free before the hit."""
    max_range: float | None = None
    """``video.max_range`` in metres; None: each scan's own ``range_max``."""

    def __post_init__(self) -> None:
        _check_mass("video.human", self.human)
        _check_mass("video.occupied", self.occupied)
        _check_mass("video.free", self.free)
        _check_range("video.max_range", self.max_range)


@dataclass(frozen=True, slots=True)
class AudioParams:
    """The audio sensor model ``m_a``: cones of sound-source bearings (spec section 2)."""

    human: float = 0.6
    """``audio.human``: mass on H in every cell of a detection's cone."""
    cone: float = 20.0
    """``audio.cone``: the cone's full angular width in degrees, in ``(0, 360]``."""
    max_range: float | None = None
    """``audio.max_range`` in metres; None: the cone runs to the grid's edge."""
    min_energy: float = 0.1
    """``audio.min_energy``: a source counts as a detection when its energy is at least this."""

    def __post_init__(self) -> None:
        _check_mass("audio.human", self.human)
        cone = _check_real("audio.cone", self.cone)
        if not 0.0 < cone <= 360.0:
            raise ConfigError(f"audio.cone must be in (0, 360] degrees, got {self.cone!r}")
        _check_range("audio.max_range", self.max_range)
        energy = _check_real("audio.min_energy", self.min_energy)
        if not 0.0 <= energy <= 1.0:
            raise ConfigError(f"audio.min_energy must be in [0, 1], got {self.min_energy!r}")

    @property
    def half_cone(self) -> float:
        """Half the cone's width, in radians: a cell is inside when within this of θ."""
        return math.radians(self.cone) / 2.0


@dataclass(frozen=True, slots=True)
class MapParams:
    """How the static map bears on the sensor grids (config section ``map``)."""

    walls_exclude_humans: bool = False
    """``map.walls_exclude_humans``: wall cells never receive mass on H
    (see :mod:`evlog.sensors.static_map` for what they get instead)."""

    def __post_init__(self) -> None:
        if not isinstance(self.walls_exclude_humans, bool):
            raise ConfigError(
                f"map.walls_exclude_humans must be true or false, got {self.walls_exclude_humans!r}"
            )
