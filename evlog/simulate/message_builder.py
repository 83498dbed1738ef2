"""Building rosbags message objects from plain values, for either ROS version."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, cast

import numpy as np

from evlog.errors import OutputError
from evlog.ros.message_types import RosField

if TYPE_CHECKING:
    from rosbags.interfaces.typing import FieldDesc
    from rosbags.typesys.store import Typestore

__all__ = ["FieldValue", "MessageBuilder", "Values"]

FieldValue = RosField
"""A field's value: a plain number or string, a numpy array, a list, a mapping of fields
(its type is known at run time only, from the type store's definition)."""

Values = Mapping[str, FieldValue]
"""A message's fields by name."""

_BASE, _NAME, _ARRAY, _SEQUENCE = 1, 2, 3, 4
"""rosbags' ``Nodetype`` values of a field definition."""

NUMPY_TYPES: dict[str, type[np.generic]] = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


class MessageBuilder:
    """Builds the message objects of one type store (ROS 1 or ROS 2 layouts).

    Every field not given gets the ROS default (zero, empty string, empty sequence, default
    sub-message). Field names match without regard to case, so one description serves ROS
    2's ``sensor_msgs/CameraInfo.k`` and ROS 1's ``K``; :meth:`header` adds ``seq`` where
    the Header has one (ROS 1). A given field that the layout lacks is an error: it would be
    a silent loss.
    """

    def __init__(self, typestore: Typestore) -> None:
        self.typestore = typestore
        header_fields = typestore.fielddefs["std_msgs/msg/Header"][1]
        self.has_seq = any(name == "seq" for name, _ in header_fields)
        self._seq: dict[str, int] = {}

    def header(self, stamp_ns: int, frame_id: str, *, counter: str | None = None) -> Values:
        """A ``std_msgs/Header``; with ROS 1's ``seq`` counting per ``counter`` (a topic)."""
        header: dict[str, FieldValue] = {"stamp": self.time(stamp_ns), "frame_id": frame_id}
        if self.has_seq:
            key = counter if counter is not None else frame_id
            header["seq"] = self._seq.get(key, 0)
            self._seq[key] = header["seq"] + 1
        return header

    @staticmethod
    def time(stamp_ns: int) -> Values:
        """A ``builtin_interfaces/Time`` (ROS 1 ``time``) of ``stamp_ns``."""
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        return {"sec": sec, "nanosec": nanosec}

    def build(self, typename: str, values: Values) -> object:
        """The message ``typename`` with ``values``; defaults everywhere else."""
        try:
            _consts, fields = self.typestore.fielddefs[typename]
        except KeyError:
            raise OutputError(f"no message definition for {typename!r}") from None
        given = {key.lower(): value for key, value in values.items()}
        names = {name.lower() for name, _ in fields}
        unknown = sorted(set(given) - names)
        if unknown:
            raise OutputError(f"{typename} has no field {unknown[0]!r} in this layout")
        kwargs = {
            name: self._field(typename, name, definition, given.get(name.lower()))
            for name, definition in fields
        }
        return self.typestore.types[typename](**kwargs)

    def _field(
        self, typename: str, name: str, definition: FieldDesc, value: FieldValue
    ) -> FieldValue:
        # mypy cannot narrow FieldDesc's union of tuples by its tag (nodetype)
        nodetype, detail = cast("tuple[int, FieldValue]", definition)
        if nodetype == _BASE:
            return self._base(detail[0], value)
        if nodetype == _NAME:
            return self._nested(detail, value)
        element, length = detail
        if nodetype == _ARRAY and value is None:
            value = [] if element[0] != _BASE or element[1][0] == "string" else None
            if value is None:
                return np.zeros(length, dtype=NUMPY_TYPES[element[1][0]])
        items: Sequence[FieldValue] = [] if value is None else value
        if nodetype == _ARRAY and len(items) != length:
            raise OutputError(f"{typename}.{name} needs {length} values, got {len(items)}")
        if element[0] == _BASE:
            kind = element[1][0]
            if kind == "string":
                return [str(item) for item in items]
            return np.asarray(items, dtype=NUMPY_TYPES[kind])
        return [self._nested(element[1], item) for item in items]

    def _nested(self, typename: str, value: FieldValue) -> object:
        if value is None:
            return self.build(typename, {})
        if isinstance(value, Mapping):
            return self.build(typename, value)
        return value

    @staticmethod
    def _base(kind: str, value: FieldValue) -> str | bool | float | int:
        if kind == "string":
            return "" if value is None else str(value)
        if kind == "bool":
            return bool(value)
        if kind in ("float32", "float64"):
            return 0.0 if value is None else float(value)
        return 0 if value is None else int(value)
