"""Every configuration key is validated: type, range, spelling; files and --set too.

``tests/test_config.py`` has the hand-picked messages; this module goes over
:data:`~evlog.config.KEYS` systematically (types and bounds as the records' fields
declare them), so that a key added later cannot slip through unchecked.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml

from evlog.config import KEYS, RECORDS, load_config
from evlog.errors import ConfigError, EvlogError
from evlog.pipeline import process_recording
from evlog.settings import Bounds, Setting, ValueType, settings_of

GRID = {"grid.resolution": "0.1", "grid.size": "[5, 5]", "grid.origin": "[0, 0]"}
"""The grid keys go together: a test of one sets the other two."""


def overrides(key: str, value: str) -> list[str]:
    others = [f"{k}={v}" for k, v in GRID.items() if k != key] if key in GRID else []
    return [*others, f"{key}={value}"]


def valid(value_type: ValueType) -> object:
    """A value of ``value_type`` (for the items of a list or pair)."""
    samples: dict[str, object] = {"number": 1.0, "integer": 1, "boolean": True, "string": "a"}
    if value_type.kind in samples:
        return samples[value_type.kind]
    if value_type.kind == "choice":
        return value_type.choices[0]
    assert value_type.item is not None
    return [valid(value_type.item)] * max(value_type.length, 1)


def wrong(value_type: ValueType) -> object:
    """A value that is not of ``value_type``."""
    samples: dict[str, object] = {
        "number": "fast",
        "integer": 1.5,
        "boolean": "yes",
        "string": [1, 2],
        "choice": 42,
    }
    if value_type.kind in samples:
        return samples[value_type.kind]
    assert value_type.item is not None
    if value_type.kind == "tuple":  # one item short
        return [valid(value_type.item)] * (value_type.length - 1)
    return [wrong(value_type.item)]


def _first_wrong(value_type: ValueType, value: object, path: str = "") -> tuple[ValueType, str]:
    """The type that ``value`` breaks and where: the value's, or its first wrong item's."""
    item = value_type.item
    if (
        item is not None
        and isinstance(value, list)
        and (value_type.kind == "list" or len(value) == value_type.length)
    ):
        for index, element in enumerate(value):
            if not item.accepts(element):
                return _first_wrong(item, element, f"{path}[{index}]")
    return value_type, path


def flow(value: object) -> str:
    """``value`` as a --set value (YAML flow style)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


@pytest.mark.parametrize("key", KEYS, ids=lambda k: k.name)
def test_every_key_refuses_a_wrong_type_naming_key_and_value(key: Setting) -> None:
    value = flow(wrong(key.value_type))
    with pytest.raises(ConfigError) as caught:
        load_config(overrides=overrides(key.name, value))
    message = str(caught.value)
    assert message.startswith(f"--set {key.name}={value}: {key.name}")
    # the value's own type is named, or its first wrong item's: timeline.cells[0]
    item, path = _first_wrong(key.value_type, yaml.safe_load(value))
    assert f"{key.name}{path} must be {item.describe()}, got " in message
    assert message.endswith(f" ({key.doc})")


@pytest.mark.parametrize("key", KEYS, ids=lambda k: k.name)
def test_every_key_has_a_did_you_mean(key: Setting) -> None:
    section, name = key.name.rsplit(".", 1)
    typo = f"{section}.{name[:-1]}"
    with pytest.raises(ConfigError, match=rf"unknown key '{re.escape(typo)}'; did you mean"):
        load_config(overrides=[f"{typo}=1"])


NUMBERS = [k for k in KEYS if k.value_type.kind == "number"]

INFINITY_MEANS_NEVER = {"filter.gamma", "filter.delta_t", "sync.max_gap", "sync.max_speed"}
"""Number keys where .inf is meaningful: forget everything at once, never static,
never a gap, never a jump. Every other number key refuses it (docs/robustness.md says so)."""


def test_the_keys_that_take_infinity_are_the_documented_ones() -> None:
    takes_infinity = {k.name for k in KEYS if k.bounds is not None and not k.bounds.finite}
    assert takes_infinity == INFINITY_MEANS_NEVER


@pytest.mark.parametrize("key", NUMBERS, ids=lambda k: k.name)
def test_no_number_key_takes_nan(key: Setting) -> None:
    with pytest.raises(ConfigError, match=rf"{re.escape(key.name)} must be .*got nan"):
        load_config(overrides=overrides(key.name, ".nan"))


@pytest.mark.parametrize("key", NUMBERS, ids=lambda k: k.name)
def test_infinity_only_where_it_means_something(key: Setting) -> None:
    if key.name in INFINITY_MEANS_NEVER:
        load_config(overrides=overrides(key.name, ".inf"))
        return
    with pytest.raises(ConfigError, match=re.escape(key.name)):
        load_config(overrides=overrides(key.name, ".inf"))


def _leaf(value_type: ValueType) -> ValueType:
    while value_type.item is not None:
        value_type = value_type.item
    return value_type


def _inside(bounds: Bounds, integer: bool) -> float:
    """A number well within ``bounds``."""
    if bounds.low is not None and bounds.high is not None:
        middle = (bounds.low + bounds.high) / 2
        return int(middle) if integer else middle
    if bounds.low is not None:
        return bounds.low + 1
    return 0 if bounds.high is None else bounds.high - 1


def _edges(bounds: Bounds, integer: bool) -> list[tuple[float, bool]]:
    """Numbers at and just beyond each end of ``bounds``: (number, allowed)."""
    step = 1 if integer else 1e-6
    edges: list[tuple[float, bool]] = []
    if bounds.low is not None:
        edges += [(bounds.low, not bounds.low_open), (bounds.low - step, False)]
    if bounds.high is not None:
        edges += [(bounds.high, not bounds.high_open), (bounds.high + step, False)]
    return edges


def _holding(value_type: ValueType, number: float, inside: float) -> object:
    """A value of ``value_type`` whose first number is ``number``, the others ``inside``."""
    if value_type.item is None:
        return number
    first = _holding(value_type.item, number, inside)
    rest = _holding(value_type.item, inside, inside)
    return [first] + [rest] * (max(value_type.length, 1) - 1)


BOUNDED = [
    (key, number, allowed)
    for key in KEYS
    if key.bounds is not None
    for number, allowed in _edges(key.bounds, _leaf(key.value_type).kind == "integer")
]


@pytest.mark.parametrize(
    ("key", "number", "allowed"),
    BOUNDED,
    ids=[f"{k.name}={n!r}" for k, n, _ in BOUNDED],
)
def test_every_range_is_enforced_at_its_ends(key: Setting, number: float, allowed: bool) -> None:
    """Each declared bound: the end itself (when closed) passes, just beyond it fails,
    from --set naming the key (with the index of the item) and the value."""
    assert key.bounds is not None
    inside = _inside(key.bounds, _leaf(key.value_type).kind == "integer")
    value = flow(_holding(key.value_type, number, inside))
    if allowed:
        load_config(overrides=overrides(key.name, value))
        return
    with pytest.raises(ConfigError) as caught:
        load_config(overrides=overrides(key.name, value))
    message = str(caught.value)
    assert message.startswith(f"--set {key.name}={value}: {key.name}")
    assert f"must be {key.bounds.describe()}, got " in message


RECORD_BOUNDS = [
    (record, key, number)
    for record in RECORDS
    for key in settings_of(record)
    if key.bounds is not None
    for number, allowed in _edges(key.bounds, _leaf(key.value_type).kind == "integer")
    if not allowed
]


@pytest.mark.parametrize(
    ("record", "key", "number"),
    RECORD_BOUNDS,
    ids=[f"{r.__name__}.{k.attribute}={n!r}" for r, k, n in RECORD_BOUNDS],
)
def test_records_built_directly_enforce_the_same_ranges(
    record: type, key: Setting, number: float
) -> None:
    assert key.bounds is not None
    inside = _inside(key.bounds, _leaf(key.value_type).kind == "integer")
    value = key.value_type.typed(_holding(key.value_type, number, inside))
    with pytest.raises(EvlogError, match=rf"^{re.escape(key.name)}.* must be .*, got "):
        record(**{key.attribute: value})


@pytest.mark.parametrize("record", RECORDS, ids=lambda r: r.__name__)
def test_records_built_directly_refuse_wrong_types(record: type) -> None:
    for key in settings_of(record):
        with pytest.raises(EvlogError, match=rf"^{re.escape(key.name)}(\[\d+\])* must be "):
            record(**{key.attribute: wrong(key.value_type)})


@pytest.mark.parametrize("key", ["video.human", "video.occupied", "video.free", "audio.human"])
@pytest.mark.parametrize("value", ["-0.1", "1.01", "2"])
def test_masses_outside_0_1(key: str, value: str) -> None:
    with pytest.raises(ConfigError, match=rf"{re.escape(key)} must be a mass in \[0, 1\]"):
        load_config(overrides=[f"{key}={value}"])


@pytest.mark.parametrize("key", ["video.human", "video.occupied", "video.free", "audio.human"])
@pytest.mark.parametrize("value", ["0", "1"])
def test_masses_at_the_ends_are_fine(key: str, value: str) -> None:
    load_config(overrides=[f"{key}={value}"])


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("grid.resolution=0", r"grid\.resolution must be > 0 metres, got 0"),
        ("grid.resolution=-0.1", r"grid\.resolution must be > 0"),
        ("grid.size=[5, 0]", r"grid\.size\[1\] must be a length > 0 metres, got 0$"),
        ("grid.size=[0, 0]", r"grid\.size\[0\] must be a length > 0 metres"),
        ("grid.size=[-5, 5]", r"grid\.size\[0\] must be a length > 0 metres, got -5"),
        ("grid.origin=[.nan, 0]", r"grid\.origin\[0\] must be a finite number, got nan"),
        ("grid.origin=[0, .inf]", r"grid\.origin\[1\] must be a finite number, got inf"),
    ],
)
def test_zero_size_and_non_finite_grids(setting: str, message: str) -> None:
    key, value = setting.split("=", maxsplit=1)
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(overrides=overrides(key, value))
    assert str(caught.value).startswith(f"--set {setting}: ")


@pytest.mark.parametrize("cone", ["0", "-10", "360.5", "1000", ".inf"])
def test_a_cone_of_0_or_over_360_degrees(cone: str) -> None:
    with pytest.raises(ConfigError, match=r"audio\.cone must be in \(0, 360\] degrees"):
        load_config(overrides=[f"audio.cone={cone}"])


@pytest.mark.parametrize("cone", ["0.1", "360"])
def test_cones_inside_the_range(cone: str) -> None:
    assert load_config(overrides=[f"audio.cone={cone}"]).audio.cone == float(cone)


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "timeline.points=[[.nan, 0]]",
            r"timeline\.points\[0\]\[0\] must be a finite number, got nan",
        ),
        ("timeline.points=[[1, .inf]]", r"timeline\.points\[0\]\[1\] must be a finite number"),
        (
            "timeline.cells=[[-1, 3]]",
            r"timeline\.cells\[0\]\[0\] must be a cell index >= 0, got -1",
        ),
        (
            "timeline.cells=[[1, 2], [3, -4]]",
            r"timeline\.cells\[1\]\[1\] must be a cell index >= 0",
        ),
        ("output.every=-3", r"output\.every must be an integer >= 1, got -3"),
        (
            "output.chunk_size=10",
            r"output\.chunk_size must be in \[1024, 1073741824\] bytes, got 10",
        ),
        ("inputs.depth_image_rows=0", r"inputs\.depth_image_rows must be an integer >= 1, got 0"),
        ("audio.min_energy=1.5", r"audio\.min_energy must be in \[0, 1\]"),
        ("audio.hark_power_full=0", r"audio\.hark_power_full must be a finite number > 0"),
        ("video.max_range=0", r"video\.max_range must be a finite length > 0"),
        ("audio.max_range=-1", r"audio\.max_range must be a finite length > 0"),
        ("filter.gamma=-0.1", r"filter\.gamma must be >= 0"),
        ("filter.delta_t=-1", r"filter\.delta_t must be >= 0"),
        ("sync.reorder_window=-1", r"sync\.reorder_window must be a finite number >= 0"),
        ("sync.pose_timeout=.inf", r"sync\.pose_timeout must be a finite number >= 0"),
        ("sync.max_gap=0", r"sync\.max_gap must be a number > 0 \(\.inf: no limit\), got 0"),
        ("sync.max_speed=-1", r"sync\.max_speed must be a number > 0"),
        ("map.walls_exclude_humans=1", r"map\.walls_exclude_humans must be true or false"),
        ("inputs.detection_classes=[1]", r"inputs\.detection_classes\[0\] must be a string, got 1"),
        ("inputs.detection_classes=person", r"inputs\.detection_classes must be a list of strings"),
    ],
)
def test_ranges_of_the_other_keys(setting: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(overrides=[setting])
    assert str(caught.value).startswith(f"--set {setting}: ")


def test_a_timeline_cell_outside_the_grid_is_refused_when_the_grid_is_known(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    config = load_config(overrides=["timeline.cells=[[50, 0]]"])
    with pytest.raises(ConfigError, match=r"timeline cell \(50, 0\) is outside the 50 x 50 grid"):
        process_recording(recordings["mcap"], tmp_path / "run.mcap", config)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "filter:\n  gamma: 0.2\n  gamma: 0.3\n",
            r"key 'gamma' appears twice \(line 3, column 3\)",
        ),
        ("filter:\n  gamma: 0.2\nfilter:\n  delta: 0.1\n", r"key 'filter' appears twice"),
        ("filter: [1, 2\n", r"not valid YAML: .*\(line 2, column 1\)"),
        ("- 1\n- 2\n", r"a config file must be a mapping of sections, got \[1, 2\]"),
        ("filter: 3\n", r"section 'filter' must be a mapping, got 3"),
        ("filters:\n  gamma: 1\n", r"unknown key 'filters\.gamma'; did you mean 'filter\.gamma'"),
        ("filter:\n  gamma: fast\n", r"filter\.gamma must be a number, got 'fast'"),
    ],
)
def test_bad_config_files_say_where(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(path)
    assert str(caught.value).startswith(f"{path}: ")
    assert "\n" not in str(caught.value)  # one line on stderr


def test_a_config_file_that_is_no_text(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(ConfigError, match=r"evlog\.yaml: cannot read the config file \(not UTF-8"):
        load_config(path)


def test_an_empty_config_file_is_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text("# nothing set\n")
    assert load_config(path).tree == load_config().tree


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("filter.gamma", r"expected KEY=VALUE"),
        ("=0.2", r"expected KEY=VALUE"),
        ("filter.gamma=[1", r"^--set filter\.gamma=\[1: not valid YAML: .*\(line 1, column 3\)$"),
        (
            "timeline.cells={a: 1, a: 2}",
            r"not valid YAML: key 'a' appears twice \(line 1, column 8\)",
        ),
        ("filter.gamma=", r"filter\.gamma must be a number, got None"),
        ("filter=1", r"unknown key 'filter'"),
    ],
)
def test_bad_set_options(setting: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(overrides=[setting])
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(
    ("setting", "key", "value"),
    [
        ("filter.gamma=1e6", "gamma", 1e6),
        ("filter.gamma=2.5E-3", "gamma", 2.5e-3),
        ("sync.max_gap=inf", "max_gap_s", math.inf),
        ("sync.max_speed=Infinity", "max_speed_mps", math.inf),
        ("filter.delta_t=+inf", "delta_t", math.inf),
    ],
)
def test_set_reads_exponents_and_infinity_as_numbers(setting: str, key: str, value: float) -> None:
    # PyYAML (YAML 1.1) reads 1e6 and inf as text; on the command line they are numbers
    config = load_config(overrides=[setting])
    section = config.filter if setting.startswith("filter") else config.recording
    assert getattr(section, key) == value


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("video.free=inf", r"video\.free must be a mass in \[0, 1\], got inf"),
        ("output.every=1e6x", r"output\.every must be an integer"),
    ],
)
def test_set_numbers_still_meet_their_key_s_rule(setting: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_config(overrides=[setting])


MAP = "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
"""A map.yaml whose keys are fine (its image may not be)."""


@pytest.mark.parametrize(
    ("map_yaml", "files", "message"),
    [
        (None, {}, r"not a readable map\.yaml"),
        ("image: m.pgm\nresolution: 0.1\n", {}, r"map\.yaml lacks origin"),
        (MAP, {}, r"m\.pgm: cannot read the map image"),
        (MAP.replace("0.1", "x"), {}, r"resolution must be a number > 0, got 'x'"),
        (MAP.replace("[0, 0, 0]", "[0, .nan, 0]"), {}, r"origin must be \[x, y, yaw\] numbers"),
        (MAP + "negate: 2\n", {}, r"negate must be 0 or 1"),
        (MAP + "occupied_thresh: 1.5\n", {}, r"occupied_thresh must be in \[0, 1\]"),
        (MAP, {"m.pgm": b"P5\n4 4\n255\n\x00"}, r"damaged PGM image"),
        (MAP, {"m.pgm": b"\x89PNG"}, r"not a PGM image"),
    ],
)
def test_bad_map_yaml_files_are_named(
    recordings: dict[str, Path],
    tmp_path: Path,
    map_yaml: str | None,
    files: dict[str, bytes],
    message: str,
) -> None:
    path = tmp_path / "map.yaml"
    if map_yaml is not None:
        path.write_text(map_yaml)
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    config = load_config(overrides=[f"grid.map_yaml={path}"])
    with pytest.raises(EvlogError, match=message):
        process_recording(recordings["mcap"], tmp_path / "run.mcap", config)
    assert not (tmp_path / "run.mcap").exists()
