"""Replay finds the run's recording where the run says it was.

In order: ``--input``, the path as given when the run was made (relative to the
current folder), its absolute path, then the file beside the run; each candidate's
SHA-256 is checked. Runs whose metadata names the file only still work.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.errors import RecordingError
from evlog.ros.digest import file_digest
from evlog.runs.run_reader import find_run_input, read_run_info

CONE = ["--set", "audio.cone=30"]


@pytest.fixture
def layout(recordings: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``data/paper.mcap`` processed from ``tmp_path`` into ``out/run.mcap``."""
    (tmp_path / "data").mkdir()
    shutil.copy(recordings["mcap"], tmp_path / "data" / "paper.mcap")
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli, ["process", "data/paper.mcap", "-o", "out/run.mcap"])
    assert result.exit_code == 0, result.output
    return tmp_path


def _replay(run: str, *extra: str) -> tuple[int, str]:
    result = CliRunner().invoke(cli, ["replay", run, *CONE, *extra])
    return result.exit_code, result.output


def test_the_metadata_holds_the_path_as_given_and_absolute(layout: Path) -> None:
    (record,) = read_run_info(Path("out/run.mcap")).inputs
    assert record["name"] == "paper.mcap"
    assert record["path"] == "data/paper.mcap"
    assert record["absolute"] == str(layout / "data" / "paper.mcap")
    assert record["sha256"] == file_digest(layout / "data" / "paper.mcap")


def test_a_run_in_another_folder_finds_its_recording(layout: Path) -> None:
    code, output = _replay("out/run.mcap")  # nothing beside the run
    assert code == 0, output
    assert "from the original recording" in output


def test_from_another_folder_the_absolute_path_is_used(
    layout: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    elsewhere = layout / "elsewhere"
    (elsewhere / "data").mkdir(parents=True)
    (elsewhere / "data" / "paper.mcap").write_bytes(b"another recording")
    monkeypatch.chdir(elsewhere)  # data/paper.mcap here is another file
    info = read_run_info(layout / "out" / "run.mcap")
    found, notes = find_run_input(info, needed_for="x", option="--input")
    assert found == layout / "data" / "paper.mcap"
    assert notes == ["data/paper.mcap: another recording than the run's input (SHA-256 differs)"]
    code, output = _replay(str(layout / "out" / "run.mcap"))
    assert code == 0, output


def test_a_moved_recording_is_found_beside_the_run(layout: Path) -> None:
    os.replace(layout / "data" / "paper.mcap", layout / "out" / "paper.mcap")
    info = read_run_info(Path("out/run.mcap"))
    found, _ = find_run_input(info, needed_for="x", option="--input")
    assert found == Path("out/paper.mcap")
    code, output = _replay("out/run.mcap")
    assert code == 0, output


def test_input_comes_first_and_is_checked(layout: Path, recordings: dict[str, Path]) -> None:
    code, output = _replay("out/run.mcap", "--input", str(recordings["ros1"]))
    assert code != 0
    assert "is not that of the run's input 'paper.mcap'" in output
    shutil.copy(layout / "data" / "paper.mcap", layout / "copy.mcap")
    info = read_run_info(Path("out/run.mcap"))
    found, _ = find_run_input(info, Path("copy.mcap"), needed_for="x", option="--input")
    assert found == Path("copy.mcap")


def test_nowhere_names_every_place_tried(layout: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (layout / "data" / "paper.mcap").unlink()
    code, output = _replay("out/run.mcap")
    assert code == 1  # a RecordingError
    assert "not found at data/paper.mcap, out/paper.mcap; give it with --input" in output
    (layout / "elsewhere").mkdir()
    monkeypatch.chdir(layout / "elsewhere")
    code, output = _replay(str(layout / "out" / "run.mcap"))
    places = ["data/paper.mcap", str(layout / "data" / "paper.mcap"), str(layout / "out")]
    assert f"not found at {places[0]}, {places[1]}, {places[2]}/paper.mcap;" in output


def test_a_run_naming_its_input_only_still_works(layout: Path) -> None:
    """Runs made before the paths were stored: ``{"name", "sha256"}``, beside the run."""
    info = read_run_info(Path("out/run.mcap"))
    old = dataclasses.replace(info, inputs=[{k: info.inputs[0][k] for k in ("name", "sha256")}])
    with pytest.raises(RecordingError, match=r"not found at out/paper\.mcap; give it"):
        find_run_input(old, needed_for="x", option="--input")
    shutil.copy(layout / "data" / "paper.mcap", layout / "out" / "paper.mcap")
    found, _ = find_run_input(old, needed_for="x", option="--input")
    assert found == Path("out/paper.mcap")
