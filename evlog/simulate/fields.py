"""Reading a YAML mapping key by key, with errors that name the key and the value."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

from evlog.errors import ConfigError
from evlog.settings import Bounds, ValueType, problem, shown

__all__ = ["REQUIRED", "Fields"]

_NUMBER: Final = ValueType("number")
_INTEGER: Final = ValueType("integer")


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Final = _Required()
"""The default of a key that must be present."""


def _require(found: str | None) -> None:
    if found is not None:
        raise ConfigError(found)


class Fields:
    """One mapping of the document, read key by key.

    Each getter checks the type and range of one key, as the configuration's are
    (:func:`evlog.settings.problem`), and raises :class:`~evlog.errors.ConfigError` naming
    the full key, showing the bad value with ``!r`` and saying what is allowed;
    :meth:`finish` rejects the keys nobody asked for, so a typo never passes silently.
    """

    def __init__(self, data: object, path: str) -> None:
        if not isinstance(data, dict):
            raise ConfigError(f"{path or 'the scenario'} must be a mapping, got {data!r}")
        self._data: dict[object, object] = data
        self._path = path
        self._seen: set[str] = set()

    def key(self, name: str) -> str:
        """The dotted name of ``name`` in this mapping."""
        return f"{self._path}.{name}" if self._path else name

    def has(self, name: str) -> bool:
        """Whether the mapping holds ``name`` (with any value but null)."""
        return self._data.get(name) is not None

    def raw(self, name: str, default: object = REQUIRED) -> object:
        """The value of ``name`` as parsed, or ``default`` when absent or null."""
        self._seen.add(name)
        value = self._data.get(name)
        if value is None:
            if default is REQUIRED:
                raise ConfigError(f"{self.key(name)} is required")
            return default
        return value

    def number(
        self,
        name: str,
        default: float | _Required = REQUIRED,
        *,
        low: float | None = None,
        high: float | None = None,
        open_low: bool = False,
    ) -> float:
        """A finite number within ``[low, high]`` (``(low, high]`` with ``open_low``)."""
        value = self.raw(name, default)
        return self.check_number(self.key(name), value, low=low, high=high, open_low=open_low)

    @staticmethod
    def check_number(
        key: str,
        value: object,
        *,
        low: float | None = None,
        high: float | None = None,
        open_low: bool = False,
    ) -> float:
        """``value`` as a finite float within the bounds, or a ConfigError naming ``key``."""
        _require(problem(key, value, _NUMBER, Bounds(low, high, low_open=open_low)))
        return float(value)  # type: ignore[arg-type]  # checked to be a number

    def integer(
        self,
        name: str,
        default: int | _Required = REQUIRED,
        *,
        low: int | None = None,
        high: int | None = None,
    ) -> int:
        """An integer within ``[low, high]``."""
        value = self.raw(name, default)
        _require(problem(self.key(name), value, _INTEGER, Bounds(low, high)))
        assert isinstance(value, int)
        return value

    def text(
        self,
        name: str,
        default: str | _Required = REQUIRED,
        *,
        choices: Sequence[str] | None = None,
    ) -> str:
        """A non-empty string, one of ``choices`` when given."""
        value = self.raw(name, default)
        if choices is not None:
            _require(problem(self.key(name), value, ValueType("choice", choices=tuple(choices))))
        if not isinstance(value, str) or not value:
            raise ConfigError(f"{self.key(name)} must be a non-empty string, got {value!r}")
        return value

    def numbers(self, name: str, count: int, default: object = REQUIRED) -> tuple[float, ...]:
        """A list of exactly ``count`` finite numbers."""
        value = self.raw(name, default)
        return self.check_numbers(self.key(name), value, count)

    @staticmethod
    def check_numbers(key: str, value: object, count: int) -> tuple[float, ...]:
        """``value`` as ``count`` finite floats, or a ConfigError naming ``key``."""
        numbers = ValueType("tuple", item=_NUMBER, length=count)
        _require(problem(key, value, numbers))
        typed = numbers.typed(value)
        assert isinstance(typed, tuple), "numbers.typed makes a tuple of a list"
        return typed

    def section(self, name: str, *, required: bool = False) -> Fields:
        """The nested mapping ``name`` (an empty one when absent and not required)."""
        value = self.raw(name, REQUIRED if required else {})
        return Fields(value, self.key(name))

    def sections(self, name: str, *, required: bool = False) -> list[Fields]:
        """The list of mappings ``name`` (empty when absent and not required)."""
        value = self.raw(name, REQUIRED if required else [])
        if not isinstance(value, list):
            raise ConfigError(f"{self.key(name)} must be a list, got {value!r}")
        return [Fields(item, f"{self.key(name)}[{index}]") for index, item in enumerate(value)]

    def finish(self) -> None:
        """Raise if the mapping holds a key that no getter asked for."""
        unknown = [key for key in self._data if key not in self._seen]
        if unknown:
            first = unknown[0]
            plain = isinstance(first, str) and first.isprintable() and first.split() == [first]
            name = first if plain else shown(first)  # '', ' a', 'a\nb': shown as Python would
            allowed = ", ".join(sorted(self._seen)) or "none"
            raise ConfigError(f"{self.key(str(name))} is not a known key (allowed here: {allowed})")
