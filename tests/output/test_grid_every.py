"""``output.every``: a number, or ``auto`` (every frame within a budget of cells a second).

The rule on variants of rate and grid size; then end to end on the paper scene at 10 Hz
given a grid large enough to be over the budget: the grids written (every Nth and the
last), what the run records and says, and a replay with ``output.every=1`` that rebuilds
every grid of a run that wrote them all.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from mcap.reader import make_reader

from evlog.cli import cli
from evlog.config import load_config
from evlog.measurements import GridGeometry
from evlog.output.grid_every import CELLS_PER_SECOND, grid_every
from evlog.pipeline import process_recording
from evlog.run_replay import replay
from evlog.runs.run_reader import RunFrame, read_run_info, run_frames
from evlog.simulate import parse_scenario, simulate

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"
PAPER = SAMPLES / "paper.mcap"
LARGE = ["grid.resolution=0.05", "grid.size=[28.0, 28.0]", "grid.origin=[-14.0, -14.0]"]
"""560 x 560 cells (313,600) at 10 Hz: over 3 M cells a second (the paper sample's 1 Hz
would need 1800 x 1800 cells, ten times the work for the same frames)."""


@pytest.mark.parametrize(
    ("rows", "cols", "rate", "every"),
    [
        (400, 400, 10.0, 1),  # the corridor sample
        (506, 318, 10.0, 1),  # the Hokuyo bag's grid
        (1076, 1165, 7.52, 4),  # the leg benchmark's grid
        (400, 400, 30.0, 2),  # the corridor's grid from a 30 Hz laser
        (2000, 2000, 10.0, 14),  # a 100 m map at 5 cm
        (1000, 300, 10.0, 1),  # exactly the budget
        (1000, 301, 10.0, 2),  # one column over it
        (50, 50, 1.0, 1),  # the paper sample
    ],
)
def test_auto_is_the_smallest_n_that_keeps_the_cells_a_second_within_the_budget(
    rows: int, cols: int, rate: float, every: int
) -> None:
    chosen = grid_every("auto", GridGeometry(rows, cols, 0.05), rate)
    assert chosen.every == every
    load = rows * cols * rate
    assert load / every <= CELLS_PER_SECOND
    assert every == 1 or load / (every - 1) > CELLS_PER_SECOND
    assert ("rebuilds every grid exactly" in chosen.line) == (every > 1)


def test_a_number_is_taken_as_set_and_an_unknown_rate_writes_every_frame() -> None:
    geometry = GridGeometry(4000, 4000, 0.05)
    assert grid_every(7, geometry, 100.0).every == 7
    assert grid_every("auto", geometry, None).every == 1
    assert grid_every("auto", geometry, float("nan")).every == 1


def test_the_setting_takes_a_number_or_auto() -> None:
    assert load_config().output.every == "auto"
    assert load_config(overrides=["output.every=3"]).output.every == 3
    with pytest.raises(Exception, match=r"output\.every must be an integer or 'auto', got 'x'"):
        load_config(overrides=["output.every=x"])


@pytest.fixture(scope="module")
def fast_paper(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper scene at 10 Hz: its 26 frames in 2.5 s."""
    document = yaml.safe_load((SAMPLES / "paper.yaml").read_text(encoding="utf-8"))
    document["time"]["rate"] = 10.0
    target = tmp_path_factory.mktemp("fast_paper") / "paper_10hz.mcap"
    return simulate(parse_scenario(document), target).path


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory, fast_paper: Path) -> dict[str, Path]:
    """The 10 Hz paper scene on a 560 x 560 grid: auto (the default), and every frame."""
    out = tmp_path_factory.mktemp("every")
    made = {}
    for name, settings in (("auto", []), ("all", ["output.every=1"])):
        made[name] = out / f"{name}.mcap"
        config = load_config(overrides=LARGE + settings)
        summary = process_recording(fast_paper, made[name], config)
        assert summary.every is not None
        (made[name].parent / f"{name}.line").write_text(summary.every.line)
    return made


def grid_frames(path: Path) -> dict[int, RunFrame]:
    frames = run_frames(read_run_info(path), skip=("timeline",))
    return {i: f for i, f in enumerate(frames) if f.masses is not None}


def test_over_the_budget_auto_writes_every_nth_grid_and_the_last(runs: dict[str, Path]) -> None:
    info = read_run_info(runs["auto"])
    assert info.every is not None
    assert (info.every.every, info.every.setting) == (2, "auto")
    assert info.frames == 26
    assert sorted(grid_frames(runs["auto"])) == [*range(0, 26, 2), 25]
    with runs["auto"].open("rb") as stream:
        metadata = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}["evlog"]
    record = json.loads(metadata["every"])
    assert (record["every"], record["setting"], record["cells"]) == (2, "auto", 560 * 560)
    assert record["rate_hz"] == pytest.approx(10.0, rel=0.01)
    line = (runs["auto"].parent / "auto.line").read_text()
    assert line.startswith("grids: every 2 frames and the last (output.every auto: 313,600")
    assert "replay RUN -o full.mcap --set output.every=1 rebuilds every grid exactly" in line
    # the grids written are those of the run that wrote every frame's
    every = grid_frames(runs["all"])
    assert sorted(every) == list(range(26))
    for index, frame in grid_frames(runs["auto"]).items():
        np.testing.assert_array_equal(frame.masses, every[index].masses)
        np.testing.assert_array_equal(frame.label, every[index].label)


def test_replay_with_every_frame_rebuilds_every_grid_exactly(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    target = tmp_path / "full.mcap"
    result = replay(runs["auto"], target, overrides=["output.every=1"])
    assert result.mode == "filter"
    ours, theirs = grid_frames(target), grid_frames(runs["all"])
    assert sorted(ours) == sorted(theirs) == list(range(26))
    for index, frame in ours.items():
        np.testing.assert_array_equal(frame.masses, theirs[index].masses)
        for name in ("label", "decision", "occupancy"):
            np.testing.assert_array_equal(getattr(frame, name), getattr(theirs[index], name))
    # replayed as it was (auto), the run's own rate gives its own choice
    again = tmp_path / "again.mcap"
    replay(runs["auto"], again)
    assert sorted(grid_frames(again)) == sorted(grid_frames(runs["auto"]))


def test_the_last_frame_s_grid_is_written_whatever_the_number(tmp_path: Path) -> None:
    target = tmp_path / "seventh.mcap"
    summary = process_recording(PAPER, target, load_config(overrides=["output.every=7"]))
    assert sorted(grid_frames(target)) == [0, 7, 14, 21, 25]
    assert summary.written == 5


def test_info_and_v_say_which_grids_the_run_holds(
    runs: dict[str, Path], fast_paper: Path, tmp_path: Path
) -> None:
    result = CliRunner().invoke(cli, ["info", str(runs["auto"])])
    assert result.exit_code == 0, result.output
    assert "grids written: 14 (output.every auto: every 2 frames and the last)" in result.output
    target = tmp_path / "v.mcap"
    args = ["-v", "process", str(fast_paper), "-o", str(target), *(f"--set={s}" for s in LARGE)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert "grids: every 2 frames and the last (output.every auto" in result.output
    assert "grids 14 (output.every auto: every 2 frames and the last); windows" in result.output
