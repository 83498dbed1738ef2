"""Faults during a run, as users meet them: signals, a full disk, unwritable folders,
existing outputs, damaged inputs, --strict. Exit codes and messages are checked, and
that no partial output is ever left behind."""

from __future__ import annotations

import contextlib
import errno
import io
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, cast

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.output import atomic
from tests.recording.damage import chunks, drive, flip
from tests.recording.recordings import write

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def invoke(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout, result.stderr


def everything(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


# signals


def _wait_for_scratch(folder: Path, child: subprocess.Popen[str]) -> None:
    """Until the run writes (its temporary folder exists): the handlers are in place."""
    deadline = time.monotonic() + 60
    while not any(p.name.endswith(".tmp") for p in folder.rglob("*")):
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the run never started writing"
        time.sleep(0.05)
    time.sleep(0.3)  # well into the frames


@pytest.mark.parametrize(
    ("signum", "code", "name"), [(signal.SIGINT, 130, "SIGINT"), (signal.SIGTERM, 143, "SIGTERM")]
)
def test_a_signal_stops_the_run_and_leaves_nothing(
    tmp_path: Path, signum: int, code: int, name: str
) -> None:
    out = tmp_path / "out"
    child = subprocess.Popen(
        [sys.executable, "-m", "evlog", "process", str(SAMPLES / "corridor.mcap"),
         "-o", str(out / "run.mcap"), "--csv", str(out / "csv"), "--cell", "10,10"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    _wait_for_scratch(tmp_path, child)
    child.send_signal(signum)
    _, err = child.communicate(timeout=60)
    assert child.returncode == code, err
    assert f"evlog: interrupted by {name}: no partial output left behind" in err
    assert "Traceback" not in err
    assert everything(tmp_path) == []


def _started_batch(tmp_path: Path) -> tuple[subprocess.Popen[str], Path]:
    """``process --jobs 2`` of three copies of the corridor into ``runs/``, once it has
    started writing: the child and the runs' folder."""
    inputs = []
    for name in ("a", "b", "c"):
        inputs.append(tmp_path / f"{name}.mcap")
        inputs[-1].write_bytes((SAMPLES / "corridor.mcap").read_bytes())
    runs = tmp_path / "runs"
    child = subprocess.Popen(
        [sys.executable, "-m", "evlog", "process", *map(str, inputs), "-o", str(runs),
         "--jobs", "2", "-q"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    _wait_for_scratch(runs.parent, child)
    return child, runs


def test_sigterm_stops_every_worker_of_a_batch(tmp_path: Path) -> None:
    child, runs = _started_batch(tmp_path)
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 143, err
    assert "Traceback" not in err
    assert not runs.exists() or everything(runs) == []


def test_ctrl_c_while_evlog_starts_is_a_quiet_130(tmp_path: Path) -> None:
    """At any instant from the start of evlog's import: exit 130, no traceback.

    (Before that, Python itself starts up: a Ctrl-C then is out of evlog's reach, and
    kills the process or shows as a traceback with no frame of evlog's.)
    """
    reached = 0
    for step in range(12):
        child = subprocess.Popen(
            [sys.executable, "-m", "evlog", "process", str(SAMPLES / "paper.mcap"),
             "-o", str(tmp_path / f"{step}.mcap")],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        time.sleep(0.1 + 0.04 * step)
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
        before_python = child.returncode == -signal.SIGINT and not err  # no handler yet
        if before_python or ("Traceback" in err and "/evlog/" not in err):
            continue  # still in Python's own start-up
        reached += 1
        assert child.returncode == 130, err
        assert "Traceback" not in err
        assert "KeyboardInterrupt" not in err
    assert reached > 0
    assert everything(tmp_path) == []


def test_a_sigint_its_parent_made_it_ignore_stays_ignored(tmp_path: Path) -> None:
    """A background job of a shell script ignores SIGINT (so that a Ctrl-C meant for
    the script's foreground leaves it be): evlog keeps it so, while it starts and runs."""
    target = tmp_path / "run.mcap"
    command = [sys.executable, "-m", "evlog", "process", str(SAMPLES / "paper.mcap"),
               "-o", str(target), "-q"]  # fmt: skip
    ignoring = "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_IGN); "
    ignoring += "os.execv(sys.argv[1], sys.argv[1:])"  # an exec keeps the ignore
    child = subprocess.Popen(
        [sys.executable, "-c", ignoring, *command],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    for pause in (0.1, 0.2, 0.4, 0.8, 1.6):  # while it imports, then while it runs
        time.sleep(pause)
        if child.poll() is None:
            child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 0, err
    assert target.is_file()


def test_an_interrupt_inside_code_a_string_exec_runs_still_exits_130(tmp_path: Path) -> None:
    """CPython notes such an interrupt as unhandled, and under ``python -m`` would end
    the process by SIGINT (-2) instead of 130, even though evlog handled it."""
    done = subprocess.run(
        [sys.executable, "-m", "tests.cli._exec_interrupt", "process",
         str(SAMPLES / "paper.mcap"), "-o", str(tmp_path / "run.mcap")],
        capture_output=True, text=True, check=False, timeout=120,
        cwd=Path(__file__).resolve().parents[2],
    )  # fmt: skip
    assert done.returncode == 130, done.stderr
    assert "evlog: interrupted by SIGINT" in done.stderr


def _children(pid: int) -> list[int]:
    found = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in found.read_text().split()] if found.exists() else []


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")  # a zombie is dead, waiting to be reaped


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")
def test_the_workers_of_a_killed_batch_stop_without_writing(tmp_path: Path) -> None:
    child, runs = _started_batch(tmp_path)
    workers = _children(child.pid)
    assert len(workers) >= 2, workers
    child.send_signal(signal.SIGKILL)  # no time to stop its workers
    child.communicate(timeout=60)
    deadline = time.monotonic() + 60
    while any(_running(w) for w in workers):
        assert time.monotonic() < deadline, "the workers outlive their parent"
        time.sleep(0.1)
    assert everything(runs) == []  # no run written, no temporary folder left


# a full disk


@pytest.fixture
def tiny_disk(tmp_path: Path) -> Iterator[Path]:
    """A 16 KiB tmpfs: a real full disk (needs root and mount; else skipped)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    with _tmpfs(mount, "size=16k", "cannot mount a tmpfs here"):
        yield mount


@contextlib.contextmanager
def _tmpfs(folder: Path, options: str, why_skipped: str) -> Iterator[None]:
    """A tmpfs mounted on ``folder`` with ``options`` for the block; else the test skips."""
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
        capture_output=True,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"{why_skipped}: {done.stderr.decode().strip()}")
    try:
        yield
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.mark.parametrize("csv", [False, True])
def test_a_full_disk_names_the_output_and_leaves_nothing(tiny_disk: Path, csv: bool) -> None:
    target = tiny_disk / "run.mcap"
    extra = ["--csv", str(tiny_disk / "csv"), "--cell", "36,28"] if csv else []
    code, _, err = invoke("process", str(SAMPLES / "paper.mcap"), "-o", str(target), "-q", *extra)
    assert code == 1
    assert "No space left on device" in err
    assert str(target) in err or str(tiny_disk / "csv") in err
    assert err.startswith("evlog: error: ")
    assert everything(tiny_disk) == []


def test_a_full_disk_under_a_replay_names_its_output_and_leaves_nothing(
    tiny_disk: Path, paper_run: Path
) -> None:
    target = tiny_disk / "g02.mcap"
    code, _, err = invoke("replay", str(paper_run), "-o", str(target), "--set", "filter.gamma=0.2")
    assert code == 1
    assert "No space left on device" in err
    assert str(target) in err
    assert everything(tiny_disk) == []


def _failing_disk(
    after: int, error: int = errno.ENOSPC, only: str | None = None
) -> type[atomic.OutputFile]:
    """:class:`~evlog.output.atomic.OutputFile` on a disk that fails with ``error`` once
    ``after`` bytes are written (to the output named ``only``, or to any).

    The failing disk sits beneath the output file (its ``super()``), so that the
    failure goes through the output file's own handling, as a real one does.
    """
    written: dict[str, int] = {}

    class Disk(io.FileIO):
        def write(self, data: Any, /) -> int:
            name = cast("atomic.OutputFile", self).output_name
            written[str(name)] = written.get(str(name), 0) + len(data)
            if written[str(name)] > after and only in {None, name.name}:
                raise OSError(error, os.strerror(error))
            return super().write(data)

    class OnFailingDisk(atomic.OutputFile, Disk):
        pass

    return OnFailingDisk


@pytest.mark.parametrize("after", [0, 10_000])
def test_a_write_failure_of_the_run_mcap(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, after: int
) -> None:
    monkeypatch.setattr(atomic, "OutputFile", _failing_disk(after))
    target = tmp_path / "run.mcap"
    code, _, err = invoke("process", str(SAMPLES / "paper.mcap"), "-o", str(target), "-q")
    assert code == 1
    assert f"{target}: cannot write: No space left on device" in err
    assert everything(tmp_path) == []


def test_a_write_failure_of_a_csv_table(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(atomic, "OutputFile", _failing_disk(0, errno.EDQUOT, only="timeline.csv"))
    code, _, err = invoke(
        "process", str(SAMPLES / "paper.mcap"), "-o", str(tmp_path / "run.mcap"),
        "--csv", str(tmp_path / "csv"), "--cell", "36,28", "-q",
    )  # fmt: skip
    assert code == 1
    assert f"{tmp_path / 'csv' / 'timeline.csv'}: cannot write: Disk quota exceeded" in err
    assert everything(tmp_path) == []


# unwritable folders


def test_an_output_under_a_file(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("not a folder")
    target = tmp_path / "file" / "run.mcap"
    code, _, err = invoke("process", str(SAMPLES / "paper.mcap"), "-o", str(target), "-q")
    assert code == 1
    assert err.strip() == (
        f"evlog: error: {target}: cannot write here: {tmp_path / 'file'} is a file, not a folder"
    )


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A folder nobody may write in: a read-only tmpfs as root, else chmod 555."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    with _tmpfs(folder, "ro,size=16k", "root, and cannot mount a read-only tmpfs"):
        yield folder


@pytest.mark.parametrize("where", ["run", "csv"])
def test_an_unwritable_folder_is_a_clear_error(read_only: Path, tmp_path: Path, where: str) -> None:
    target = (read_only if where == "run" else tmp_path) / "run.mcap"
    csv_dir = (read_only if where == "csv" else tmp_path) / "csv"
    code, _, err = invoke(
        "process", str(SAMPLES / "paper.mcap"), "-o", str(target), "--csv", str(csv_dir), "-q"
    )
    assert code == 1
    assert "cannot write here:" in err
    assert ("Read-only file system" in err) or ("Permission denied" in err)
    assert not target.exists()
    assert not (tmp_path / "csv").exists()


# existing outputs


def _existing(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"precious")


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("run") / "paper.run.mcap"
    code, _, err = invoke("process", str(SAMPLES / "paper.mcap"), "-o", str(run), "--cell", "36,28")
    assert code == 0, err
    return run


@pytest.mark.parametrize(
    ("kind", "existing", "command"),
    [
        ("run MCAP", "run.mcap", ["process", "{paper}", "-o", "{out}/run.mcap"]),
        ("frames.csv", "csv/frames.csv", ["process", "{paper}", "-o", "{out}/r.mcap", "--csv", "{out}/csv"]),  # noqa: E501
        ("timeline.csv", "csv/timeline.csv", ["process", "{paper}", "-o", "{out}/r.mcap", "--csv", "{out}/csv", "--cell", "1,1"]),  # noqa: E501
        ("simulated recording", "sim.mcap", ["simulate", "{scenario}", "-o", "{out}/sim.mcap"]),
        ("replay", "replay.mcap", ["replay", "{run}", "-o", "{out}/replay.mcap", "--set", "filter.gamma=0.2"]),  # noqa: E501
        ("export csv", "ex/timeline.csv", ["export", "{run}", "-o", "{out}/ex", "--format", "csv"]),
        ("export npz", "ex/grids.npz", ["export", "{run}", "-o", "{out}/ex", "--format", "npz"]),
    ],
)  # fmt: skip
def test_an_existing_output_is_kept_without_force(
    tmp_path: Path, paper_run: Path, kind: str, existing: str, command: list[str]
) -> None:
    names = {
        "paper": str(SAMPLES / "paper.mcap"),
        "scenario": str(SAMPLES / "paper.yaml"),
        "run": str(paper_run),
        "out": str(tmp_path),
    }
    args = [part.format(**names) for part in command]
    _existing(tmp_path / existing)
    before = everything(tmp_path)
    code, _, err = invoke(*args)
    assert code == 1, (kind, err)
    assert f"{tmp_path / existing} exists already (use --force to replace it)" in err
    assert (tmp_path / existing).read_bytes() == b"precious"
    assert everything(tmp_path) == before  # nothing else was written either
    code, _, err = invoke(*args, "--force")
    assert code == 0, (kind, err)
    assert (tmp_path / existing).read_bytes() != b"precious"


def test_a_grid_too_large_for_memory_names_its_size_and_settings(tmp_path: Path) -> None:
    code, _, err = invoke(
        "process", str(SAMPLES / "paper.mcap"), "-o", str(tmp_path / "run.mcap"),
        "--set", "grid.size=[5000.0,5000.0]", "--set", "grid.resolution=0.05",
        "--set", "grid.origin=[0.0,0.0]", "--set", "grid.max_cells=20000000000",
    )  # fmt: skip
    assert code == 2, err
    assert "Traceback" not in err
    assert err.startswith(
        "evlog: error: not enough memory for the grid of 100,000 rows x 100,000 columns of "
        "0.05 m (10,000,000,000 cells): one of its arrays alone needs "
    )
    assert "grid.size and grid.resolution" in err
    assert "grid.max_cells = 20,000,000,000" in err
    assert everything(tmp_path) == []


# damaged input, --strict, nothing usable


def _damaged(tmp_path: Path) -> Path:
    source = write(tmp_path, "mcap", drive(), chunk_size=2048)
    offset, length = chunks(source)[len(chunks(source)) // 2]
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(flip(source.read_bytes(), offset + length // 2))
    return damaged


def test_a_damaged_recording_exits_0_and_says_what_it_lost(tmp_path: Path) -> None:
    code, out, err = invoke("process", str(_damaged(tmp_path)), "-o", str(tmp_path / "run.mcap"))
    assert code == 0, err
    assert "damaged recording" in out  # the closing line
    assert "  damaged recording: chunk at byte" in err
    assert "/scan: read " in err
    assert (tmp_path / "run.mcap").exists()


def test_strict_exits_1_and_writes_nothing(tmp_path: Path) -> None:
    code, _, err = invoke(
        "process", str(_damaged(tmp_path)), "-o", str(tmp_path / "run.mcap"), "--strict"
    )
    assert code == 1
    assert "  damaged recording: chunk at byte" in err  # the whole report first
    assert err.splitlines()[-1].startswith("evlog: error: ")
    assert err.splitlines()[-1].endswith("; no output written")
    assert not (tmp_path / "run.mcap").exists()


def test_strict_in_a_batch(tmp_path: Path) -> None:
    good = write(tmp_path, "mcap", drive(), name="good")
    code, out, _ = invoke(
        "process", str(good), str(_damaged(tmp_path)), "-o", str(tmp_path / "runs"), "--strict"
    )
    assert code == 1
    assert "1 of 2 recordings processed" in out
    assert "--strict" in out
    assert everything(tmp_path / "runs") == ["good.mcap.run.mcap"]


def test_nothing_usable_exits_1(tmp_path: Path) -> None:
    (tmp_path / "empty.mcap").write_bytes(b"")
    code, _, err = invoke("process", str(tmp_path / "empty.mcap"), "-o", str(tmp_path / "r.mcap"))
    assert code == 1
    assert err.strip() == f"evlog: error: {tmp_path / 'empty.mcap'}: the file is empty (0 bytes)"
    assert not (tmp_path / "r.mcap").exists()
