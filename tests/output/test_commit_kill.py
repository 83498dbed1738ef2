"""Outputs put in place survive a SIGKILL at any instant, and the next run recovers.

A child process commits a run file and two CSV tables over older versions and is
killed with SIGKILL: paused after each step of the commit (each link, rename and
unlink it makes: the child wraps the os functions, the commit is evlog's own), and
at random instants in a loop of commits. After each kill the run file is whole,
the old version or the new, never none; once the next run has looked at the
folders, the three files are of one commit (all or nothing) and no temporary
folder is left.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evlog.output.atomic import atomic_outputs

COMMIT = """
import os, sys, time
from pathlib import Path
from evlog.output.atomic import atomic_outputs

folder, version, pause, loop = Path(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
calls = [0]

def paused(name):
    real = getattr(os, name)
    def step(*args, **kwargs):
        result = real(*args, **kwargs)
        calls[0] += 1
        if calls[0] == pause:
            print("paused", name, args[-1] if args else "", flush=True)
            time.sleep(3600)
        return result
    setattr(os, name, step)

for name in ("link", "replace", "rename", "unlink"):
    paused(name)
while True:
    version += 1
    with atomic_outputs(force=True) as out:
        out.path(folder / "run.mcap").write_text(f"{version}\\n" * 1000)
        out.path(folder / "csv" / "frames.csv").write_text(f"{version}\\n" * 10)
        out.path(folder / "csv" / "timeline.csv").write_text(f"{version}\\n")
    print("committed", version, calls[0], flush=True)
    if loop != "loop":
        break
"""
TARGETS = ("run.mcap", "csv/frames.csv", "csv/timeline.csv")
LINES = {"run.mcap": 1000, "csv/frames.csv": 10, "csv/timeline.csv": 1}


class AbandonError(Exception):
    """Leaves an atomic_outputs block without putting anything in place."""


def version_of(folder: Path, name: str) -> int:
    """The version a whole file holds (asserting it is whole)."""
    lines = (folder / name).read_text().splitlines()
    assert len(lines) == LINES[name], f"{name} is not whole: {len(lines)} lines"
    assert len(set(lines)) == 1, f"{name} mixes versions"
    return int(lines[0])


def after_recovery(folder: Path) -> tuple[set[int], list[str]]:
    """What the next run finds: the versions of the three files, and its notes."""
    with pytest.raises(AbandonError), atomic_outputs(force=True) as out:  # noqa: PT012
        for name in TARGETS:
            out.path(folder / name)
        notes = list(out.notes)
        found = {version_of(folder, name) for name in TARGETS}
        raise AbandonError
    return found, notes


def hidden(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob(".*"))


def commit(folder: Path, version: int, pause: int, *, loop: bool = False) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", COMMIT, str(folder), str(version), str(pause),
         "loop" if loop else "once"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip


def first_version(folder: Path) -> None:
    with atomic_outputs(force=False) as out:
        for name in TARGETS:
            out.path(folder / name).write_text("0\n" * LINES[name])


def test_a_sigkill_after_any_step_of_the_commit_leaves_one_whole_commit(tmp_path: Path) -> None:
    first_version(tmp_path)
    counted = commit(tmp_path, 0, 0)
    out, _ = counted.communicate(timeout=60)
    _, version, steps = out.split()
    assert version == "1"
    for name in TARGETS:
        (tmp_path / name).write_text("1\n" * LINES[name])
    undone = 0
    for pause in range(1, int(steps) + 1):
        child = commit(tmp_path, 10 * pause, pause)
        assert child.stdout is not None
        line = child.stdout.readline()
        assert line.startswith("paused"), line
        child.send_signal(signal.SIGKILL)
        child.communicate(timeout=60)
        assert version_of(tmp_path, "run.mcap") in (10 * pause - 9, 10 * pause + 1), line
        found, notes = after_recovery(tmp_path)
        assert len(found) == 1, f"killed after {line}: the files are of several commits {found}"
        undone += any("unfinished commit was undone" in n for n in notes)
        assert hidden(tmp_path) == [], f"killed after {line}: temporary folders left"
        for name in TARGETS:  # the next step starts from its own old version
            (tmp_path / name).write_text(f"{10 * (pause + 1) - 9}\n" * LINES[name])
    assert undone > 0, "no pause fell inside the moves"


def test_sigkills_at_random_instants_of_commits_leave_one_whole_commit(tmp_path: Path) -> None:
    first_version(tmp_path)
    draw = random.Random(7)
    version = 0
    for _ in range(10):
        child = commit(tmp_path, version, 0, loop=True)
        assert child.stdout is not None
        child.stdout.readline()  # it commits: now kill it somewhere in the next ones
        time.sleep(draw.uniform(0.0, 0.1))
        os.kill(child.pid, signal.SIGKILL)
        child.communicate(timeout=60)
        assert version_of(tmp_path, "run.mcap") >= version  # whole, old or new: never none
        found, _ = after_recovery(tmp_path)
        assert len(found) == 1, f"the files are of several commits: {found}"
        version = found.pop()
        assert hidden(tmp_path) == []


@pytest.mark.parametrize("owner", [None, b"", b'{"pid": 4'], ids=["no-owner", "empty", "cut"])
def test_a_scratch_folder_its_maker_was_killed_making_goes_quietly(
    tmp_path: Path, owner: bytes | None
) -> None:
    first_version(tmp_path)
    fresh = tmp_path / ".run.mcap.k1ll3d.new"  # killed before its owner was written
    fresh.mkdir()
    if owner is not None:
        (fresh / "owner.json").write_bytes(owner)
    found, notes = after_recovery(tmp_path)
    assert found == {0}
    assert notes == []
    assert hidden(tmp_path) == []
