"""evlog replay: filter-only re-runs from the stored perception, sensor re-runs, diffs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import ConfigError, RecordingError
from evlog.output.run_reader import read_run_info, run_frames, run_static_map
from evlog.pipeline import process_recording
from evlog.replay import replay


@pytest.fixture(scope="module")
def run_dir(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the paper recording and its run beside it."""
    folder = tmp_path_factory.mktemp("replay")
    shutil.copy(recordings["mcap"], folder / recordings["mcap"].name)
    process_recording(folder / recordings["mcap"].name, folder / "run.mcap", load_config())
    return folder


def estimates(path: Path) -> list[np.ndarray]:
    return [f.masses for f in run_frames(read_run_info(path)) if f.masses is not None]


def test_unchanged_parameters_reproduce_the_run(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "again.mcap")
    assert (result.mode, result.changes) == ("filter", {})
    old, new = read_run_info(run_dir / "run.mcap"), read_run_info(tmp_path / "again.mcap")
    assert new.messages == old.messages  # the scene (robot, field of view, map) is copied too
    assert run_static_map(new) is not None
    for old, new in zip(
        estimates(run_dir / "run.mcap"), estimates(tmp_path / "again.mcap"), strict=True
    ):
        np.testing.assert_array_equal(old, new)
    assert all(c.labels_changed == 0 and c.max_mass_difference == 0 for c in result.frames)


def test_filter_change_reuses_the_perception(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "g02.mcap", overrides=["filter.gamma=0.2"])
    assert result.mode == "filter"
    assert result.changes == {"filter.gamma": (0.4, 0.2)}
    assert len(result.frames) == 26
    assert result.frames[0].max_mass_difference == 0.0  # the first frame is the perception
    assert max(c.max_mass_difference for c in result.frames) > 0.1
    assert read_run_info(tmp_path / "g02.mcap").config["filter"]["gamma"] == 0.2


def test_sensor_change_reads_the_recording_again(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "cone.mcap", overrides=["audio.cone=40"])
    assert result.mode == "recording"
    assert any(c.labels_changed for c in result.frames)


def test_a_different_recording_is_refused(
    run_dir: Path, recordings: dict[str, Path], tmp_path: Path
) -> None:
    with pytest.raises(RecordingError, match=r"is not that of the run's input 'paper\.mcap'"):
        replay(
            run_dir / "run.mcap",
            tmp_path / "x.mcap",
            overrides=["audio.cone=40"],
            recording=recordings["ros1"],
        )


def test_a_missing_recording_is_named(run_dir: Path, tmp_path: Path) -> None:
    shutil.copy(run_dir / "run.mcap", tmp_path / "lonely.mcap")
    with pytest.raises(
        RecordingError,
        match=r"sensor-model changes need the run's recording 'paper\.mcap' .* with --input",
    ):
        replay(tmp_path / "lonely.mcap", tmp_path / "x.mcap", overrides=["audio.cone=40"])


def test_replay_cannot_overwrite_its_run(run_dir: Path) -> None:
    with pytest.raises(ConfigError, match="cannot overwrite the run"):
        replay(run_dir / "run.mcap", run_dir / "run.mcap", force=True)


def test_cli_prints_the_changes_and_writes_the_comparison(run_dir: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli,
        ["replay", str(run_dir / "run.mcap"), "-o", str(tmp_path / "new.mcap"),
         "--set", "filter.delta_t=3", "--csv", str(tmp_path / "csv")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "filter.delta_t: 6 -> 3" in result.output
    assert "from the stored perception grids" in result.output
    lines = (tmp_path / "csv" / "comparison.csv").read_text().splitlines()
    assert lines[0] == "frame,stamp,labels_changed,max_mass_difference"
    assert len(lines) == 27
    assert (tmp_path / "csv" / "frames.csv").exists()


def test_cli_reports_a_bad_key_with_exit_2(run_dir: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli, ["replay", str(run_dir / "run.mcap"), "-o", str(tmp_path / "n.mcap"),
              "--set", "filter.gama=1"],
    )  # fmt: skip
    assert result.exit_code == 2
    assert "did you mean 'filter.gamma'" in result.output
