"""The QoS profiles a ROS 2 MCAP records per channel (``offered_qos_profiles``).

rosbag2's MCAP storage and ``ros2 bag play`` read them; see docs/outputs.md.
"""

from __future__ import annotations

from typing import Final

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2.metadata import dump_qos_v9

__all__ = ["QOS_KEY", "latched_qos", "qos_metadata", "volatile_qos"]

QOS_KEY: Final = "offered_qos_profiles"
"""The channel metadata key of the ``ros2`` MCAP profile."""

_FOREVER: Final = QosTime(9223372036, 854775807)
"""rosbag2's infinite duration (``RMW_DURATION_INFINITE``)."""


def _profile(durability: QosDurability, depth: int) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST,
        depth,
        QosReliability.RELIABLE,
        durability,
        _FOREVER,
        _FOREVER,
        QosLiveliness.AUTOMATIC,
        _FOREVER,
        avoid_ros_namespace_conventions=False,
    )


def latched_qos() -> Qos:
    """A latched topic's profile (a map): reliable, transient local, keep last 1.

    A subscriber that joins late still gets the message.
    """
    return _profile(QosDurability.TRANSIENT_LOCAL, 1)


def volatile_qos() -> Qos:
    """A stream's profile: ROS 2's default (reliable, volatile, keep last 10)."""
    return _profile(QosDurability.VOLATILE, 10)


def qos_metadata(*, latched: bool) -> dict[str, str]:
    """A channel's metadata: its offered QoS profile as rosbag2 writes it (YAML)."""
    profile = latched_qos() if latched else volatile_qos()
    return {QOS_KEY: yaml.safe_dump(dump_qos_v9([profile]), sort_keys=False)}
