"""evlog's exceptions: one base class, one subclass per layer, each naming what was wrong."""

__all__ = [
    "ConfigError",
    "EvidenceError",
    "EvlogError",
    "InputChoiceError",
    "OutputError",
    "RecordingError",
    "SensorError",
]


class EvlogError(Exception):
    """Base class of every error evlog raises on purpose."""


class EvidenceError(EvlogError, ValueError):
    """Mass grids or filter parameters that break the spec's contract."""


class ConfigError(EvlogError, ValueError):
    """A configuration key with a wrong type or an out-of-range value."""


class RecordingError(EvlogError):
    """A recording that cannot be read: damaged, missing a topic, unknown types."""


class SensorError(EvlogError, ValueError):
    """A measurement that a sensor model cannot turn into a grid."""


class OutputError(EvlogError):
    """An output that cannot be written: unwritable folder, full disk, existing file."""


class InputChoiceError(ConfigError, RecordingError):
    """A recording whose inputs need a setting to choose or correct a topic.

    Several topics can play a role, or an ``inputs.*`` key names a topic that the
    recording lacks or that cannot play it. A usage error (exit 2, as a
    :class:`ConfigError`): the recording is fine, the command needs the setting its
    message names.
    """
