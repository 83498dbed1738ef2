"""Atomic outputs: several targets put in place together, or none; inputs never replaced."""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import Any

import pytest

from evlog.errors import OutputError
from evlog.output.atomic import (
    ReplacesInputError,
    atomic_output,
    atomic_outputs,
    refuse_replacing_inputs,
)


def everything(folder: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def test_every_target_appears_only_when_the_block_ends(tmp_path: Path) -> None:
    with atomic_outputs(force=False) as outputs:
        for name in ("a.png", "b.png", "sub/c.csv"):
            outputs.path(tmp_path / name).write_text(name)
            assert not (tmp_path / name).exists()
    assert everything(tmp_path) == {
        "a.png": b"a.png", "b.png": b"b.png", "sub": None, "sub/c.csv": b"sub/c.csv",
    }  # fmt: skip


def test_a_failure_keeps_the_old_files_and_writes_nothing(tmp_path: Path) -> None:
    (tmp_path / "a.png").write_text("old a")
    before = everything(tmp_path)
    with pytest.raises(RuntimeError), atomic_outputs(force=True) as outputs:  # noqa: PT012
        outputs.path(tmp_path / "a.png").write_text("new a")
        outputs.path(tmp_path / "new" / "b.png").write_text("new b")
        raise RuntimeError
    assert everything(tmp_path) == before  # the folder made for b.png went too


def test_the_folders_made_for_the_outputs_go_with_them(tmp_path: Path) -> None:
    """``-o out/run.mcap --csv out/csv``: ``out/csv`` is made inside ``out``, made too."""
    with pytest.raises(RuntimeError), atomic_outputs(force=False) as outputs:  # noqa: PT012
        outputs.path(tmp_path / "out" / "run.mcap").write_text("run")
        outputs.path(tmp_path / "out" / "csv" / "frames.csv").write_text("table")
        raise RuntimeError
    assert everything(tmp_path) == {}


def test_a_failure_in_the_middle_of_the_commit_puts_the_old_files_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in ("a", "b", "c"):
        (tmp_path / name).write_text(f"old {name}")
    before = everything(tmp_path)
    real = os.replace

    def replace(source: Any, target: Any) -> None:
        if Path(target) == tmp_path / "b":  # a in place, b's old one kept: b fails
            raise OSError(28, "No space left on device")
        real(source, target)

    monkeypatch.setattr("evlog.output.atomic.os.replace", replace)
    with (  # noqa: PT012
        pytest.raises(OutputError, match="b: cannot write: No space left"),
        atomic_outputs(force=True) as outputs,
    ):
        for name in ("a", "b", "c"):
            outputs.path(tmp_path / name).write_text(f"new {name}")
    monkeypatch.undo()
    assert everything(tmp_path) == before


def test_an_interrupt_during_the_commit_waits_and_undoes_it(tmp_path: Path) -> None:
    """SIGINT while the targets are put in place: deferred, the commit undone, then raised."""
    (tmp_path / "a").write_text("old a")
    before = everything(tmp_path)
    real = os.replace

    def replace(source: Any, target: Any) -> None:
        real(source, target)
        if Path(target).name == "a":
            os.kill(os.getpid(), signal.SIGINT)  # noted until the commit is undone

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("evlog.output.atomic.os.replace", replace)
        with pytest.raises(KeyboardInterrupt), atomic_outputs(force=True) as outputs:  # noqa: PT012
            outputs.path(tmp_path / "a").write_text("new a")
            outputs.path(tmp_path / "b").write_text("new b")
    assert everything(tmp_path) == before


def test_a_folder_and_a_file_replace_each_other(tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x.db3").write_text("old")
    (tmp_path / "file").write_text("old")
    with atomic_output(tmp_path / "bag", force=True) as scratch:
        scratch.write_text("now a file")
    with atomic_output(tmp_path / "file", force=True) as scratch:
        scratch.mkdir()
        (scratch / "y.db3").write_text("now a folder")
    assert everything(tmp_path) == {
        "bag": b"now a file", "file": None, "file/y.db3": b"now a folder",
    }  # fmt: skip


def test_an_existing_target_needs_force(tmp_path: Path) -> None:
    (tmp_path / "a").write_text("old")
    with pytest.raises(OutputError, match="exists already"), atomic_outputs(force=False) as out:
        out.path(tmp_path / "a")
    assert everything(tmp_path) == {"a": b"old"}


def test_inputs_by_identity(tmp_path: Path) -> None:
    source = tmp_path / "rec.mcap"
    source.write_text("recording")
    bag = tmp_path / "bag"
    bag.mkdir()
    (tmp_path / "soft.mcap").symlink_to(source)
    os.link(source, tmp_path / "hard.mcap")
    (tmp_path / "linked_bag").symlink_to(bag)
    refused = {
        source: "is an input of this command",
        tmp_path / "soft.mcap": "(through a symbolic link)",
        tmp_path / "hard.mcap": "(a hard link to the same file)",
        tmp_path / "." / "rec.mcap": "is an input of this command",
        bag / "run.mcap": "lies inside the input",
        tmp_path / "linked_bag" / "deep" / "run.mcap": "lies inside the input",
        tmp_path: "holds the input",
    }
    for target, why in refused.items():
        with pytest.raises(ReplacesInputError, match=why.replace("(", r"\(").replace(")", r"\)")):
            refuse_replacing_inputs(target, [source, bag])
    for fine in (tmp_path / "other.mcap", tmp_path / "rec.mcap.csv", tmp_path / "new" / "x"):
        refuse_replacing_inputs(fine, [source, bag])
    refuse_replacing_inputs(source, [tmp_path / "missing.mcap"])  # a missing input harms nothing


@pytest.mark.parametrize("where", ["sub", "."])
def test_a_sigterm_just_as_the_scratch_folder_is_made_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, where: str
) -> None:
    """A real SIGTERM, raised the instant the scratch folder gets its name (a batch
    stopped while a worker starts a job): the folder goes, as any later one would."""
    from evlog.interrupts import Terminated, terminate_as_interrupt  # noqa: PLC0415

    real = os.rename

    def rename_then_sigterm(source: Any, target: Any) -> None:
        real(source, target)
        if str(target).endswith(".tmp"):
            signal.raise_signal(signal.SIGTERM)

    monkeypatch.setattr(os, "rename", rename_then_sigterm)
    with (
        terminate_as_interrupt(),
        pytest.raises(Terminated),
        atomic_outputs(force=False) as outputs,
    ):
        outputs.path(tmp_path / where / "run.mcap").write_text("never")
    monkeypatch.undo()
    assert everything(tmp_path) == {}
