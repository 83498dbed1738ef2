"""The configuration: defaults, file, --set, and the errors users see."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import pytest
import yaml
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import KEYS, RECORDS, defaults, json_schema, load_config, to_yaml
from evlog.errors import ConfigError, EvlogError
from evlog.evidence import EvidentialFilter, FilterParams
from evlog.settings import ValueType, check_record, collect, setting, settings_of
from tests.trees import at

SCHEMA_FILE = Path(__file__).resolve().parents[1] / "schemas" / "config.schema.json"


def test_defaults_are_the_papers_and_the_specs() -> None:
    config = load_config()
    assert (config.filter.gamma, config.filter.delta, config.filter.delta_t) == (0.4, 0.5, 6)
    assert (config.video.human, config.video.occupied, config.video.free) == (0.9, 0.9, 0.9)
    assert (config.audio.human, config.audio.cone, config.audio.min_energy) == (0.6, 20.0, 0.1)
    assert config.map.walls_exclude_humans is False


def test_file_then_set_overrides(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text("filter:\n  gamma: 0.2\n  delta: 0.6\naudio:\n  cone: 30\n")
    config = load_config(path, ["filter.gamma=0.1", "inputs.depth=/front/scan"])
    assert config.filter.gamma == 0.1  # --set wins over the file
    assert config.filter.delta == 0.6
    assert config.audio.cone == 30
    assert config.recording.topics == {"depth": "/front/scan"}


def test_print_config_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "printed.yaml"
    path.write_text(to_yaml(load_config(overrides=["timeline.cells=[[1, 2]]"]).tree))
    assert load_config(path).tree == load_config(overrides=["timeline.cells=[[1, 2]]"]).tree


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("filter.gama=0.2", r"unknown key 'filter\.gama'; did you mean 'filter\.gamma'\?"),
        ("fliter.gamma=0.2", r"did you mean 'filter\.gamma'"),
        ("filter.gamma=fast", r"filter\.gamma must be a number, got 'fast'"),
        ("filter.delta=1.5", r"filter\.delta must be in \[0, 1\], got 1\.5"),
        ("filter.decay=hourly", r"filter\.decay must be 'per_frame' or 'per_second', got 'hourly'"),
        ("video.free=-0.1", r"video\.free must be a mass in \[0, 1\], got -0\.1"),
        ("audio.cone=0", r"audio\.cone must be in \(0, 360\] degrees, got 0"),
        ("audio.cone=400", r"audio\.cone must be in \(0, 360\] degrees, got 400"),
        ("output.every=0", r"output\.every must be an integer >= 1, got 0"),
        (
            "output.compression=gzip",
            r"output\.compression must be one of 'zstd', 'lz4', 'none', got 'gzip'",
        ),
        ("grid.auto_margin=-1", r"grid\.auto_margin must be a finite length >= 0 metres, got -1"),
        ("grid.max_cells=0", r"grid\.max_cells must be an integer >= 1, got 0"),
        ("grid.max_cells=1e9", r"grid\.max_cells must be an integer"),
        ("video.nan_is=zero", r"video\.nan_is must be 'invalid' or 'no_return', got 'zero'"),
        ("timeline.cells=[[1]]", r"timeline\.cells\[0\] must be a pair \[a, b\] of integers"),
        ("timeline.cells=[[1, 2.5]]", r"timeline\.cells\[0\]\[1\] must be an integer, got 2\.5"),
        ("sync.tolerance=-1", r"sync\.tolerance must be a finite number >= 0"),
        ("filter.gamma", r"expected KEY=VALUE"),
    ],
)
def test_bad_settings_name_the_key_value_and_rule(setting: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as caught:
        load_config(overrides=[setting])
    assert str(caught.value).startswith(f"--set {setting}: ")


def test_a_zero_size_grid_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"grid\.size\[0\] must be a length > 0 metres, got 0"):
        load_config(overrides=["grid.resolution=0.1", "grid.size=[0, 5]", "grid.origin=[0, 0]"])


def test_bad_files_are_named(tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text("filter: [1, 2\n")
    with pytest.raises(ConfigError, match=r"broken\.yaml: not valid YAML"):
        load_config(broken)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("filters:\n  gamma: 1\n")
    with pytest.raises(ConfigError, match=r"unknown\.yaml: unknown key 'filters\.gamma'"):
        load_config(unknown)
    with pytest.raises(ConfigError, match=r"missing\.yaml: cannot read the config file"):
        load_config(tmp_path / "missing.yaml")


def test_every_key_has_a_default_of_its_type() -> None:
    assert load_config().tree == defaults()
    assert len({key.name for key in KEYS}) == len(KEYS)
    for key in KEYS:
        assert key.value_type.accepts(key.default), key.name
        assert key.problem(key.default) is None, key.name
        if key.value_type.kind == "number" and key.default is not None:
            assert type(key.default) in (int, float), key.name
        if key.value_type.kind in ("list", "tuple") and key.default is not None:
            assert isinstance(key.default, list), key.name  # plain YAML data
    # the records built from the defaults are the records' own defaults
    config = load_config()
    for name in ("video", "audio", "map", "filter", "output", "timeline", "grid"):
        record = getattr(config, name)
        assert record == type(record)(), name


def test_the_type_check_of_defaults_can_fail() -> None:
    @dataclass(frozen=True)
    class Wrong:
        rate: float = field(default="fast", metadata=setting("x.rate", "a rate"))  # type: ignore[assignment]

    @dataclass(frozen=True)
    class Outside:
        mass: float = field(default=2.0, metadata=setting("x.mass", "a mass", low=0, high=1))

    for record in (Wrong, Outside):
        with pytest.raises(TypeError, match="its default breaks its rule"):
            settings_of(record)


def test_the_evidential_filters_defaults_are_filter_params() -> None:
    assert EvidentialFilter((1, 1)).params == FilterParams()
    assert load_config().filter == FilterParams()


@dataclass(frozen=True, slots=True)
class _FilterPlus(FilterParams):
    """FilterParams with one more setting, as a newcomer would add it."""

    beta: float = field(
        default=0.25, metadata=setting("filter.beta", "a new rate", low=0.0, high=1.0)
    )


@dataclass(frozen=True, slots=True)
class _Extra:
    """A new section, of every type a setting may have."""

    speed: float = field(
        default=1.5, metadata=setting("extra.speed", "how fast", low=0.0, low_open=True, unit="m/s")
    )
    mode: Literal["slow", "fast"] = field(default="slow", metadata=setting("extra.mode", "how"))
    corner: tuple[float, float] | None = field(
        default=None, metadata=setting("extra.corner", "where")
    )
    tags: tuple[str, ...] = field(default=("a",), metadata=setting("extra.tags", "names"))
    spots: tuple[tuple[int, int], ...] = field(
        default=(), metadata=setting("extra.spots", "cells", low=0)
    )
    rounds: int = field(default=3, metadata=setting("extra.rounds", "how often", low=1))
    verbose: bool = field(default=False, metadata=setting("extra.verbose", "talk"))
    name: str | None = field(default=None, metadata=setting("extra.name", "a name"))

    def __post_init__(self) -> None:
        check_record(self, ConfigError)


def test_a_new_field_appears_in_keys_print_config_and_schema() -> None:
    records = [_FilterPlus if r is FilterParams else r for r in RECORDS] + [_Extra]
    keys = collect(records)
    names = [key.name for key in keys]
    assert names[: len(KEYS) + 1] == [
        *[key.name for key in KEYS if key.section in ("inputs", "grid", "video", "audio", "map")],
        "filter.gamma",
        "filter.delta",
        "filter.delta_t",
        "filter.decay",
        "filter.beta",
        *[key.name for key in KEYS if key.section in ("sync", "output", "timeline")],
    ]
    assert names[len(KEYS) + 1 :] == [f"extra.{f}" for f in _Extra.__dataclass_fields__]
    tree = defaults(keys)
    assert tree["filter"]["beta"] == 0.25
    assert tree["extra"] == {
        "speed": 1.5,
        "mode": "slow",
        "corner": None,
        "tags": ["a"],
        "spots": [],
        "rounds": 3,
        "verbose": False,
        "name": None,
    }
    printed = to_yaml(tree, keys)
    assert "  decay: per_second  # what gamma and delta_t count\n  beta: 0.25  # a new rate\n" in (
        printed
    )
    assert printed.endswith(
        "extra:\n  speed: 1.5  # how fast\n  mode: slow  # how\n  corner: null  # where\n"
        "  tags: [a]  # names\n  spots: []  # cells\n  rounds: 3  # how often\n"
        "  verbose: false  # talk\n  name: null  # a name\n"
    )
    assert yaml.safe_load(printed) == tree
    schema = json_schema(keys)["properties"]
    assert at(schema, "filter", "properties", "beta") == {
        "type": "number",
        "minimum": 0.0,
        "maximum": 1.0,
        "default": 0.25,
        "description": "a new rate",
    }
    extra = at(schema, "extra", "properties")
    assert at(extra, "speed") == {
        "type": "number",
        "exclusiveMinimum": 0.0,
        "default": 1.5,
        "description": "how fast",
    }
    assert at(extra, "mode", "enum") == ["slow", "fast"]
    assert at(extra, "corner", "anyOf") == [
        {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        {"type": "null"},
    ]
    assert at(extra, "tags", "items") == {"type": "string"}
    assert at(extra, "spots", "items", "items") == {"type": "integer", "minimum": 0}
    assert at(extra, "rounds", "minimum") == 1
    assert at(extra, "verbose", "type") == "boolean"


def test_a_new_fields_value_is_checked_by_the_record() -> None:
    with pytest.raises(EvlogError, match=r"^filter\.beta must be in \[0, 1\], got 1\.5$"):
        _FilterPlus(beta=1.5)
    with pytest.raises(ConfigError, match=r"^extra\.spots\[0\]\[1\] must be >= 0, got -1$"):
        _Extra(spots=((1, -1),))
    with pytest.raises(ConfigError, match=r"^extra\.mode must be 'slow' or 'fast', got 'x'$"):
        _Extra(mode="x")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^extra\.speed must be > 0 m/s, got 0"):
        _Extra(speed=0)


def test_types_come_from_the_annotations() -> None:
    kinds = {key.name: key.value_type for key in KEYS}
    assert kinds["filter.decay"] == ValueType("choice", choices=("per_frame", "per_second"))
    assert kinds["grid.size"] == ValueType(
        "tuple", nullable=True, item=ValueType("number"), length=2
    )
    assert kinds["timeline.cells"].item == ValueType("tuple", item=ValueType("integer"), length=2)
    assert kinds["inputs.detection_classes"] == ValueType("list", item=ValueType("string"))
    assert kinds["inputs.depth"] == ValueType("string", nullable=True)
    with pytest.raises(TypeError, match="a setting's type must be"):
        ValueType.of(dict[str, int])


def test_the_shipped_json_schema_is_up_to_date() -> None:
    shipped = json.loads(SCHEMA_FILE.read_text())
    assert shipped == json_schema(), (
        "schemas/config.schema.json is stale: regenerate it with "
        "python -c 'import json; from evlog.config import json_schema; "
        "print(json.dumps(json_schema(), indent=2))' > schemas/config.schema.json"
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--set", "filter.gamma=-1"], "--set filter.gamma=-1: filter.gamma must be >= 0, got -1"),
        (
            ["--set", "grid.resolution=0"],
            "--set grid.resolution=0: grid.resolution must be > 0 metres, got 0",
        ),
        (
            ["--set", "filter.decay=hourly"],
            (
                "--set filter.decay=hourly: filter.decay must be 'per_frame' or 'per_second', "
                "got 'hourly' (what gamma and delta_t count)"
            ),
        ),
        (
            ["--cell", "3,4", "--cell", "-1,3"],
            "--cell 3,4 --cell -1,3: timeline.cells[1][0] must be a cell index >= 0, got -1",
        ),
        (
            ["--point", "nan,3"],
            "--point nan,3: timeline.points[0][0] must be a finite number, got nan",
        ),
    ],
)
def test_the_command_line_says_which_option_gave_a_bad_value(
    recordings: dict[str, Path], tmp_path: Path, options: list[str], message: str
) -> None:
    run = tmp_path / "run.mcap"
    result = CliRunner().invoke(cli, ["process", str(recordings["mcap"]), "-o", str(run), *options])
    assert result.exit_code == 2
    assert result.output == f"evlog: error: {message}\n"
    assert not run.exists()


def test_errors_say_where_the_value_came_from(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text("filter:\n  gamma: -1\n")
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    assert str(caught.value) == f"{path}: filter.gamma must be >= 0, got -1"
    with pytest.raises(ConfigError) as caught:
        load_config(base={"filter": {"delta": 2}}, base_name="run.mcap metadata")
    assert str(caught.value) == "run.mcap metadata: filter.delta must be in [0, 1], got 2"
    # a rule across keys names every place that gave one of them
    path.write_text("inputs:\n  cloud:\n    min_height: 2.0\n")
    with pytest.raises(ConfigError) as caught:
        load_config(path, ["filter.gamma=0.3", "inputs.cloud.max_height=1.0"])
    assert str(caught.value).startswith(
        f"{path}, --set inputs.cloud.max_height=1.0: inputs.cloud.max_height must be above "
        "inputs.cloud.min_height (2.0), got 1.0"
    )


def test_the_mathematics_knows_no_config_nor_yaml_files() -> None:
    """evlog.evidence, all of it, sits on evlog.settings (pure), never on the config layer."""
    code = "import sys\nfrom evlog.evidence import *\nprint(sorted(m for m in sys.modules))"
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert "'evlog.settings'" in loaded
    for layer in ("config", "yaml_file", "recording", "sensors", "output", "cli", "simulate"):
        assert f"'evlog.{layer}" not in loaded, loaded
