"""evlog's shipped .msg definitions: they parse, round-trip, and embed in MCAP."""

from __future__ import annotations

import dataclasses
import io
import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import Writer
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import Nodetype
from rosbags.typesys import get_types_from_msg

from evlog.errors import RecordingError
from evlog.ros import (
    ros1_msgdef,
    ros1_typestore,
    ros2_msgdef,
    ros2_typestore,
    schema_dir,
    schema_typenames,
    typestore_with,
)
from evlog.ros.typestore import typestore_for
from evlog.simulate.message_builder import NUMPY_TYPES

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

SHIPPED = schema_typenames()
MSG_FILES = sorted(schema_dir().glob("*/msg/*.msg"))

_NUMPY = NUMPY_TYPES


def _fields(typestore: Typestore, typename: str) -> Sequence[tuple[str, tuple[Nodetype, Any]]]:
    """``typename``'s fields as (name, (kind, argument)): the argument's type depends on
    the kind, which rosbags' union of tuples cannot narrow by ``kind ==``, hence Any."""
    return typestore.fielddefs[typename][1]


def _base_value(name: str, counter: itertools.count[int]) -> Any:
    n = next(counter)
    if name == "string":
        return f"s{n}"
    if name == "bool":
        return n % 2 == 0
    if name.startswith("float"):
        return n + 0.5
    return n % 100


def sample(typestore: Typestore, typename: str, counter: itertools.count[int] | None = None) -> Any:
    """A message of ``typename`` whose every field holds a distinct non-default value."""
    counter = counter if counter is not None else itertools.count(1)
    values: dict[str, Any] = {}
    for name, (kind, arg) in _fields(typestore, typename):
        if kind == Nodetype.BASE:
            values[name] = _base_value(arg[0], counter)
        elif kind == Nodetype.NAME:
            values[name] = sample(typestore, arg, counter)
        else:
            (subkind, subarg), length = arg
            count = length or 2
            if subkind == Nodetype.BASE and subarg[0] != "string":
                values[name] = np.array(
                    [_base_value(subarg[0], counter) for _ in range(count)],
                    dtype=_NUMPY[subarg[0]],
                )
            elif subkind == Nodetype.BASE:
                values[name] = [_base_value("string", counter) for _ in range(count)]
            else:
                values[name] = [sample(typestore, subarg, counter) for _ in range(count)]
    return typestore.types[typename](**values)


def as_plain(message: Any) -> Any:
    """A message as nested dicts and lists, for equality."""
    if dataclasses.is_dataclass(message):  # in its own store's layout: ROS 1's or ROS 2's
        msg: Any = message  # a rosbags message: __msgtype__ is set on its generated class
        msgtype = msg.__msgtype__
        ros1 = type(msg) is ros1_typestore().types.get(msgtype)
        store = ros1_typestore() if ros1 else ros2_typestore()
        return {name: as_plain(getattr(message, name)) for name, _ in store.fielddefs[msgtype][1]}
    if isinstance(message, np.ndarray):
        return message.tolist()
    if isinstance(message, list):
        return [as_plain(item) for item in message]
    return message


@pytest.mark.parametrize("path", MSG_FILES, ids=lambda p: f"{p.parent.parent.name}/{p.stem}")
def test_every_shipped_msg_parses(path: Any) -> None:
    typename = f"{path.parent.parent.name}/msg/{path.stem}"
    types = get_types_from_msg(path.read_text(encoding="utf-8"), typename)
    assert typename in types
    assert typename in ros2_typestore().fielddefs
    assert typename in ros1_typestore().fielddefs


def test_the_required_types_are_shipped() -> None:
    required = {
        "vision_msgs/msg/Detection2DArray",
        "vision_msgs/msg/Detection3DArray",
        "odas_ros_msgs/msg/OdasSslArrayStamped",
        "odas_ros_msgs/msg/OdasSstArrayStamped",
        "hark_msgs/msg/HarkSource",
        "foxglove_msgs/msg/Grid",
        "tf2_msgs/msg/TFMessage",
    }
    assert required <= set(SHIPPED)


def test_standard_types_are_kept() -> None:
    assert "sensor_msgs/msg/LaserScan" in ros2_typestore().fielddefs
    assert "nav_msgs/msg/Odometry" in ros1_typestore().fielddefs
    header = dict(ros1_typestore().fielddefs["std_msgs/msg/Header"][1])
    assert "seq" in header  # ROS 1's own Header, not ROS 2's


@pytest.mark.parametrize("typename", SHIPPED)
def test_cdr_round_trip(typename: str) -> None:
    typestore = ros2_typestore()
    message = sample(typestore, typename)
    raw = typestore.serialize_cdr(message, typename)
    assert as_plain(typestore.deserialize_cdr(raw, typename)) == as_plain(message)


@pytest.mark.parametrize("typename", SHIPPED)
def test_ros1_round_trip(typename: str) -> None:
    typestore = ros1_typestore()
    message = sample(typestore, typename)
    raw = typestore.serialize_ros1(message, typename)
    assert as_plain(typestore.deserialize_ros1(raw, typename)) == as_plain(message)


@pytest.mark.parametrize("typename", SHIPPED)
def test_mcap_schema_text_decodes_with_mcap_ros2(typename: str) -> None:
    typestore = ros2_typestore()
    message = sample(typestore, typename)
    buffer = io.BytesIO()
    writer = Writer(buffer)
    writer.start(profile="ros2")
    schema_id = writer.register_schema(
        typename, SchemaEncoding.ROS2, ros2_msgdef(typename).encode()
    )
    channel_id = writer.register_channel("/t", MessageEncoding.CDR, schema_id)
    writer.add_message(channel_id, 1, bytes(typestore.serialize_cdr(message, typename)), 1)
    writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated
    buffer.seek(0)
    decoded = [
        m
        for _, _, _, m in make_reader(
            buffer, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages()
    ]
    assert len(decoded) == 1
    assert like(decoded[0], as_plain(message))


def like(decoded: Any, plain: Any) -> bool:
    """Whether an mcap_ros2 decoded message holds the values of ``plain``."""
    if isinstance(plain, dict):
        return all(like(getattr(decoded, name), value) for name, value in plain.items())
    if isinstance(plain, list):
        items = list(decoded)
        return len(items) == len(plain) and all(map(like, items, plain))
    if isinstance(plain, float):
        return bool(np.isclose(decoded, plain))
    return bool(decoded == plain)


@pytest.mark.parametrize("typename", SHIPPED)
def test_ros1_msgdef_parses_back(typename: str) -> None:
    text, md5 = ros1_msgdef(typename)
    assert len(md5) == 32
    assert typename in get_types_from_msg(text, typename)


ROS1_FILES = sorted((schema_dir() / "ros1").glob("*/msg/*.msg"))


@pytest.mark.parametrize("path", ROS1_FILES, ids=lambda p: f"ros1/{p.parent.parent.name}/{p.stem}")
def test_every_ros1_layout_replaces_the_shared_one_in_the_ros1_store_only(path: Any) -> None:
    typename = f"{path.parent.parent.name}/msg/{path.stem}"
    own = get_types_from_msg(path.read_text(encoding="utf-8"), typename)[typename]
    assert ros1_typestore().fielddefs[typename] == own
    assert ros2_typestore().fielddefs[typename] != own


def test_people_msgs_layouts_of_noetic_and_ros2() -> None:
    def names(typestore: Typestore, typename: str) -> list[str]:
        return [name for name, _ in typestore.fielddefs[typename][1]]

    person = ["name", "position", "velocity", "reliability", "tagnames", "tags"]
    assert names(ros1_typestore(), "people_msgs/msg/Person") == person
    assert names(ros2_typestore(), "people_msgs/msg/Person") == [*person, "position_measurement"]
    measurement = ["header", "name", "object_id", "pos", "reliability", "covariance"]
    for store in (ros1_typestore(), ros2_typestore()):
        assert names(store, "people_msgs/msg/People") == ["header", "people"]
        assert names(store, "people_msgs/msg/PositionMeasurement") == [
            *measurement,
            "initialization",
        ]
        assert names(store, "people_msgs/msg/PositionMeasurementArray") == [
            "header",
            "people",
            "cooccurrence",
        ]
    # the MD5 sums of noetic's people_msgs, so that ROS 1 tools take evlog's bags
    assert ros1_msgdef("people_msgs/msg/PositionMeasurement")[1] == (
        "54fa938b4ec28728e01575b79eb0ec7c"
    )


def test_tf_message_has_the_real_ros1_md5() -> None:
    _, md5 = ros1_msgdef("tf2_msgs/msg/TFMessage")
    assert md5 == "94810edda583a504dfda3829e70d7eec"


def test_file_definitions_replace_shipped_ones() -> None:
    text = "float64 x\nfloat64 y\nfloat64 z\nfloat64 e\nfloat64 extra\n"
    own = get_types_from_msg(text, "odas_ros_msgs/msg/OdasSsl")
    typestore = typestore_with(ros2_typestore(), own)
    names = [name for name, _ in typestore.fielddefs["odas_ros_msgs/msg/OdasSsl"][1]]
    assert names == ["x", "y", "z", "e", "extra"]
    assert "sensor_msgs/msg/LaserScan" in typestore.fielddefs
    shipped = [name for name, _ in ros2_typestore().fielddefs["odas_ros_msgs/msg/OdasSsl"][1]]
    assert shipped == ["x", "y", "z", "e"]


def test_a_recordings_store_holds_its_types_from_the_file_else_from_the_base() -> None:
    """The file's definitions win; what they lack comes from the base, which is built
    only then; types no topic uses are left out, names nobody knows too."""
    text = "float64 x\nfloat64 y\nfloat64 z\nfloat64 e\nfloat64 extra\n"
    own = get_types_from_msg(text, "odas_ros_msgs/msg/OdasSsl")
    asked: list[int] = []

    def base() -> Typestore:
        asked.append(1)
        return ros2_typestore()

    alone = typestore_for(["odas_ros_msgs/msg/OdasSsl"], own, base)
    assert asked == []  # the file defines all it uses
    fields = [name for name, _ in alone.fielddefs["odas_ros_msgs/msg/OdasSsl"][1]]
    assert fields == ["x", "y", "z", "e", "extra"]
    assert "sensor_msgs/msg/LaserScan" not in alone.fielddefs
    wanted = ["sensor_msgs/msg/LaserScan", "tf2_msgs/msg/TFMessage", "no_such_msgs/msg/Thing"]
    scans = typestore_for(wanted, own, base)
    assert asked == [1]
    for used in ("std_msgs/msg/Header", "geometry_msgs/msg/TransformStamped",
                 "geometry_msgs/msg/Vector3"):  # fmt: skip
        assert used in scans.fielddefs  # the types the topics' fields use, and theirs
    assert "odas_ros_msgs/msg/OdasSsl" not in scans.fielddefs
    assert "sensor_msgs/msg/Image" not in scans.fielddefs
    assert "no_such_msgs/msg/Thing" not in scans.fielddefs


def test_unknown_type_is_a_recording_error() -> None:
    with pytest.raises(RecordingError, match="no_such_msgs/msg/Thing"):
        ros2_msgdef("no_such_msgs/msg/Thing")
