"""A run given where a recording is expected is named for what it is.

``evlog process RUN`` and ``evlog info RUN`` read the run as a recording: "PROBLEM:
no depth topic", with advice to use ``/evlog/map`` as the map. A run is recognised
by its ``evlog`` metadata record.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog import __version__
from evlog.cli import cli
from evlog.output.run_writer import METADATA_NAME
from evlog.runs.origin import RUN_METADATA, run_origin

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def invoke(*args: str | Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A run of the paper sample tracking one cell, and a replay of it."""
    folder = tmp_path_factory.mktemp("runs")
    run, replayed = folder / "paper.run.mcap", folder / "paper.g02.mcap"
    code, _, err = invoke("process", SAMPLES / "paper.mcap", "-o", run, "--cell", "36,28")
    assert code == 0, err
    code, _, err = invoke("replay", run, "-o", replayed, "--set", "filter.gamma=0.2")
    assert code == 0, err
    return run, replayed


def test_process_refuses_a_run_and_says_what_it_is(runs: tuple[Path, Path], tmp_path: Path) -> None:
    run, _ = runs
    code, _, err = invoke("process", run, "-o", tmp_path / "again.run.mcap")
    assert code == 2
    assert err == (
        f"evlog: error: {run} is an evlog run (made by evlog {__version__} from paper.mcap); "
        "use replay, export or check\n"
    )
    assert "depth" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_batch_with_a_run_among_its_inputs_is_refused(
    runs: tuple[Path, Path], tmp_path: Path
) -> None:
    run, _ = runs
    code, _, err = invoke("process", SAMPLES / "paper.mcap", run, "-o", tmp_path / "runs")
    assert code == 2
    assert f"{run} is an evlog run" in err
    assert not (tmp_path / "runs").exists()


def test_info_shows_a_runs_summary(runs: tuple[Path, Path]) -> None:
    run, _ = runs
    code, out, err = invoke("info", run)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0] == f"file:     {run}"
    assert lines[1] == f"format:   evlog run (MCAP), made by evlog {__version__} from paper.mcap"
    assert "grid:     50 x 50 cells of 0.2 m" in out
    assert "frames:   26, grids written: 26 (output.every auto: every frame)" in out
    assert "tracked:  (36, 28)" in out
    assert any(line.split() == ["/evlog/grid", "foxglove_msgs/msg/Grid", "26"] for line in lines)
    made = f"made by evlog {__version__} from paper.mcap"
    assert lines[-1] == f"{run} is an evlog run ({made}); use replay, export or check"
    assert "PROBLEM" not in out
    # the roles the run was made with, from its metadata; its own topics take no role
    assert "  depth: /scan (the only sensor_msgs/msg/LaserScan topic for depth)" in lines
    assert next(line for line in lines if line.startswith("topic")).split() == [
        "topic", "type", "count"
    ]  # fmt: skip


def test_info_names_what_a_replay_was_replayed_from(runs: tuple[Path, Path]) -> None:
    _, replayed = runs
    code, out, _ = invoke("info", replayed)
    assert code == 0
    assert "made by evlog" in out
    assert "from paper.mcap, replayed from paper.run.mcap" in out


def test_recordings_and_other_files_are_no_runs(tmp_path: Path) -> None:
    for recording in ("paper.mcap", "paper.bag", "paper_ros2", "paper.yaml"):
        assert run_origin(SAMPLES / recording) is None, recording
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "magic.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\0" * 40)
    for path in (tmp_path / "empty.mcap", tmp_path / "magic.mcap", tmp_path / "missing.mcap"):
        assert run_origin(path) is None


def test_a_copy_of_a_run_is_still_a_run(runs: tuple[Path, Path], tmp_path: Path) -> None:
    """Recognised by its content, not its name."""
    run, _ = runs
    copy = tmp_path / "field_log.mcap"
    shutil.copy(run, copy)
    origin = run_origin(copy)
    assert origin is not None
    assert origin.inputs == ("paper.mcap",)
    assert origin.topics["/evlog/grid"] == ("foxglove_msgs/msg/Grid", 26)
    assert RUN_METADATA == METADATA_NAME
