"""The process command as users meet it: click's runner and a real subprocess."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from evlog.cli import cli
from evlog.cli.progress import output_bound_hint
from evlog.config import load_config
from evlog.pipeline import STAGES, RunSummary, process_recording


def invoke(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_help_has_examples() -> None:
    code, out, _ = invoke("process", "--help")
    assert code == 0
    assert "Examples:" in out
    assert "--set KEY=VALUE" in out


def test_python_dash_m_runs_the_same_cli() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "evlog", "--version"], capture_output=True, text=True, check=True
    )
    assert done.stdout.startswith("evlog, version")


def test_print_config_is_loadable_yaml(recordings: dict[str, Path]) -> None:
    code, out, _ = invoke(
        "process", str(recordings["mcap"]), "--print-config", "--set", "filter.gamma=0.3"
    )
    assert code == 0
    assert yaml.safe_load(out)["filter"]["gamma"] == 0.3


def test_print_config_needs_no_input() -> None:
    code, out, _ = invoke("process", "--print-config", "--set", "filter.gamma=0.3")
    assert code == 0
    assert yaml.safe_load(out)["filter"]["gamma"] == 0.3


def test_process_without_input_or_print_config_is_a_usage_error() -> None:
    code, _, err = invoke("process", "-o", "run.mcap")
    assert code == 2
    assert "missing argument 'INPUTS...' (or use --print-config)" in err


def test_print_config_to_a_file_keeps_it_when_the_config_is_refused(tmp_path: Path) -> None:
    target = tmp_path / "evlog.yaml"
    assert invoke("process", "--print-config", "-o", str(target))[0] == 0
    written = target.read_text()
    assert yaml.safe_load(written)["filter"]["gamma"] == 0.4
    code, _, err = invoke(
        "process", "--print-config", "-o", str(target), "--set", "filter.gamma=-1", "--force"
    )
    assert code == 2
    assert "filter.gamma must be >= 0, got -1" in err
    assert target.read_text() == written
    code, _, err = invoke("process", "--print-config", "-o", str(target), "--set", "filter.gamma=1")
    assert code == 1
    assert "exists already (use --force to replace it)" in err
    assert target.read_text() == written
    code, _, _ = invoke(
        "process", "--print-config", "-o", str(target), "--set", "filter.gamma=1", "--force"
    )
    assert code == 0
    assert yaml.safe_load(target.read_text())["filter"]["gamma"] == 1


def test_print_config_does_not_replace_its_own_config_file(tmp_path: Path) -> None:
    config = tmp_path / "evlog.yaml"
    config.write_text("filter:\n  gamma: 0.2\n")
    code, _, err = invoke(
        "process", "--config", str(config), "--print-config", "-o", str(config), "--force"
    )
    assert code == 2
    assert f"{config} is the config file: no output replaces an input" in err
    assert config.read_text() == "filter:\n  gamma: 0.2\n"


def test_one_run_per_input_into_a_folder(recordings: dict[str, Path], tmp_path: Path) -> None:
    code, out, _ = invoke(
        "process", str(recordings["mcap"]), str(recordings["ros1"]), "-o", str(tmp_path / "runs"),
        "--csv", str(tmp_path / "csv"), "-q",
    )  # fmt: skip
    assert code == 0, out
    runs = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert runs == ["paper.bag.run.mcap", "paper.run.mcap"]
    assert out.count(": 26 frames (") == 2  # not "126 frames/s", the rate a fast host prints
    assert sorted(p.name for p in (tmp_path / "csv").iterdir()) == ["paper", "paper.bag"]


def test_an_existing_output_needs_force(recordings: dict[str, Path], tmp_path: Path) -> None:
    target = tmp_path / "run.mcap"
    target.write_bytes(b"precious")
    code, _, err = invoke("process", str(recordings["mcap"]), "-o", str(target), "-q")
    assert code == 1
    assert "exists already (use --force to replace it)" in err
    assert target.read_bytes() == b"precious"
    code, _, _ = invoke("process", str(recordings["mcap"]), "-o", str(target), "-q", "--force")
    assert code == 0
    assert target.stat().st_size > 1000


def test_config_errors_exit_2_without_traceback(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    code, _, err = invoke(
        "process", str(recordings["mcap"]), "-o", str(tmp_path / "r.mcap"), "--set", "audio.cone=0"
    )
    assert code == 2
    assert (
        err.strip()
        == "evlog: error: --set audio.cone=0: audio.cone must be in (0, 360] degrees, got 0"
    )
    code, _, err = invoke(
        "process", str(recordings["mcap"]), "-o", str(tmp_path / "r.mcap"), "--cell", "3"
    )
    assert code == 2
    assert "'3' is not ROW,COL" in err


def test_ctrl_c_leaves_nothing_and_says_so(tmp_path: Path) -> None:
    corridor = Path(__file__).resolve().parents[2] / "sample_data" / "corridor.mcap"
    target = tmp_path / "run.mcap"
    child = subprocess.Popen(
        [sys.executable, "-m", "evlog", "process", str(corridor), "-o", str(target)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ},
    )  # fmt: skip
    deadline = time.monotonic() + 60  # until the run writes: its handlers are in place
    while not any(p.name.endswith(".tmp") for p in tmp_path.rglob("*")):
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the run never started writing"
        time.sleep(0.05)
    time.sleep(0.3)  # well into the frames
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert "interrupted by SIGINT: no partial output left behind" in err
    assert child.returncode == 130
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("seconds", "busy", "hinted"),
    [(10.0, 9.5, True), (10.0, 5.0, False), (1.0, 1.0, False)],
)
def test_a_run_bound_by_its_output_says_so(seconds: float, busy: float, hinted: bool) -> None:
    summary = RunSummary(Path("in.mcap"), Path("out.mcap"), frames=10, seconds=seconds,
                         writer_busy=busy)  # fmt: skip
    hint = output_bound_hint(summary)
    assert (hint is not None and "the output bounds the speed" in hint) is hinted


def test_the_writer_threads_work_is_counted(recordings: dict[str, Path], tmp_path: Path) -> None:
    summary = process_recording(recordings["mcap"], tmp_path / "run.mcap", load_config())
    assert 0.0 < summary.writer_busy <= summary.seconds


def test_each_stage_counts_its_wall_and_cpu_time(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    summary = process_recording(recordings["mcap"], tmp_path / "run.mcap", load_config())
    assert set(summary.stages_cpu) == set(summary.stages) == set(STAGES)
    for stage, cpu in summary.stages_cpu.items():
        # a thread's CPU time never exceeds the wall time it took (1 ms of clock slack)
        assert 0.0 < cpu <= summary.stages[stage] + 1e-3, stage
    assert 0.0 < summary.writer_cpu["total"] <= summary.seconds
