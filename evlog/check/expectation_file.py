"""The expectation file of ``evlog check``: YAML in, checked records out, errors naming the key.

Its layout: docs/export_check.md#evlog-check-a-ci-gate-on-runs.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Final, Literal, TypeAlias, cast, overload

from evlog.check.expectations import (
    CELL_SCOPES,
    CLASSES,
    DECISIONS,
    METRICS,
    PEOPLE_METRICS,
    Condition,
    ExpectationFile,
    GridExpectation,
    MetricExpectation,
    Place,
    When,
)
from evlog.check.people_truth import PeopleSource
from evlog.errors import ConfigError
from evlog.output.grid_fields import SET_NAMES, check_field
from evlog.runs.selection import FrameRange, parse_frames
from evlog.settings import Bounds, ValueType, describe_choices, problem, shown
from evlog.yaml_file import load_yaml_file

__all__ = ["load_expectations"]

_WHEN: Final = ("frame", "time", "stamp")
_WHERE: Final = ("cell", "point", "region")
_GRID_KEYS: Final = {"name", *_WHEN, *_WHERE, "label", "decision", "count"}
_METRIC_KEYS: Final = {
    "precision": {"name", "metric", "class", "cells", "region", "frames", "min", "max"},
    "detection_delay": {"name", "metric", "agent", "max_frames", "max_seconds"},
}
_METRIC_KEYS["recall"] = _METRIC_KEYS["precision"]
for _figure in PEOPLE_METRICS:
    _METRIC_KEYS[_figure] = {"name", "metric", "frames", "min", "max"}
_PEOPLE_KEYS: Final = ("topic", "csv", "frame", "radius", "control_offset", "clearance")
_PEOPLE_NAMES: Final = {
    "people_mobile": "annotated people labelled mobile",
    "static_mobile": "occupied static structure labelled mobile",
    "control_mobile": "places moved away from the people labelled mobile",
}
_METRIC_KEYS["time_to_static"] = _METRIC_KEYS["detection_delay"]
_Body: TypeAlias = Mapping[object, object]
"""A mapping as YAML gives it (its keys need not be strings: each is checked)."""

_NUMBER: Final = ValueType("number")
_SECONDS: Final = Bounds(what="a finite number of seconds")


_INDEX: Final = Bounds(low=0, high=1e15, what="an integer")
"""Frame and cell indices: beyond 1e15 they are no index of any run (and not exact as
floats)."""
_PAIRS: Final = {
    False: ValueType("tuple", item=ValueType("number"), length=2),
    True: ValueType("tuple", item=ValueType("integer"), length=2),
}


def _checked(where: str, found: str | None) -> None:
    if found is not None:
        raise ConfigError(f"{where}: {found}")


def _first(keys: Iterable[object]) -> object:
    """The first of ``keys`` in a stable order, whatever their types."""
    return sorted(keys, key=repr)[0]


def _pair(where: str, key: str, value: object, *, integer: bool = False) -> tuple[float, float]:
    _checked(where, problem(key, value, _PAIRS[integer], _INDEX if integer else None))
    assert isinstance(value, list | tuple), "problem() accepted a pair"
    return float(value[0]), float(value[1])


def _names(where: str, key: str, value: object, allowed: Iterable[str]) -> tuple[str, ...]:
    names = tuple(allowed)
    values = value if isinstance(value, list) else [value]
    choice = ValueType("choice", choices=names)
    if not values or not all(choice.accepts(v) for v in values):
        raise ConfigError(
            f"{where}: {key} must be {describe_choices(names)} (or a list of them), "
            f"got {shown(value)}"
        )
    return cast("tuple[str, ...]", tuple(values))  # names: the choice accepted each


def _when(where: str, body: _Body) -> When:
    given = [k for k in _WHEN if k in body]
    if len(given) != 1:
        raise ConfigError(
            f"{where}: give exactly one of frame (index), time (seconds since the first "
            f"frame) or stamp (seconds), got {given or 'none'}"
        )
    key, value = given[0], body[given[0]]
    if key == "frame":
        _checked(where, problem(key, value, ValueType("integer"), _INDEX))
    else:
        _checked(where, problem(key, value, _NUMBER, _SECONDS))
    assert isinstance(value, int | float), "problem() accepted a number"
    return When(key, float(value))


def _region(where: str, value: object) -> Place:
    if not isinstance(value, Mapping) or set(value) not in ({"rows", "cols"}, {"x", "y"}):
        raise ConfigError(
            f"{where}: region must be {{rows: [r0, r1], cols: [c0, c1]}} (cells, inclusive) "
            f"or {{x: [x0, x1], y: [y0, y1]}} (metres), got {shown(value)}"
        )
    if "rows" in value:
        rows = _pair(where, "region.rows", value["rows"], integer=True)
        cols = _pair(where, "region.cols", value["cols"], integer=True)
        if rows[0] > rows[1] or cols[0] > cols[1]:
            raise ConfigError(
                f"{where}: region needs 0 <= r0 <= r1 and 0 <= c0 <= c1, got {shown(value)}"
            )
        return Place("cells", rows, cols)
    xs, ys = _pair(where, "region.x", value["x"]), _pair(where, "region.y", value["y"])
    if xs[0] > xs[1] or ys[0] > ys[1]:
        raise ConfigError(f"{where}: region needs x0 <= x1 and y0 <= y1, got {shown(value)}")
    return Place("metres", xs, ys)


def _place(where: str, body: _Body) -> Place:
    given = [k for k in _WHERE if k in body]
    if len(given) != 1:
        raise ConfigError(
            f"{where}: give exactly one of cell: [row, col], point: [x, y] or region, "
            f"got {given or 'none'}"
        )
    key = given[0]
    if key == "cell":
        return Place("cell", _pair(where, "cell", body["cell"], integer=True))
    if key == "point":
        return Place("point", _pair(where, "point", body["point"]))
    return _region(where, body["region"])


def _condition(where: str, body: _Body) -> Condition:
    labels = _names(where, "label", body["label"], SET_NAMES) if "label" in body else ()
    decisions = (
        _names(where, "decision", body["decision"], tuple(DECISIONS)) if "decision" in body else ()
    )
    ranges = []
    for key, value in body.items():
        if key in _GRID_KEYS:
            continue
        if not isinstance(key, str) or (key != "occupancy" and ":" not in key):
            allowed = ", ".join(sorted(_GRID_KEYS))
            raise ConfigError(
                f"{where}: unknown key {shown(key)}; an expectation on the grid takes {allowed} "
                "and field ranges such as m:Hs: [0.5, 1]; a metric starts with metric:"
            )
        check_field(key, where)
        lo, hi = _pair(where, key, value)
        if lo > hi:
            raise ConfigError(
                f"{where}: {key} must be [min, max] with min <= max, got {shown(value)}"
            )
        ranges.append((key, lo, hi))
    if not (labels or decisions or ranges):
        raise ConfigError(
            f"{where}: say what the cells must show: label, decision, or a field range "
            "such as m:Hs: [0.5, 1]"
        )
    return Condition(labels, decisions, tuple(ranges))


def _count(where: str, body: _Body, place: Place) -> tuple[int | None, int | None] | None:
    if "count" not in body:
        return None
    if place.kind in {"cell", "point"}:
        raise ConfigError(f"{where}: count applies to a region, not to a {place.kind}")
    value = body["count"]
    if isinstance(value, int) and not isinstance(value, bool) and value >= 0:
        return value, value
    bounds = value if isinstance(value, Mapping) else {}
    ok = (
        bool(bounds)
        and set(bounds) <= {"min", "max"}
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in bounds.values())
    )
    if not ok:
        raise ConfigError(
            f"{where}: count must be a number of cells or {{min: n, max: m}} (either or both, "
            f"integers >= 0), got {shown(value)}"
        )
    return bounds.get("min"), bounds.get("max")


def _grid(where: str, body: _Body) -> GridExpectation:
    when, place = _when(where, body), _place(where, body)
    condition = _condition(where, body)
    count = _count(where, body, place)
    name = body.get("name") or f"{when}, {place}: {condition}"
    return GridExpectation(str(name), where, when, place, condition, count)


@overload
def _threshold(where: str, body: _Body, key: str, *, integer: Literal[True]) -> int | None: ...
@overload
def _threshold(
    where: str, body: _Body, key: str, *, integer: Literal[False] = False
) -> float | None: ...
def _threshold(where: str, body: _Body, key: str, *, integer: bool = False) -> float | None:
    if key not in body:
        return None
    kind = ValueType("integer") if integer else _NUMBER
    value = body[key]
    _checked(where, problem(key, value, kind, Bounds(low=0)))
    assert isinstance(value, int | float), "problem() accepted a number"
    return value


def _frames(where: str, body: _Body) -> FrameRange:
    frames = body.get("frames")
    try:
        if frames is not None and not isinstance(frames, str | int):
            raise ConfigError(frames)
        chosen = parse_frames(None if frames is None else str(frames))
        if chosen.last:  # a check's frames are known before the run is read: no 'last'
            raise ConfigError(frames)
        return chosen
    except ConfigError:
        raise ConfigError(
            f"{where}: frames must be 'A:B', 'A:', ':B' or N (frame indices, A < B), "
            f"got {shown(frames)}"
        ) from None


def _people_metric(where: str, body: _Body, metric: str) -> MetricExpectation:
    minimum, maximum = _threshold(where, body, "min"), _threshold(where, body, "max")
    if minimum is None and maximum is None:
        raise ConfigError(f"{where}: metric {metric} needs a threshold: min, max or both")
    return MetricExpectation(
        str(body.get("name") or _PEOPLE_NAMES[metric]), where, metric,
        frames=_frames(where, body),
        minimum=None if minimum is None else float(minimum),
        maximum=None if maximum is None else float(maximum),
    )  # fmt: skip


def _people(path: Path, value: object) -> PeopleSource:
    where = f"{path}: people"
    if not isinstance(value, Mapping):
        raise ConfigError(
            f"{where} must be a mapping ({', '.join(_PEOPLE_KEYS)}), got {shown(value)}"
        )
    unknown = set(value) - set(_PEOPLE_KEYS)
    if unknown:
        raise ConfigError(
            f"{where}: unknown key {shown(_first(unknown))}; it takes {', '.join(_PEOPLE_KEYS)}"
        )
    if "topic" in value and "csv" in value:
        raise ConfigError(f"{where}: give topic or csv, not both")
    texts: dict[str, str] = {}
    for key in ("topic", "csv", "frame"):
        text = value.get(key)
        if text is not None and not (isinstance(text, str) and text.strip() and "\0" not in text):
            raise ConfigError(f"{where}.{key} must be a non-empty string, got {shown(text)}")
        if text is not None:
            texts[key] = str(text)
    lengths: dict[str, float] = {}
    for key in ("radius", "control_offset", "clearance"):
        if key in value:
            length = value[key]
            _checked(
                where,
                problem(
                    f"people.{key}", length, _NUMBER,
                    Bounds(low=0.0, low_open=True, what="a finite length", unit="metres"),
                ),
            )  # fmt: skip
            assert isinstance(length, int | float), "problem() accepted a number"
            lengths[key] = float(length)
    return PeopleSource(
        topic=texts.get("topic"),
        csv=None if "csv" not in texts else path.parent / texts["csv"],
        frame=texts.get("frame"),
        **lengths,
    )


def _metric(where: str, body: _Body) -> MetricExpectation:
    metric = body["metric"]
    _checked(where, problem("metric", metric, ValueType("choice", choices=METRICS)))
    assert isinstance(metric, str), "problem() accepted a name"
    unknown = set(body) - _METRIC_KEYS[metric]
    if unknown:
        allowed = ", ".join(sorted(_METRIC_KEYS[metric]))
        raise ConfigError(
            f"{where}: unknown key {shown(_first(unknown))} for metric {metric}; it takes {allowed}"
        )
    if metric in PEOPLE_METRICS:
        return _people_metric(where, body, metric)
    if metric in {"precision", "recall"}:
        if "class" not in body:
            raise ConfigError(f"{where}: metric {metric} needs class: one of {', '.join(CLASSES)}")
        klass = _names(where, "class", body["class"], CLASSES)
        scope = _names(where, "cells", body.get("cells", "all"), CELL_SCOPES)
        minimum, maximum = _threshold(where, body, "min"), _threshold(where, body, "max")
        if minimum is None and maximum is None:
            raise ConfigError(f"{where}: metric {metric} needs a threshold: min, max or both")
        chosen = _frames(where, body)
        place = _region(where, body["region"]) if "region" in body else None
        name = body.get("name") or f"{metric} of {klass[0]} ({scope[0]} cells)"
        return MetricExpectation(
            str(name), where, metric, klass[0], scope[0], place, chosen,
            None if minimum is None else float(minimum),
            None if maximum is None else float(maximum),
        )  # fmt: skip
    agent = body.get("agent")
    if agent is not None and not isinstance(agent, str):
        raise ConfigError(
            f"{where}: agent must be a name from the ground truth, got {shown(agent)}"
        )
    max_frames = _threshold(where, body, "max_frames", integer=True)
    max_seconds = _threshold(where, body, "max_seconds")
    if max_frames is None and max_seconds is None:
        raise ConfigError(f"{where}: metric {metric} needs max_frames, max_seconds or both")
    name = body.get("name") or metric.replace("_", " ") + (f" of {agent}" if agent else "")
    return MetricExpectation(
        str(name), where, metric, agent=agent, max_frames=max_frames,
        max_seconds=None if max_seconds is None else float(max_seconds),
    )  # fmt: skip


def _read(path: Path) -> _Body:
    loaded = load_yaml_file(path, "expectation file")
    if not isinstance(loaded, Mapping):
        raise ConfigError(
            f"{path}: an expectation file is a mapping with expect: [...], got {shown(loaded)}"
        )
    unknown = set(loaded) - {"recording", "expect", "people"}
    if unknown:
        raise ConfigError(
            f"{path}: unknown key {shown(_first(unknown))}; the file takes expect (a list), "
            "recording (a path) and people (annotated people)"
        )
    return loaded


def load_expectations(path: Path) -> ExpectationFile:
    """The checked expectations of the YAML file at ``path``."""
    loaded = _read(path)
    items = loaded.get("expect")
    if not isinstance(items, list) or not items:
        raise ConfigError(
            f"{path}: expect must be a non-empty list of expectations, got {shown(items)}"
        )
    recording = loaded.get("recording")
    if recording is not None and not (
        isinstance(recording, str) and recording.strip() and "\0" not in recording
    ):
        raise ConfigError(f"{path}: recording must be a path, got {shown(recording)}")
    expectations: list[GridExpectation | MetricExpectation] = []
    for i, body in enumerate(items):
        where = f"{path}: expect[{i}]"
        if not isinstance(body, Mapping):
            raise ConfigError(f"{where}: an expectation is a mapping of keys, got {shown(body)}")
        name = body.get("name")
        if name is not None and not isinstance(name, str):
            raise ConfigError(f"{where}: name must be a string, got {shown(name)}")
        expectations.append(_metric(where, body) if "metric" in body else _grid(where, body))
    people = _people(path, loaded["people"]) if "people" in loaded else None
    if people is None and any(
        e.metric in PEOPLE_METRICS for e in expectations if isinstance(e, MetricExpectation)
    ):
        people = PeopleSource()
    return ExpectationFile(
        path,
        None if recording is None else path.parent / recording,
        tuple(expectations),
        people,
    )
