"""Reading evlog's YAML files and ``--set`` values with one safe loader.

It refuses a key given twice; its errors are one line naming the file, line and column.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from pathlib import Path
from typing import Final

import yaml
from yaml.constructor import SafeConstructor

from evlog.errors import ConfigError
from evlog.settings import too_many

__all__ = ["load_yaml_file", "parse_yaml"]

_MERGE_TAG: Final = "tag:yaml.org,2002:merge"


class _UniqueKeys(SafeConstructor):
    """YAML's safe constructor, refusing a key given twice in one mapping.

    Merge keys (``<<: *base``) stay allowed: a key of the mapping itself may override
    one it merges, as YAML says.
    """

    # PyYAML calls these overrides with deep positional: their signatures are its own
    def construct_mapping(
        self,
        node: yaml.MappingNode,
        deep: bool = False,  # noqa: FBT001, FBT002
    ) -> dict[Hashable, object]:
        seen: set[object] = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # a list or mapping as a key: PyYAML refuses it below
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} appears twice", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_object(self, node: yaml.Node, deep: bool = False) -> object:  # noqa: FBT001, FBT002
        try:
            return super().construct_object(node, deep=deep)
        except yaml.YAMLError:
            raise
        except (ValueError, TypeError, KeyError, AttributeError, OverflowError) as err:
            # PyYAML's scalar constructors raise these for !!float x, !!bool x,
            # !!timestamp x or a date that does not exist (2023-02-30).
            kind = str(node.tag).rsplit(":", 1)[-1]
            raise yaml.constructor.ConstructorError(
                None, None, f"{node.value!r} is no valid {kind} ({err})", node.start_mark
            ) from err


class _PureLoader(_UniqueKeys, yaml.SafeLoader):
    """PyYAML's safe loader in Python, with :class:`_UniqueKeys`.

    Its errors are the ones evlog shows (libyaml's say less: no alias name, other
    wording).
    """


_Loader: type[yaml.SafeLoader] | type[yaml.CSafeLoader] = _PureLoader
"""The loader: libyaml's parser where PyYAML has it, else :class:`_PureLoader`."""
if yaml.__with_libyaml__:

    class _FastLoader(_UniqueKeys, yaml.CSafeLoader):
        """libyaml's parser (several times faster) with :class:`_UniqueKeys`."""

    _Loader = _FastLoader

_EXPLAINED: Final = 1024 * 1024
"""Texts up to this size that libyaml refuses are read again in Python, for its message."""


def _position(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    column = index - (text.rfind("\n", 0, index) + 1) + 1
    return f"line {line}, column {column}"


def _problem(err: yaml.YAMLError, text: str) -> str:
    """PyYAML's error on one line: what and where (line and column from 1)."""
    if isinstance(err, yaml.MarkedYAMLError) and err.problem_mark is not None:
        mark = err.problem_mark
        what = f"{err.context}, {err.problem}" if err.context else err.problem
        return f"{what} (line {mark.line + 1}, column {mark.column + 1})"
    if isinstance(err, yaml.reader.ReaderError):
        character = chr(err.character) if isinstance(err.character, int) else err.character
        return f"{err.reason}: {character!r} ({_position(text, err.position)})"
    return " ".join(str(err).split())


def parse_yaml(text: str, where: str, most: Mapping[str, int] | None = None) -> object:
    """The YAML document ``text``; a ConfigError ``where: not valid YAML: ...`` if bad.

    ``most``: dotted keys of lists and the most items each may hold: a list over it
    is refused as the text is read, before the whole of it is (:func:`_count_items`).
    """
    try:
        if most:
            _count_items(text, where, most)
        try:
            return yaml.load(text, Loader=_Loader)  # a safe loader
        except yaml.YAMLError:
            if _Loader is _PureLoader or len(text) > _EXPLAINED:
                raise
        return yaml.load(text, Loader=_PureLoader)  # the same error, in its words
    except yaml.YAMLError as err:
        raise ConfigError(f"{where}: not valid YAML: {_problem(err, text)}") from err
    except RecursionError as err:
        raise ConfigError(f"{where}: not valid YAML: nested too deeply") from err


def load_yaml_file(path: Path, what: str, most: Mapping[str, int] | None = None) -> object:
    """The YAML document in the file at ``path``: None when it holds none.

    ``what`` names the file in errors: ``config file``, ``scenario``, ...; ``most``:
    the lists' limits, as :func:`parse_yaml` takes them.
    """
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the {what} ({err.strerror or err})") from err
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"{path}: cannot read the {what} (not UTF-8 text: byte {data[err.start]:#04x} "
            f"at offset {err.start})"
        ) from err
    return parse_yaml(text, str(path), most)


_LONG_TEXT: Final = 64 * 1024
"""Texts shorter than this are parsed at once: their lists cannot be long."""


def _count_items(text: str, where: str, most: Mapping[str, int]) -> None:
    """Raise a ConfigError as soon as a list of ``most`` holds more items than allowed.

    Reads the text's events (libyaml's parser: no objects are made) and stops at the
    first item over the limit: a config of 250,000 timeline cells is refused in a
    moment, not after minutes of parsing. Keys are dotted (``timeline.cells``);
    aliases count as one item (the check of the parsed values has the last word).
    """
    if len(text) < _LONG_TEXT:
        return
    frames: list[_Frame] = []
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
            frames.pop()
            continue
        if not isinstance(event, yaml.NodeEvent):
            continue
        top = frames[-1] if frames else None
        path: str | None = ""
        if top is not None and top.mapping and top.wants_key:  # a key
            top.wants_key, top.key, path = False, getattr(event, "value", None), None
        elif top is not None:  # a value, or an item
            path = _child(top, where, most)
        if isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
            frames.append(_Frame(isinstance(event, yaml.MappingStartEvent), path))


class _Frame:
    """A mapping or sequence open in :func:`_count_items`: where it is, what it holds."""

    __slots__ = ("items", "key", "mapping", "path", "wants_key")

    def __init__(self, mapping: bool, path: str | None) -> None:  # noqa: FBT001
        self.mapping = mapping
        self.path = path
        """Its dotted key (None: within a key, or a list's item)."""
        self.wants_key = True
        self.key: object = None
        self.items = 0


def _child(top: _Frame, where: str, most: Mapping[str, int]) -> str | None:
    """The dotted key of the next value in ``top``; an item over the limit raises."""
    if top.mapping:
        top.wants_key = True
        if top.path is None or not isinstance(top.key, str):
            return None
        return f"{top.path}.{top.key}" if top.path else top.key
    top.items += 1
    limit = most.get(top.path) if top.path is not None else None
    if limit is not None and top.items > limit:
        raise ConfigError(f"{where}: {too_many(top.path or '', limit)}")
    return None
