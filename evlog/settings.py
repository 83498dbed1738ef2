"""Settings declared once, on the record fields that use them; pure, no I/O.

How to declare one: docs/architecture.md#where-a-setting-lives-and-how-to-add-one.
"""

from __future__ import annotations

import dataclasses
import math
import reprlib
import types
import typing
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Final, Literal

from evlog.errors import EvlogError

__all__ = [
    "Bounds",
    "Setting",
    "ValueType",
    "check_record",
    "collect",
    "describe_choices",
    "problem",
    "setting",
    "settings_of",
    "shown",
    "too_many",
]

_METADATA: Final = "evlog.setting"
"""The key of a field's metadata that holds its :class:`_Declared`."""

Kind = Literal["number", "integer", "boolean", "string", "choice", "list", "tuple"]

_SINGULAR: Final[dict[str, str]] = {
    "number": "a number",
    "integer": "an integer",
    "boolean": "true or false",
    "string": "a string",
}
_PLURAL: Final[dict[str, str]] = {
    "number": "numbers",
    "integer": "integers",
    "boolean": "booleans",
    "string": "strings",
}

_SCALARS: Final[dict[str, Callable[[object], bool]]] = {
    "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "boolean": lambda v: isinstance(v, bool),
    "string": lambda v: isinstance(v, str),
}

_REPR: Final = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 4, 12, 12, 8
_REPR.maxstring, _REPR.maxother = 80, 80


def shown(value: object) -> str:
    """``repr(value)``, shortened for long strings and big or deep lists."""
    return _REPR.repr(value)


def _text(number: float) -> str:
    """A bound as people write it: ``1024``, ``0.5``, ``1e+06``."""
    return str(number) if isinstance(number, int) else f"{number:g}"


@dataclass(frozen=True, slots=True)
class Bounds:
    """The numbers a setting allows: an interval, finiteness, and how to say it.

    NaN is never allowed; infinities only with ``finite=False``. The message of a
    value outside reads ``KEY must be <what> <interval> <unit> (<note>), got V``,
    for example ``audio.cone must be in (0, 360] degrees, got 400``.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    """Whether ``low`` itself is refused (``> low`` rather than ``>= low``)."""
    high_open: bool = False
    finite: bool = True
    """Whether ``inf`` and ``-inf`` are refused (where infinity means nothing)."""
    what: str = ""
    """What the value is, said before the interval: ``a mass``, ``an integer``."""
    unit: str = ""
    note: str = ""
    """Said after the rest, in parentheses: ``.inf: no limit``."""

    def contains(self, number: float) -> bool:
        """Whether ``number`` is allowed (an int of any size, or a float)."""
        if isinstance(number, float) and (
            math.isnan(number) or (self.finite and math.isinf(number))
        ):
            return False
        if self.low is not None and (number <= self.low if self.low_open else number < self.low):
            return False
        return self.high is None or (number < self.high if self.high_open else number <= self.high)

    def interval(self) -> str:
        """``in [0, 1]``, ``> 0``, ``<= 10`` or ``""``."""
        low, high = self.low, self.high
        if low is not None and high is not None:
            left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
            return f"in {left}{_text(low)}, {_text(high)}{right}"
        if low is not None:
            return f"{'>' if self.low_open else '>='} {_text(low)}"
        if high is not None:
            return f"{'<' if self.high_open else '<='} {_text(high)}"
        return ""

    def describe(self) -> str:
        """What the value must be: ``a mass in [0, 1]``, ``> 0 metres``."""
        text = " ".join(part for part in (self.what, self.interval(), self.unit) if part)
        text = text or ("a finite number" if self.finite else "a number")
        return f"{text} ({self.note})" if self.note else text


_ANY_NUMBER: Final = Bounds()
"""The bounds of a number setting that declares none: finite."""


@dataclass(frozen=True, slots=True)
class ValueType:
    """The type of a setting's value, as YAML gives it (lists, not tuples)."""

    kind: Kind
    nullable: bool = False
    choices: tuple[str, ...] = ()
    """The names a ``choice`` allows, or an ``integer`` allows besides integers
    (``int | Literal["auto"]``)."""
    item: ValueType | None = None
    """The type of the items of a ``list`` or ``tuple``."""
    length: int = 0
    """How many items a ``tuple`` has."""

    @classmethod
    def of(cls, annotation: object) -> ValueType:
        """The value type of a (resolved) annotation; TypeError if evlog has none."""
        args = typing.get_args(annotation)
        origin = typing.get_origin(annotation)
        if origin in (typing.Union, types.UnionType) and type(None) in args:
            rest = [arg for arg in args if arg is not type(None)]
            if len(rest) == 1:
                return dataclasses.replace(cls.of(rest[0]), nullable=True)
        if origin in (typing.Union, types.UnionType) and len(args) == 2 and args[0] is int:
            names = typing.get_args(args[1])
            if typing.get_origin(args[1]) is Literal and all(isinstance(n, str) for n in names):
                return cls("integer", choices=names)  # int | Literal["auto"]: a number or a name
        if origin is Literal and args and all(isinstance(arg, str) for arg in args):
            return cls("choice", choices=args)
        if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
            return cls("list", item=cls.of(args[0]))
        if origin is tuple and args and all(arg == args[0] for arg in args):
            return cls("tuple", item=cls.of(args[0]), length=len(args))
        simple: dict[object, Kind] = {
            float: "number",
            int: "integer",
            bool: "boolean",
            str: "string",
        }
        if annotation in simple:
            return cls(simple[annotation])
        raise TypeError(
            f"a setting's type must be float, int, bool, str, a Literal of names, "
            f"tuple[T, ...] or tuple[T, T] (and | None), got {annotation!r}"
        )

    def _items(self) -> ValueType:
        assert self.item is not None, "lists and tuples have an item type"
        return self.item

    def plural(self) -> str:
        """What several values of this type are called: ``numbers``."""
        if self.kind in _PLURAL:
            return _PLURAL[self.kind]
        if self.kind == "choice":
            return f"names ({describe_choices(self.choices)})"
        if self.kind == "tuple":
            return f"{self._pair()} of {self._items().plural()}"
        return f"lists of {self._items().plural()}"

    def _pair(self) -> str:
        return "pairs [a, b]" if self.length == 2 else f"lists of {self.length}"

    def describe(self) -> str:
        """What a value must be: ``a pair [a, b] of numbers or null``."""
        if self.kind in _SINGULAR:
            text = _SINGULAR[self.kind]
            if self.choices:  # an integer or a name
                text = f"{text} or {describe_choices(self.choices)}"
        elif self.kind == "choice":
            text = describe_choices(self.choices)
        elif self.kind == "tuple" and self.length == 2:
            text = f"a pair [a, b] of {self._items().plural()}"
        elif self.kind == "tuple":
            item = self._items()
            one = _PLURAL[item.kind][:-1] if item.kind in _PLURAL else "item"  # number
            text = f"a list of {self.length} {item.plural() if self.length != 1 else one}"
        else:
            text = f"a list of {self._items().plural()}"
        return f"{text} or null" if self.nullable else text

    def accepts(self, value: object) -> bool:
        """Whether ``value`` (as parsed from YAML, or as a record holds it) has this type."""
        if value is None:
            return self.nullable
        if self.kind in _SCALARS:
            return _SCALARS[self.kind](value) or (isinstance(value, str) and value in self.choices)
        if self.kind == "choice":
            return isinstance(value, str) and value in self.choices
        if not isinstance(value, list | tuple):
            return False
        if self.kind == "tuple" and len(value) != self.length:
            return False
        return all(self._items().accepts(item) for item in value)

    def typed(self, value: object) -> object:
        """``value`` (one :meth:`accepts`) as a record holds it: tuples, floats."""
        if value is None:
            return None
        if self.kind == "number":
            assert isinstance(value, int | float), f"a number, not {value!r}"
            return float(value)
        if self.kind in ("list", "tuple"):
            assert isinstance(value, list | tuple), f"a list, not {value!r}"
            return tuple(self._items().typed(item) for item in value)
        return value

    def plain(self, value: object) -> object:
        """``value`` (one :meth:`accepts`) as plain YAML data: lists for tuples."""
        if self.kind in ("list", "tuple") and isinstance(value, list | tuple):
            return [self._items().plain(item) for item in value]
        return value


def too_many(key: str, most: int, count: int | None = None) -> str:
    """The problem of a list setting over its ``most`` items (``count``: how many, if known)."""
    if count is None:
        return f"{key} holds more than the {most:,} items it may hold"
    return f"{key} holds {count:,} items, more than the {most:,} it may hold"


def describe_choices(choices: Iterable[str]) -> str:
    """``'a'``, ``'a' or 'b'``, ``one of 'a', 'b', 'c'``."""
    quoted = [repr(choice) for choice in choices]
    if len(quoted) <= 2:
        return " or ".join(quoted)
    return f"one of {', '.join(quoted)}"


def _range_problem(
    key: str, value: object, value_type: ValueType, bounds: Bounds | None
) -> str | None:
    """What is wrong with the range of ``value``, of ``value_type`` (it accepts it)."""
    # a name (of a choice, or one an integer setting allows besides numbers) has no range
    if value is None or isinstance(value, str) or value_type.kind in ("boolean", "choice"):
        return None
    if value_type.kind in ("list", "tuple"):
        assert isinstance(value, list | tuple), f"{key}: a list, not {value!r}"
        item = value_type._items()
        for index, element in enumerate(value):
            found = _range_problem(f"{key}[{index}]", element, item, bounds)
            if found is not None:
                return found
        return None
    assert isinstance(value, int | float), f"{key}: a number, not {value!r}"
    limits = bounds if bounds is not None else _ANY_NUMBER
    if value_type.kind == "number" and isinstance(value, int):
        try:
            float(value)
        except OverflowError:  # an integer beyond any float: no number evlog can use
            return f"{key} must be {limits.describe()}, got {shown(value)} (too large)"
    if limits.contains(value):
        return None
    return f"{key} must be {limits.describe()}, got {shown(value)}"


def problem(
    key: str, value: object, value_type: ValueType, bounds: Bounds | None = None
) -> str | None:
    """What is wrong with ``value`` for ``key``, or None: its type, else its range.

    ``bounds`` apply to every number in the value (each item of a list or pair); a
    number type without bounds still refuses NaN and infinities. The message names
    ``key`` (with the index of the bad item: ``timeline.cells[0][1]``), says what is
    allowed and shows the value.
    """
    if not value_type.accepts(value):
        item = value_type.item
        if (
            item is not None
            and isinstance(value, list | tuple)
            and (value_type.kind == "list" or len(value) == value_type.length)
        ):  # the list is fine, one of its items is not
            for index, element in enumerate(value):
                if not item.accepts(element):
                    return problem(f"{key}[{index}]", element, item)
        return f"{key} must be {value_type.describe()}, got {shown(value)}"
    return _range_problem(key, value, value_type, bounds)


@dataclass(frozen=True, slots=True)
class _Declared:
    key: str
    doc: str
    bounds: Bounds | None
    most: int | None = None


def setting(
    key: str,
    doc: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    finite: bool = True,
    what: str = "",
    unit: str = "",
    note: str = "",
    most: int | None = None,
) -> Mapping[str, object]:
    """The metadata of a field that holds the setting ``key``: ``field(metadata=...)``.

    ``doc``: one line, shown by ``--print-config`` and in the JSON schema. The other
    arguments are the :class:`Bounds` of a number setting (or of the numbers of a
    list or pair setting); ``most``: the most items a list setting may hold (checked
    before its items, and before a config file is parsed whole).
    """
    limits = Bounds(low, high, low_open, high_open, finite, what, unit, note)
    bounds = None if limits == _ANY_NUMBER else limits
    return {_METADATA: _Declared(key, doc, bounds, most)}


@dataclass(frozen=True, slots=True)
class Setting:
    """One setting as a record field declares it: key, type, default, doc, bounds."""

    name: str
    """The dotted config key, ``section.key`` (or ``section.group.key``)."""
    attribute: str
    """The record's field that holds it."""
    value_type: ValueType
    default: object
    """The default as plain YAML data (lists, not tuples)."""
    doc: str
    bounds: Bounds | None
    most: int | None = None
    """The most items a list setting may hold (None: no limit)."""

    @property
    def section(self) -> str:
        """The config section: ``filter`` for ``filter.gamma``."""
        return self.name.split(".", 1)[0]

    def type_problem(self, value: object) -> str | None:
        """What is wrong with the type of ``value`` (or its length), or None."""
        if self.most is not None and isinstance(value, list | tuple) and len(value) > self.most:
            return too_many(self.name, self.most, len(value))
        if self.value_type.accepts(value):
            return None
        return problem(self.name, value, self.value_type)

    def range_problem(self, value: object) -> str | None:
        """What is wrong with ``value`` of the right type, or None."""
        return _range_problem(self.name, value, self.value_type, self.bounds)

    def problem(self, value: object) -> str | None:
        """What is wrong with ``value`` (type, then range), or None."""
        return self.type_problem(value) or self.range_problem(value)


_DERIVED: Final[dict[type, tuple[Setting, ...]]] = {}


def settings_of(record: type) -> tuple[Setting, ...]:
    """The settings that the dataclass ``record`` declares, in field order.

    Raises TypeError for a declaration evlog cannot serve: an unknown type, no
    default, bounds on a setting that holds no numbers, a default that breaks its own
    rules, or a key that is not ``section.name``.
    """
    if record in _DERIVED:
        return _DERIVED[record]
    hints = typing.get_type_hints(record)
    found = []
    for field in dataclasses.fields(record):
        declared = field.metadata.get(_METADATA)
        if declared is None:
            continue
        parts = declared.key.split(".") if isinstance(declared, _Declared) else []
        if len(parts) < 2 or not all(parts):
            raise TypeError(
                f"{record.__name__}.{field.name}: a setting's key is 'section.name' "
                "(or 'section.group.name')"
            )
        value_type = ValueType.of(hints[field.name])
        if field.default is not dataclasses.MISSING:
            default = field.default
        elif field.default_factory is not dataclasses.MISSING:
            default = field.default_factory()
        else:
            raise TypeError(f"{record.__name__}.{field.name}: the setting needs a default")
        leaf = value_type
        while leaf.item is not None:
            leaf = leaf.item
        if declared.bounds is not None and leaf.kind not in ("number", "integer"):
            raise TypeError(f"{record.__name__}.{field.name}: bounds on a setting of no numbers")
        made = Setting(
            declared.key,
            field.name,
            value_type,
            value_type.plain(default),
            declared.doc,
            declared.bounds,
            declared.most,
        )
        wrong = made.problem(default)
        if wrong is not None:
            raise TypeError(f"{record.__name__}.{field.name}: its default breaks its rule: {wrong}")
        found.append(made)
    _DERIVED[record] = tuple(found)
    return _DERIVED[record]


def collect(records: Iterable[type]) -> tuple[Setting, ...]:
    """The settings of ``records``, grouped by section in order of first appearance.

    Groups within a section (``inputs.cloud``) stay together the same way. Within a
    section or group, settings keep the order of the records and of their fields.
    TypeError when two fields declare one key.
    """
    every = [item for record in records for item in settings_of(record)]
    first: dict[str, int] = {}
    for index, item in enumerate(every):
        parts = item.name.split(".")
        for depth in range(1, len(parts) + 1):
            first.setdefault(".".join(parts[:depth]), index)

    def place(item: Setting) -> tuple[int, ...]:
        parts = item.name.split(".")
        return tuple(first[".".join(parts[:depth])] for depth in range(1, len(parts) + 1))

    ordered = tuple(sorted(every, key=place))
    keys = [item.name for item in ordered]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise TypeError(f"settings declared twice: {', '.join(twice)}")
    return ordered


def check_record(record: object, error: type[EvlogError]) -> None:
    """Raise ``error`` naming the first setting of ``record`` whose value breaks its rule.

    For a record's ``__post_init__``: the same checks as the configuration's, on the
    values the record holds (tuples rather than lists).
    """
    for item in settings_of(type(record)):
        wrong = item.problem(getattr(record, item.attribute))
        if wrong is not None:
            raise error(wrong)
