"""Reading evlog's YAML files: config, scenario and expectation files, and ``--set`` values.

One loader for all of them: PyYAML's safe loader, refusing a key given twice in one
mapping (PyYAML keeps the last one silently, which hides a forgotten copy of a
setting). Every failure is a :class:`~evlog.errors.ConfigError` of one line naming
the file, what is wrong and where (line and column, counted from 1): a file that
cannot be read, binary or non-UTF-8 content, bad YAML, a duplicate key, or a value
that YAML's own types refuse (``!!float x``, the date ``2023-02-30``).
"""

from __future__ import annotations

from collections.abc import Hashable
from pathlib import Path
from typing import Final

import yaml

from evlog.errors import ConfigError

__all__ = ["load_yaml_file", "parse_yaml"]

_MERGE_TAG: Final = "tag:yaml.org,2002:merge"


class _UniqueKeyLoader(yaml.SafeLoader):
    """YAML's safe loader, refusing a key given twice in one mapping.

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


def parse_yaml(text: str, where: str) -> object:
    """The YAML document ``text``; a ConfigError ``where: not valid YAML: ...`` if bad."""
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader
    except yaml.YAMLError as err:
        raise ConfigError(f"{where}: not valid YAML: {_problem(err, text)}") from err
    except RecursionError as err:
        raise ConfigError(f"{where}: not valid YAML: nested too deeply") from err


def load_yaml_file(path: Path, what: str) -> object:
    """The YAML document in the file at ``path``: None when it holds none.

    ``what`` names the file in errors: ``config file``, ``scenario``, ...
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
    return parse_yaml(text, str(path))
