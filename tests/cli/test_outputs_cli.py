"""What `-o` names, and outputs that runs share: concurrent runs, killed runs, a CSV
folder that held another run, a replay over the recording its run was made from."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.runs.run_reader import read_run_info

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"
EVLOG = [sys.executable, "-m", "evlog"]


def invoke(*args: str | Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def everything(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the paper sample and, beside it, its run."""
    folder = tmp_path_factory.mktemp("paper")
    shutil.copy(SAMPLES / "paper.mcap", folder / "rec.mcap")
    code, _, err = invoke("process", folder / "rec.mcap", "-o", folder / "run.mcap", "-q")
    assert code == 0, err
    return folder / "rec.mcap"


# replay: every file the run was made from is an input


@pytest.mark.parametrize("where", ["its own path", "a copy beside the run"])
def test_a_filter_replay_never_replaces_the_recording_its_run_was_made_from(
    paper: Path, tmp_path: Path, where: str
) -> None:
    run, recording = paper.parent / "run.mcap", paper
    if where == "a copy beside the run":  # found by its name, known by its SHA-256
        shutil.copy(run, tmp_path / "run.mcap")
        shutil.copy(paper, tmp_path / "rec.mcap")
        run, recording = tmp_path / "run.mcap", tmp_path / "rec.mcap"
    before = digest(recording)
    code, _, err = invoke(
        "replay", run, "-o", recording, "--force", "--set", "filter.gamma=0.2"
    )  # filter only: the recording is not read, and still protected
    assert code == 2, err
    assert f"{recording} is the recording {run} was made from" in err
    assert "no output replaces an input, even with --force" in err
    assert digest(recording) == before


# -o of one input: a file unless it is a folder


@pytest.mark.parametrize("name", ["R.MCAP", "run", "x.bag"])
def test_the_output_of_one_input_is_a_file_whatever_its_name(
    paper: Path, tmp_path: Path, name: str
) -> None:
    code, out, err = invoke("process", paper, "-o", tmp_path / name, "-q")
    assert code == 0, err
    assert (tmp_path / name).is_file()
    assert read_run_info(tmp_path / name).inputs[0]["name"] == "rec.mcap"
    assert f"-> {tmp_path / name} (" in out
    warned = "the run is written there as one MCAP file, though the name does not end in .mcap"
    assert (warned in err) == (name.lower() != "r.mcap")


@pytest.mark.parametrize("folder", ["new/", "existing"])
def test_a_folder_output_of_one_input_holds_its_run(
    paper: Path, tmp_path: Path, folder: str
) -> None:
    (tmp_path / "existing").mkdir()
    code, _, err = invoke("process", paper, "-o", f"{tmp_path}/{folder}", "-q")
    assert code == 0, err
    assert (tmp_path / folder / "rec.run.mcap").is_file()
    assert "warning" not in err


def test_the_config_file_as_output_is_named_as_such(paper: Path, tmp_path: Path) -> None:
    config = tmp_path / "cfg.yaml"
    config.write_text("filter:\n  gamma: 0.3\n")
    code, _, err = invoke("process", paper, "-o", config, "--config", config, "--force")
    assert code == 2, err
    assert err.strip() == (
        f"evlog: error: {config} is the config file: no output replaces an input, even with --force"
    )
    assert config.read_text() == "filter:\n  gamma: 0.3\n"


# a CSV folder is one run's, whole


def test_a_csv_folder_holds_only_the_last_runs_tables(paper: Path, tmp_path: Path) -> None:
    csv = tmp_path / "csv"
    code, _, err = invoke(
        "process", paper, "-o", tmp_path / "a.mcap", "--csv", csv, "--cell", "36,28"
    )
    assert code == 0, err
    assert everything(csv) == ["frames.csv", "timeline.csv"]
    code, _, err = invoke("process", paper, "-o", tmp_path / "b.mcap", "--csv", csv)
    assert code == 1  # without --force, the earlier run's table is an existing output
    assert f"{csv / 'frames.csv'} exists already" in err
    code, _, err = invoke("process", paper, "-o", tmp_path / "b.mcap", "--csv", csv, "--force")
    assert code == 0, err
    assert everything(csv) == ["frames.csv"]


# two runs to one new output, started together


def test_of_two_runs_started_together_without_force_one_writes(paper: Path, tmp_path: Path) -> None:
    target = tmp_path / "two" / "run.mcap"
    command = [*EVLOG, "process", str(paper), "-o", str(target), "-q", "--set"]
    runs = [
        subprocess.Popen(
            [*command, f"filter.gamma={g}"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for g in (0.1, 0.2)
    ]
    outputs = [run.communicate(timeout=300) for run in runs]
    ended = [(run.returncode, out, err) for run, (out, err) in zip(runs, outputs, strict=True)]
    codes = sorted(code for code, _, _ in ended)
    assert codes == [0, 1], ended
    (winner,) = [i for i, (code, _, _) in enumerate(ended) if code == 0]
    loser = ended[1 - winner]
    assert f"{target} exists already (use --force to replace it)" in loser[2]
    assert f"-> {target} (" in ended[winner][1]
    assert read_run_info(target).config["filter"]["gamma"] == (0.1, 0.2)[winner]
    assert everything(target.parent) == ["run.mcap"]


# what a killed run left


def _wait_for_scratch(folder: Path, child: subprocess.Popen[str]) -> Path:
    deadline = time.monotonic() + 120
    while True:
        found = [p for p in folder.glob(".*.tmp") if (p / "owner.json").exists()]
        if found:
            return found[0]
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the run never started writing"
        time.sleep(0.01)


def test_a_temporary_folder_a_sigkill_left_is_removed_by_the_next_run(
    paper: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    command = [*EVLOG, "process", str(paper), "-o", str(out / "run.mcap"), "--csv", str(out)]
    child = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    scratch = _wait_for_scratch(out, child)
    child.send_signal(signal.SIGKILL)
    child.communicate(timeout=60)
    assert scratch.exists()
    code, _, err = invoke("process", paper, "-o", out / "run.mcap", "--csv", out)
    assert code == 0, err
    assert f"removed {scratch}, left by an evlog run that was killed (pid {child.pid})" in err
    assert everything(out) == ["frames.csv", "run.mcap"]


@pytest.mark.parametrize("owner", ["another host", "none recorded"])
def test_a_temporary_folder_of_a_run_that_may_live_is_named_and_kept(
    paper: Path, tmp_path: Path, owner: str
) -> None:
    scratch = tmp_path / ".run.mcap.abcd1234.tmp"
    scratch.mkdir()
    (scratch / "run.mcap").write_bytes(b"half a run")
    if owner == "another host":
        host = f"not-{socket.gethostname()}"
        (scratch / "owner.json").write_text(json.dumps({"pid": os.getpid(), "host": host}))
    code, _, err = invoke("process", paper, "-o", tmp_path / "run.mcap")
    assert code == 0, err
    assert f"{scratch}: a temporary folder of another evlog run" in err
    assert "remove it once no evlog run writes here" in err
    assert (scratch / "run.mcap").read_bytes() == b"half a run"
