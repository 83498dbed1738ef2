"""The ``inputs.cloud.*`` keys: nested in the file, dotted in --set, checked, printed."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import changed_keys, defaults, json_schema, load_config, to_yaml
from evlog.errors import ConfigError
from evlog.recording.point_cloud import CloudOptions
from tests.trees import at


def test_the_defaults_are_the_documented_ones() -> None:
    assert load_config().recording.cloud == CloudOptions(0.1, 1.8, 0.25, 0.1, 30.0)
    assert defaults()["inputs"]["cloud"] == {
        "min_height": 0.1,
        "max_height": 1.8,
        "angle_increment": 0.25,
        "range_min": 0.1,
        "range_max": 30.0,
    }


def test_a_file_nests_them_and_set_dots_them(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text("inputs:\n  cloud:\n    min_height: 0.3\n    angle_increment: 1.0\n")
    config = load_config(path, ["inputs.cloud.max_height=1.2"])
    assert config.recording.cloud == CloudOptions(0.3, 1.2, 1.0, 0.1, 30.0)
    assert at(config.tree, "inputs", "cloud", "max_height") == 1.2
    assert changed_keys(defaults(), config.tree) == {
        "inputs.cloud.min_height": (0.1, 0.3),
        "inputs.cloud.max_height": (1.8, 1.2),
        "inputs.cloud.angle_increment": (0.25, 1.0),
    }


def test_print_config_nests_them_and_reads_back(tmp_path: Path) -> None:
    config = load_config(overrides=["inputs.cloud.range_max=12"])
    text = to_yaml(config.tree)
    assert "  cloud:\n    min_height: 0.1  # " in text
    assert "    range_max: 12  # " in text
    assert text.index("  cloud:") < text.index("grid:")
    path = tmp_path / "printed.yaml"
    path.write_text(text)
    assert load_config(path).tree == config.tree
    schema = at(json_schema(), "properties", "inputs", "properties", "cloud")
    assert at(schema, "properties", "angle_increment", "default") == 0.25
    assert at(schema, "additionalProperties") is False


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("inputs.cloud.min_height=2.0", "inputs.cloud.max_height must be above"),
        ("inputs.cloud.angle_increment=0", r"inputs.cloud.angle_increment must be in (0, 10]"),
        ("inputs.cloud.angle_increment=20", r"inputs.cloud.angle_increment must be in (0, 10]"),
        ("inputs.cloud.range_min=-1", "inputs.cloud.range_min must be a finite number >= 0"),
        ("inputs.cloud.range_max=0.05", "inputs.cloud.range_max must be finite metres above"),
        ("inputs.cloud.max_height=high", "inputs.cloud.max_height must be a number, got 'high'"),
        ("inputs.cloud.height=1", "unknown key 'inputs.cloud.height'"),
        ("inputs.cloud=1", "unknown key 'inputs.cloud'"),
    ],
)
def test_bad_values_name_key_value_and_rule(setting: str, message: str) -> None:
    with pytest.raises(ConfigError) as caught:
        load_config(overrides=[setting])
    assert message in str(caught.value)


def test_a_bad_value_exits_2_on_one_line(recordings: dict[str, Path], tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli,
        [
            "process",
            str(recordings["mcap"]),
            "-o",
            str(tmp_path / "o.mcap"),
            "--set",
            "inputs.cloud.angle_increment=0",
        ],
    )
    assert result.exit_code == 2
    assert result.output == (
        "evlog: error: --set inputs.cloud.angle_increment=0: "
        "inputs.cloud.angle_increment must be in (0, 10] degrees, got 0\n"
    )
    assert "Traceback" not in result.output


def test_an_unknown_key_in_the_nested_section(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"
    path.write_text("inputs:\n  cloud:\n    max_heigth: 1.0\n")
    with pytest.raises(ConfigError, match=r"unknown key 'inputs.cloud.max_heigth'; did you mean"):
        load_config(path)
