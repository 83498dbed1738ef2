"""Type stores for every message evlog reads or writes: rosbags' own plus ``schemas/``.

Every ``.msg`` file there is registered, for ROS 1 and ROS 2 alike: schemas/README.md.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from rosbags.interfaces import Nodetype
from rosbags.typesys import (
    Stores,
    TypesysError,
    get_types_from_idl,
    get_types_from_msg,
    get_typestore,
)

from evlog.errors import RecordingError

if TYPE_CHECKING:
    from rosbags.interfaces.typing import FieldDesc, Typesdict
    from rosbags.typesys.store import Typestore

__all__ = [
    "evlog_typesdict",
    "ros1_msgdef",
    "ros1_typestore",
    "ros2_msgdef",
    "ros2_typestore",
    "schema_dir",
    "schema_typenames",
    "types_from_definition",
    "typestore_for",
    "typestore_with",
]


def schema_dir() -> Path:
    """The folder holding evlog's ``<package>/msg/<Name>.msg`` definitions.

    ``evlog/_schemas`` in an installed wheel (pyproject's ``force-include``),
    ``<repo>/schemas`` in a source or editable checkout.

    Raises:
        RecordingError: neither the installed nor the source-tree folder exists.

    """
    package = Path(__file__).resolve().parent.parent
    candidates = (package / "_schemas", package.parent / "schemas")
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    tried = ", ".join(repr(str(c)) for c in candidates)
    raise RecordingError(f"evlog's message definitions are missing: looked in {tried}")


def _msg_files(root: Path) -> list[tuple[str, Path]]:
    """``(typename, path)`` of every ``<package>/msg/<Name>.msg`` under ``root``, sorted."""
    return sorted(
        (f"{path.parent.parent.name}/msg/{path.stem}", path)
        for path in root.glob("*/msg/*.msg")
        if path.is_file()
    )


@cache
def evlog_typesdict(*, ros1: bool = False) -> Typesdict:
    """The parse trees of all of evlog's shipped definitions, by full type name.

    ``ros1``: with the ROS 1 layouts of ``schemas/ros1/`` in place of the shared ones.

    Raises:
        RecordingError: a shipped ``.msg`` file does not parse.

    """
    types: Typesdict = {}
    files = _msg_files(schema_dir())
    if ros1:
        files += _msg_files(schema_dir() / "ros1")  # later entries win
    for typename, path in files:
        try:
            types.update(get_types_from_msg(path.read_text(encoding="utf-8"), typename))
        except (TypesysError, ValueError) as err:
            raise RecordingError(f"{path}: not a valid .msg definition: {err}") from err
    return types


def schema_typenames() -> tuple[str, ...]:
    """The full names (``pkg/msg/Name``) of the types evlog ships, sorted."""
    return tuple(sorted(evlog_typesdict()))


def _build(store: Stores, extra: Typesdict) -> Typestore:
    typestore = get_typestore(store)
    # Standard types win over evlog's copies (only tf2_msgs/TFMessage overlaps, and
    # identically): a shipped type never replaces one the distribution defines.
    missing = {name: tree for name, tree in extra.items() if name not in typestore.fielddefs}
    try:
        typestore.register(missing)
    except TypesysError as err:
        raise RecordingError(f"evlog's message definitions conflict: {err}") from err
    return typestore


@cache
def ros2_typestore() -> Typestore:
    """ROS 2 humble's types plus evlog's; shared, so never register into it."""
    return _build(Stores.ROS2_HUMBLE, evlog_typesdict())


@cache
def ros1_typestore() -> Typestore:
    """ROS 1 noetic's types plus evlog's; shared, so never register into it."""
    return _build(Stores.ROS1_NOETIC, evlog_typesdict(ros1=True))


def typestore_with(base: Typestore, definitions: Typesdict) -> Typestore:
    """A new type store: ``base``'s types, replaced where ``definitions`` has its own.

    This is how a recording's embedded definitions win over evlog's: every type the
    file defines is taken from the file, every other one from ``base``.

    Raises:
        RecordingError: the definitions cannot be compiled.

    """
    merged: Typesdict = dict(base.fielddefs)
    merged.update(definitions)
    return _registered(merged)


def typestore_for(
    typenames: Iterable[str], definitions: Typesdict, base: Callable[[], Typestore]
) -> Typestore:
    """A new type store of ``typenames`` and of every type their fields use.

    Each type is taken from ``definitions`` (a recording's embedded ones) where it is
    there, else from ``base()``, as :func:`typestore_with` takes them; a name that
    neither holds is left out. ``base`` is called only for a type that
    ``definitions`` lack: a recording that embeds the definitions of its topics (an
    MCAP file with ``ros2msg`` schemas, as ROS 2 and evlog write them) needs no
    distribution's type store, whose loading is most of ``evlog info``'s time.

    Raises:
        RecordingError: the definitions cannot be compiled.

    """
    used: Typesdict = {}
    known: Typesdict | None = None
    pending = list(typenames)
    while pending:
        name = pending.pop()
        if name in used:
            continue
        tree = definitions.get(name)
        if tree is None:
            known = base().fielddefs if known is None else known
            tree = known.get(name)
        if tree is None:
            continue
        used[name] = tree
        pending += filter(None, (_named(node) for _, node in tree[1]))
    return _registered(used)


def _registered(types: Typesdict) -> Typestore:
    """A new type store of ``types`` (over the empty store's own).

    Raises:
        RecordingError: the definitions cannot be compiled.

    """
    typestore = get_typestore(Stores.EMPTY)
    fresh = {name: tree for name, tree in types.items() if name not in typestore.fielddefs}
    try:
        typestore.register(fresh)
    except TypesysError as err:
        raise RecordingError(f"message definitions cannot be compiled: {err}") from err
    return typestore


def _named(node: FieldDesc) -> str:
    """The message type a field names (its array's or sequence's element's), or "" (a base type)."""
    if node[0] == Nodetype.NAME:
        return node[1]
    if node[0] in {Nodetype.ARRAY, Nodetype.SEQUENCE}:
        return _named(node[1][0])
    return ""


def types_from_definition(text: str, typename: str, *, idl: bool = False) -> Typesdict:
    """The parse trees of a definition a recording embeds for ``typename``.

    ``.msg`` text (``ros1msg`` / ``ros2msg``, nested ``MSG:`` sections), or with
    ``idl`` the ``ros2idl`` text: IDL modules, several of them separated by lines of
    80 ``=`` each headed ``IDL: pkg/msg/Name``. An empty text defines nothing.

    Raises:
        TypesysError: the text does not parse.

    """
    if not text.strip():
        return {}
    if not idl:
        return get_types_from_msg(text, typename)
    separator = "=" * 80 + "\n"
    parts = text.split(separator)[1:] if text.startswith(f"{separator}IDL: ") else [text]
    types: Typesdict = {}
    for part in parts:
        types.update(
            get_types_from_idl(part.split("\n", 1)[1] if part.startswith("IDL: ") else part)
        )
    return types


def _check_known(typestore: Typestore, typename: str) -> None:
    if typename not in typestore.fielddefs:
        raise RecordingError(
            f"no definition for message type {typename!r}: it is neither a standard "
            f"type nor one of evlog's schemas ({schema_dir()})"
        )


def ros2_msgdef(typename: str) -> str:
    """The ``ros2msg`` schema text of ``typename``, with every nested definition.

    This is the text of an MCAP schema record (encoding ``ros2msg``): the type's own
    fields, then ``MSG: pkg/Name`` sections separated by lines of 80 ``=``.

    Raises:
        RecordingError: the type is unknown.

    """
    typestore = ros2_typestore()
    _check_known(typestore, typename)
    text, _ = typestore.generate_msgdef(typename, ros_version=2)
    return text


def ros1_msgdef(typename: str) -> tuple[str, str]:
    """The ROS 1 message definition text of ``typename`` and its MD5 sum.

    These fill a rosbag1 connection record or an MCAP ``ros1msg`` schema record.

    Raises:
        RecordingError: the type is unknown.

    """
    typestore = ros1_typestore()
    _check_known(typestore, typename)
    return typestore.generate_msgdef(typename, ros_version=1)
