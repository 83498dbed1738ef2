"""Configuration: defaults, a YAML file and ``--set`` overrides, to frozen records.

Where each setting is declared: docs/architecture.md#where-a-setting-lives-and-how-to-add-one.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import logging
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final, TypeAlias, TypeVar

from evlog.errors import ConfigError, EvlogError
from evlog.evidence import FilterParams
from evlog.output.output_params import OutputParams, TimelineParams
from evlog.recording.options import InputTopics, RecordingOptions
from evlog.recording.point_cloud import CloudOptions
from evlog.sensors import AudioParams, MapParams, VideoParams
from evlog.settings import (
    Bounds,
    Setting,
    ValueType,
    check_record,
    collect,
    setting,
    settings_of,
    shown,
)

__all__ = [
    "DEFAULT_RESOLUTION",
    "KEYS",
    "RECORDS",
    "Config",
    "GridParams",
    "changed_keys",
    "defaults",
    "json_schema",
    "load_config",
    "to_yaml",
]


Tree: TypeAlias = dict[str, dict[str, object]]
"""A configuration as nested plain data: sections of keys (and groups of keys, such as
``inputs.cloud``, as nested mappings); values as YAML gives them."""

JsonObject: TypeAlias = dict[str, object]
"""A JSON object as :func:`json.dumps` takes it (the config's JSON schema)."""


DEFAULT_RESOLUTION: Final = 0.05
"""Metres per cell of a grid that no static map gives a resolution (``grid.resolution``)."""


@dataclass(frozen=True, slots=True)
class GridParams:
    """Where the grid lies (config section ``grid``).

    ``resolution``, ``size`` and ``origin`` None: from the static map, else chosen
    from the depth sensor's trajectory (:mod:`evlog.grid_choice`); any of them given
    alone is completed from the rest.
    """

    resolution: float | None = field(
        default=None,
        metadata=setting(
            "grid.resolution",
            "metres per cell; null: the static map's, else 0.05",
            low=0.0,
            low_open=True,
            unit="metres",
        ),
    )
    size: tuple[float, float] | None = field(
        default=None,
        metadata=setting(
            "grid.size",
            "[width, height] metres; null: the map's or trajectory's",
            low=0.0,
            low_open=True,
            what="a length",
            unit="metres",
        ),
    )
    origin: tuple[float, float] | None = field(
        default=None,
        metadata=setting(
            "grid.origin",
            "[x, y] of its corner; null: the map's or trajectory's",
            what="a finite number",
        ),
    )
    map_yaml: str | None = field(
        default=None,
        metadata=setting("grid.map_yaml", "a map_server map.yaml used as the static map"),
    )
    auto_margin: float = field(
        default=10.0,
        metadata=setting(
            "grid.auto_margin",
            "metres past the trajectory, at most range_max",
            low=0.0,
            what="a finite length",
            unit="metres",
        ),
    )
    """Metres a grid chosen from the trajectory reaches past the sensor's positions
    (at most the sensor's reach)."""
    max_cells: int = field(
        default=25_000_000,
        metadata=setting(
            "grid.max_cells",
            "the largest grid, in cells (rows x columns)",
            low=1,
            what="an integer",
        ),
    )
    """A grid of more cells stops the run (a usage error)."""

    def __post_init__(self) -> None:
        check_record(self, ConfigError)


RECORDS: Final = (
    InputTopics,
    GridParams,
    VideoParams,
    AudioParams,
    MapParams,
    FilterParams,
    RecordingOptions,
    CloudOptions,
    OutputParams,
    TimelineParams,
)
"""The records that declare the settings. Sections (and groups within them, such as
``inputs.cloud``) come in the order they first appear here, and within one the keys
in the order of the records' fields."""

KEYS: Final = collect(RECORDS)
"""Every configuration key, derived from the records' fields."""
_MOST: Final = {key.name: key.most for key in KEYS if key.most is not None}
"""The lists that may hold so many items only: refused as a config file is read."""

_BY_NAME: Final = {key.name: key for key in KEYS}
_log = logging.getLogger(__name__)
_GROUPS: Final = {
    key.name.rsplit(".", depth)[0] for key in KEYS for depth in range(1, key.name.count("."))
}
"""Dotted names that hold keys one level further down (``inputs.cloud``)."""


def _get(tree: Mapping[str, object], dotted: str, default: object = None) -> object:
    """The value at ``dotted`` in a nested mapping, or ``default``."""
    node: object = tree
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return default
        node = node[part]
    return node


def _set(tree: Tree, dotted: str, value: object) -> None:
    """Put ``value`` at ``dotted`` in a nested mapping, making the levels it needs."""
    section, *heads, name = dotted.split(".")  # every key is section.name at least
    node = tree.setdefault(section, {})
    for part in heads:
        child = node.setdefault(part, {})
        assert isinstance(child, dict), f"{dotted}: {part!r} is a group of keys"
        node = child
    node[name] = value


def defaults(keys: Sequence[Setting] = KEYS) -> Tree:
    """The default configuration as a nested mapping (a fresh copy).

    ``keys``: the settings to take (as :func:`evlog.settings.collect` gives them).
    """
    tree: Tree = {}
    for key in keys:
        _set(tree, key.name, copy.deepcopy(key.default))
    return tree


def _unknown(name: str, where: str) -> ConfigError:
    close = difflib.get_close_matches(name, list(_BY_NAME), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return ConfigError(f"{where}: unknown key {shown(name)}{hint}")


def _flatten(tree: Mapping[str, object], where: str) -> dict[str, object]:
    """``{'filter': {'gamma': 1}}`` -> ``{'filter.gamma': 1}``, refusing unknown keys."""
    flat: dict[str, object] = {}
    for section, body in tree.items():
        if not isinstance(body, Mapping):
            raise ConfigError(
                f"{where}: section {shown(section)} must be a mapping, got {shown(body)}"
            )
        _flatten_into(flat, str(section), body, where)
    return flat


def _flatten_into(
    flat: dict[str, object], prefix: str, body: Mapping[str, object], where: str
) -> None:
    for name, value in body.items():
        dotted = f"{prefix}.{name}"
        if dotted in _GROUPS and isinstance(value, Mapping):
            _flatten_into(flat, dotted, value, where)
        elif dotted not in _BY_NAME:
            raise _unknown(dotted, where)
        else:
            flat[dotted] = value


def _apply(tree: Tree, flat: Mapping[str, object], where: str, sources: dict[str, str]) -> None:
    """Check each value and put it in ``tree``; ``sources`` remembers ``where``."""
    for dotted, value in flat.items():
        key = _BY_NAME.get(dotted)
        if key is None:
            raise _unknown(dotted, where)
        wrong_type = key.type_problem(value)
        if wrong_type is not None:
            raise ConfigError(f"{where}: {wrong_type}" + (f" ({key.doc})" if key.doc else ""))
        out_of_range = key.range_problem(value)
        if out_of_range is not None:
            raise ConfigError(f"{where}: {out_of_range}")
        _set(tree, dotted, value)
        sources[dotted] = where


def _read_file(path: Path) -> Mapping[str, object]:
    from evlog.yaml_file import load_yaml_file  # noqa: PLC0415 (YAML: only with a file)

    loaded = load_yaml_file(path, "config file", _MOST)
    if loaded is None:
        return {}
    if not isinstance(loaded, Mapping):
        raise ConfigError(
            f"{path}: a config file must be a mapping of sections, got {shown(loaded)}"
        )
    return loaded


def _parse_set(assignment: str) -> tuple[str, object]:
    dotted, sep, text = assignment.partition("=")
    if not sep or not dotted.strip():
        raise ConfigError(f"--set {assignment}: expected KEY=VALUE, e.g. filter.gamma=0.2")
    from evlog.yaml_file import parse_yaml  # noqa: PLC0415 (YAML: only with --set)

    value = parse_yaml(text, f"--set {assignment}") if text.strip() else None
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        # YAML 1.1 (PyYAML) reads 1e6 (no dot) and inf (no leading dot) as text; on a
        # command line they are the numbers a shell user means, as in YAML 1.2
        value = float(value)
    return dotted.strip(), value


_NUMBER: Final = re.compile(
    r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity)", re.IGNORECASE
)
"""A number as ``--set`` reads it: ``1e6``, ``2.5E-3``, ``inf``, ``-Infinity``."""


_R = TypeVar("_R")


@dataclass(frozen=True, slots=True)
class Config:
    """The effective configuration, as the records each layer takes."""

    tree: Tree
    """The effective configuration as nested plain data (what ``--print-config`` shows
    and the output's metadata records)."""
    recording: RecordingOptions
    grid: GridParams
    video: VideoParams
    audio: AudioParams
    map: MapParams
    filter: FilterParams
    output: OutputParams
    timeline: TimelineParams


def _record(record: type[_R], tree: Tree, sources: Mapping[str, str], **extra: object) -> _R:
    """``record`` built from the tree's values of the settings it declares.

    Each value was checked as it was applied; what the record may still refuse is a
    rule across its settings, and the error then says where those were given.
    """
    declared = settings_of(record)
    values = {key.attribute: key.value_type.typed(_get(tree, key.name)) for key in declared}
    try:
        return record(**values, **extra)
    except EvlogError as err:
        given = list(dict.fromkeys(sources[key.name] for key in declared if key.name in sources))
        prefix = f"{', '.join(given)}: " if given else ""
        raise ConfigError(f"{prefix}{err}") from err


def _build(tree: Tree, sources: Mapping[str, str]) -> Config:
    topics = _record(InputTopics, tree, sources).chosen()
    return Config(
        tree=tree,
        recording=_record(
            RecordingOptions,
            tree,
            sources,
            topics=topics,
            cloud=_record(CloudOptions, tree, sources),
        ),
        grid=_record(GridParams, tree, sources),
        video=_record(VideoParams, tree, sources),
        audio=_record(AudioParams, tree, sources),
        map=_record(MapParams, tree, sources),
        filter=_record(FilterParams, tree, sources),
        output=_record(OutputParams, tree, sources),
        timeline=_record(TimelineParams, tree, sources),
    )


def load_config(
    path: Path | None = None,
    overrides: Iterable[str] = (),
    base: Mapping[str, object] | None = None,
    base_name: str = "base config",
    *,
    extra: Iterable[tuple[str, object, str]] = (),
) -> Config:
    """The defaults (or ``base``), then the YAML file at ``path``, then each override.

    ``base``: a nested configuration to start from instead of the defaults (a run's
    effective config, for ``evlog replay``); keys it lacks keep their defaults.
    ``overrides``: ``KEY=VALUE`` strings, values parsed as YAML.
    ``extra``: ``(key, value, where)`` applied last, for values that other options
    give (``--cell 36,28`` sets ``timeline.cells``); errors name ``where``.
    """
    tree = defaults()
    sources: dict[str, str] = {}
    if base is not None:
        _apply(tree, _flatten(base, base_name), base_name, sources)
    if path is not None:
        _apply(tree, _flatten(_read_file(path), str(path)), str(path), sources)
    for assignment in overrides:
        dotted, value = _parse_set(assignment)
        _apply(tree, {dotted: value}, f"--set {assignment}", sources)
    for dotted, value, where in extra:
        _apply(tree, {dotted: value}, where, sources)
    config = _build(tree, sources)
    _log_sources(tree, sources, base_name if base is not None else None)
    return config


def _log_sources(tree: Mapping[str, object], sources: Mapping[str, str], base: str | None) -> None:
    """Debug lines: where each value that is not its default came from (``-v``).

    The keys a ``base`` config gives are counted in one line, not listed: a replay's
    base is the whole run's config, a chosen grid's the whole config again.
    """
    if not _log.isEnabledFor(logging.DEBUG):
        return
    from_base = 0
    for key in KEYS:
        where = sources.get(key.name)
        value = _get(tree, key.name)
        if where is None or value == key.default:
            continue
        if where == base:
            from_base += 1
        else:
            _log.debug("%s = %r from %s (default %r)", key.name, value, where, key.default)
    if base is not None:
        _log.debug("%d value(s) not their default from %s", from_base, base)


def to_yaml(tree: Mapping[str, object], keys: Sequence[Setting] = KEYS) -> str:
    """The configuration as YAML, sections and keys in :data:`KEYS` order, documented."""
    import yaml  # noqa: PLC0415 (a run and --print-config only: info and check need none)

    lines: list[str] = []
    opened: list[str] = []
    for key in keys:
        *heads, name = key.name.split(".")
        shared = 0
        while shared < min(len(heads), len(opened)) and heads[shared] == opened[shared]:
            shared += 1
        lines += [f"{'  ' * depth}{heads[depth]}:" for depth in range(shared, len(heads))]
        opened = heads
        value = yaml.safe_dump(_get(tree, key.name), default_flow_style=True).strip()
        value = value.removesuffix("\n...").removesuffix("...").strip()
        lines.append(f"{'  ' * len(heads)}{name}: {value}  # {key.doc}")
    return "\n".join(lines) + "\n"


def _schema(value_type: ValueType, bounds: Bounds | None) -> JsonObject:
    """The JSON schema of a value of ``value_type`` within ``bounds``."""
    if value_type.nullable:
        inner = dataclasses.replace(value_type, nullable=False)
        return {"anyOf": [_schema(inner, bounds), {"type": "null"}]}
    if value_type.kind == "choice":
        return {"enum": list(value_type.choices)}
    if value_type.kind in ("list", "tuple"):
        assert value_type.item is not None, "lists and tuples have an item type"
        schema: JsonObject = {"type": "array", "items": _schema(value_type.item, bounds)}
        if value_type.kind == "tuple":
            schema.update(minItems=value_type.length, maxItems=value_type.length)
        return schema
    if value_type.choices:  # an integer or a name: int | Literal["auto"]
        number = dataclasses.replace(value_type, choices=())
        return {"anyOf": [_schema(number, bounds), {"enum": list(value_type.choices)}]}
    schema = {"type": value_type.kind}  # number, integer, boolean, string: JSON's names
    if bounds is not None and bounds.low is not None:
        schema["exclusiveMinimum" if bounds.low_open else "minimum"] = bounds.low
    if bounds is not None and bounds.high is not None:
        schema["exclusiveMaximum" if bounds.high_open else "maximum"] = bounds.high
    return schema


def json_schema(keys: Sequence[Setting] = KEYS) -> JsonObject:
    """A JSON schema (draft 2020-12) of the configuration file, from :data:`KEYS`.

    Types, defaults and descriptions, and the bounds of numbers (JSON has no NaN or
    infinity, so finiteness is evlog's own check).
    """
    sections: JsonObject = {}
    for key in keys:
        *heads, name = key.name.split(".")
        properties = sections
        for head in heads:
            body = properties.setdefault(
                head, {"type": "object", "additionalProperties": False, "properties": {}}
            )
            assert isinstance(body, dict), f"{key.name}: {head!r} is a section or group"
            nested = body["properties"]
            assert isinstance(nested, dict), f"{key.name}: {head!r} has properties"
            properties = nested
        properties[name] = {
            **_schema(key.value_type, key.bounds),
            "default": key.default,
            "description": key.doc,
        }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "evlog configuration",
        "type": "object",
        "additionalProperties": False,
        "properties": sections,
    }


def changed_keys(
    old: Mapping[str, object], new: Mapping[str, object]
) -> dict[str, tuple[object, object]]:
    """Dotted key -> (old value, new value) for every key whose value differs."""
    changes = {}
    for key in KEYS:
        before = _get(old, key.name, key.default)
        after = _get(new, key.name, key.default)
        if before != after:
            changes[key.name] = (before, after)
    return changes
