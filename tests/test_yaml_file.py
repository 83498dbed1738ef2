"""The one YAML loader of config, scenario and expectation files: one-line errors, and
lists over their limit refused as they are read."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from evlog import yaml_file
from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import ConfigError
from evlog.output.output_params import MOST_TRACKED
from evlog.yaml_file import load_yaml_file, parse_yaml

BAD = [
    pytest.param(
        b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
        "cannot read the thing (not UTF-8 text: byte 0x89 at offset 0)",
        id="binary",
    ),
    pytest.param(
        "name: caf\xe9\n".encode("latin-1"),
        "cannot read the thing (not UTF-8 text: byte 0xe9 at offset 9)",
        id="latin-1",
    ),
    pytest.param(
        b"time:\n  rate:\x00 1\n",
        r"not valid YAML: special characters are not allowed: '\x00' (line 2, column 8)",
        id="nul",
    ),
    pytest.param(
        b"time: [unclosed\n",
        "not valid YAML: while parsing a flow sequence, expected ',' or ']', but got "
        "'<stream end>' (line 2, column 1)",
        id="unclosed",
    ),
    pytest.param(
        b"time:\n  rate: 1\n  rate: 2\n",
        "not valid YAML: key 'rate' appears twice (line 3, column 3)",
        id="duplicate",
    ),
    pytest.param(
        b"a: 1\na: 2\n", "not valid YAML: key 'a' appears twice (line 2, column 1)", id="top"
    ),
    pytest.param(
        b"name: 2023-02-30\n",
        "not valid YAML: '2023-02-30' is no valid timestamp (day is out of range for month) "
        "(line 1, column 7)",
        id="date",
    ),
    pytest.param(
        b"rate: !!float fast\n",
        "not valid YAML: 'fast' is no valid float (could not convert string to float: 'fast') "
        "(line 1, column 7)",
        id="float-tag",
    ),
    pytest.param(b"on: !!bool maybe\n", "'maybe' is no valid bool", id="bool-tag"),
    pytest.param(
        b"a: 1\n---\nb: 2\n",
        "expected a single document in the stream, but found another document (line 2",
        id="two",
    ),
    pytest.param(
        b"a: " + b"[" * 3000 + b"]" * 3000, "not valid YAML: nested too deeply", id="deep"
    ),
    pytest.param(b"? [1, 2]\n: 3\n", "found unhashable key (line 1, column 3)", id="list-key"),
    pytest.param(b"a: *nothing\n", "found undefined alias 'nothing'", id="alias"),
    pytest.param(
        b"a: !!python/object:os.system x\n", "could not determine a constructor", id="tag"
    ),
]


@pytest.mark.parametrize(("content", "message"), BAD)
def test_bad_files_give_one_line_naming_file_and_place(
    tmp_path: Path, content: bytes, message: str
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(ConfigError) as caught:
        load_yaml_file(path, "thing")
    text = str(caught.value)
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "\n" not in text


def test_a_missing_file_and_a_folder(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"missing\.yaml: cannot read the thing \(No such file"):
        load_yaml_file(tmp_path / "missing.yaml", "thing")
    with pytest.raises(ConfigError, match=r": cannot read the thing \(Is a directory\)"):
        load_yaml_file(tmp_path, "thing")


def test_what_yaml_allows_still_loads(tmp_path: Path) -> None:
    path = tmp_path / "good.yaml"
    path.write_text(
        "base: &base {rate: 1, frames: 2}\n"
        "time:\n  <<: *base\n  rate: 3\n"  # a key may override one it merges
        "list: [*base, *base]\n"
        "when: 2023-02-28\n"
    )
    loaded = load_yaml_file(path, "thing")
    assert isinstance(loaded, dict)
    assert loaded["time"] == {"rate": 3, "frames": 2}
    assert loaded["list"] == [{"rate": 1, "frames": 2}] * 2
    assert str(loaded["when"]) == "2023-02-28"
    empty = tmp_path / "empty.yaml"
    empty.write_text("# nothing\n")
    assert load_yaml_file(empty, "thing") is None


def test_set_values_are_parsed_by_the_same_loader() -> None:
    assert parse_yaml("[[1, 2]]", "--set x") == [[1, 2]]
    with pytest.raises(ConfigError, match=r"^--set x: not valid YAML: key 'a' appears twice"):
        parse_yaml("{a: 1, a: 2}", "--set x")


def test_libyaml_parses_where_pyyaml_has_it() -> None:
    if not yaml.__with_libyaml__:
        pytest.skip("this PyYAML has no libyaml")
    assert issubclass(yaml_file._Loader, yaml.CSafeLoader)
    assert parse_yaml("a: [1, 2]\nb: {c: x}\n", "text") == {"a": [1, 2], "b": {"c": "x"}}


def _cells_file(tmp_path: Path, count: int, *, flow: bool) -> Path:
    if flow:
        body = "  cells: [" + ", ".join(f"[{i // 500}, {i % 500}]" for i in range(count)) + "]\n"
    else:
        body = "  cells:\n" + "".join(f"    - [{i // 500}, {i % 500}]\n" for i in range(count))
    path = tmp_path / "many.yaml"
    path.write_text("timeline:\n" + body)
    return path


@pytest.mark.parametrize("flow", [False, True])
@pytest.mark.parametrize("command", [["--print-config"], ["sample_data/paper.mcap", "-o", "{out}"]])
def test_a_config_of_too_many_timeline_cells_is_refused_as_it_is_read(
    tmp_path: Path, flow: bool, command: list[str]
) -> None:
    config = _cells_file(tmp_path, 250_000, flow=flow)
    args = [part.format(out=tmp_path / "run.mcap") for part in command]
    result = CliRunner().invoke(cli, ["process", *args, "--config", str(config)])
    assert result.exit_code == 2, result.output
    # refused while reading: the items past the limit were never counted
    assert result.stderr == (
        f"evlog: error: {config}: timeline.cells holds more than the 10,000 items it may hold\n"
    )
    assert not (tmp_path / "run.mcap").exists()


def test_a_list_over_its_limit_is_refused_from_anywhere_with_its_count() -> None:
    cells = [[0, i] for i in range(MOST_TRACKED + 1)]
    with pytest.raises(ConfigError, match=r"timeline\.cells holds 10,001 items, more than the "):
        load_config(overrides=[f"timeline.cells={cells}"])
    assert len(load_config(overrides=[f"timeline.cells={cells[:-1]}"]).timeline.cells) == 10_000
