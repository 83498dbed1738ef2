"""Progress and reporting of process: the known total and an ETA,
the chosen topics and world frame at the start, each batch report headed by its
input."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.cli.progress import FrameProgress, start_lines
from evlog.config import load_config
from evlog.pipeline import RunStart, process_recording


def test_the_line_gives_the_total_and_an_eta() -> None:
    bar = FrameProgress("paper.mcap", enabled=True, total=600)
    started = bar.started
    assert bar.line(120, 12.0, started + 2.0) == "paper.mcap: frame 120/600, 60 fps, ETA 8 s"
    assert bar.line(600, 60.0, started + 10.0) == "paper.mcap: frame 600/600, 60 fps, ETA 0 s"


def test_without_a_total_the_line_gives_the_recording_time() -> None:
    bar = FrameProgress("rec.bag", enabled=True)
    bar.update(1, 100.0)
    line = bar.line(20, 102.0, bar.started + 1.0)
    assert line == "rec.bag: frame 20, 20 fps, 2.0 s of recording (2.0x real time)"


def test_an_enabled_bar_draws_on_stderr(capsys: pytest.CaptureFixture[str]) -> None:
    with FrameProgress("paper.mcap", enabled=True, total=26, interval=0.0) as bar:
        bar.update(3, 1.0)
        drawn = capsys.readouterr().err
    assert drawn.startswith("\rpaper.mcap: frame 3/26, ")
    assert ", ETA " in drawn


def test_the_run_tells_its_start(recordings: dict[str, Path], tmp_path: Path) -> None:
    started: list[RunStart] = []
    process_recording(
        recordings["mcap"], tmp_path / "run.mcap", load_config(), on_start=started.append
    )
    (start,) = started
    assert start.total_frames == 26  # the depth topic's count in the MCAP summary
    assert start.world_frame == "map"
    assert any(note.startswith("depth: /scan") for note in start.notes)
    lines = start_lines(Path("paper.mcap"), start)
    assert lines[0] == "paper.mcap: world frame 'map', 26 depth messages"
    assert all(line.startswith("  ") for line in lines[1:])


def test_process_prints_the_choices_at_the_start_once(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    source = recordings["mcap"]
    result = CliRunner().invoke(cli, ["process", str(source), "-o", str(tmp_path / "r.mcap")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == f"{source}: world frame 'map', 26 depth messages"
    assert lines[-1].startswith(f"{source}: 26 frames (0 skipped)")
    assert sum(1 for line in lines if line.startswith("  depth: /scan")) == 1
    assert lines.index("  depth: /scan (the only sensor_msgs/msg/LaserScan topic for depth)") < (
        len(lines) - 1
    )


def test_a_batch_heads_each_report_with_its_input(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    inputs = [recordings["mcap"], recordings["ros1"]]
    result = CliRunner().invoke(cli, ["process", *map(str, inputs), "-o", str(tmp_path / "b")])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    for source in inputs:
        head = lines.index(f"{source}: world frame 'map'")
        closing = next(i for i, line in enumerate(lines) if line.startswith(f"{source}: 26 frames"))
        between = lines[head + 1 : closing]
        assert between
        assert all(line.startswith("  ") for line in between)  # the report of that input
        assert any(line.startswith("  depth: ") for line in between)
