"""Sound-source localization messages to bearings (in the array's frame) and energies in [0, 1]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from evlog.recording._common import stamp_ns
from evlog.ros.message_types import RosMessage

__all__ = ["SoundReading", "hark_sources", "odas_ssl_sources", "odas_sst_sources"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class SoundReading:
    """The localized sources of one message, in the array's frame."""

    frame_id: str
    stamp_ns: int
    bearings: FloatArray
    """``(k,)`` azimuths in radians."""
    energies: FloatArray
    """``(k,)`` strengths in ``[0, 1]``."""
    dropped: int = 0
    """Sources without a usable direction or energy."""
    zero_length: int = 0
    """Of those, the ones whose direction has zero length (finite otherwise)."""


def _reading(msg: RosMessage, directions: FloatArray, energies: FloatArray) -> SoundReading:
    """From ``(k, 2)`` planar directions and ``(k,)`` raw energies."""
    with np.errstate(over="ignore", invalid="ignore"):
        length = np.hypot(directions[:, 0], directions[:, 1])
    finite = np.isfinite(length) & np.isfinite(energies)
    zero = finite & (length <= 1e-9)
    usable = finite & ~zero
    bearings = np.arctan2(directions[usable, 1], directions[usable, 0])
    return SoundReading(
        msg.header.frame_id,
        stamp_ns(msg.header.stamp),
        bearings,
        np.clip(energies[usable], 0.0, 1.0),
        int((~usable).sum()),
        int(zero.sum()),
    )


def odas_ssl_sources(msg: RosMessage) -> SoundReading:
    """The potentials of an ODAS SSL array."""
    sources = msg.sources
    directions = np.array([(s.x, s.y) for s in sources], dtype=np.float64).reshape(-1, 2)
    energies = np.array(
        [s.e if hasattr(s, "e") else s.E for s in sources], dtype=np.float64
    ).reshape(-1)
    return _reading(msg, directions, energies)


def odas_sst_sources(msg: RosMessage) -> SoundReading:
    """The tracked sources of an ODAS SST array."""
    sources = msg.sources
    directions = np.array([(s.x, s.y) for s in sources], dtype=np.float64).reshape(-1, 2)
    energies = np.array([s.activity for s in sources], dtype=np.float64).reshape(-1)
    return _reading(msg, directions, energies)


def hark_sources(msg: RosMessage, power_full: float) -> SoundReading:
    """The sources of a HARK ``HarkSource`` message.

    Bearing = ``azimuth`` (degrees; older HARK: ``theta``), energy = ``clip(power /
    power_full, 0, 1)``: HARK's power is a MUSIC spectrum value, not a probability, so it is
    scaled by the power that counts as a sure detection (``audio.hark_power_full``).
    """
    azimuths = np.radians(
        np.array(
            [s.azimuth if hasattr(s, "azimuth") else s.theta for s in msg.src], dtype=np.float64
        ).reshape(-1)
    )
    with np.errstate(invalid="ignore"):  # a non-finite azimuth: left out by _reading
        directions = np.stack([np.cos(azimuths), np.sin(azimuths)], axis=1)
    energies = np.array([s.power for s in msg.src], dtype=np.float64).reshape(-1) / power_full
    return _reading(msg, directions, energies)
