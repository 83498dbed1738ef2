"""An interrupted export leaves the folder as it was.

``timeout -s INT 5 evlog export RUN -o DIR --format png`` said "no partial output
left behind" and left 10 PNGs; running it again then failed with "exists already".
Export now writes every file under a temporary name and puts them in place together:
a real ``evlog export`` subprocess is interrupted while it writes, for every format.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def everything(folder: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
        for p in sorted(folder.rglob("*"))
    }


def _scratch_files(folder: Path, suffix: str) -> int:
    """Files ending in ``suffix`` inside the export's temporary folders."""
    return sum(
        1 for scratch in folder.glob(".*.tmp") for p in scratch.rglob(f"*{suffix}") if p.is_file()
    )


def _interrupt(args: list[str], folder: Path, *, written: str | None) -> tuple[int, str]:
    """Run ``evlog export ARGS`` and send SIGINT while it writes into ``folder``.

    ``written``: wait for two files with this suffix in the temporary folder (png);
    None: for the temporary folder itself, then a moment more (the frames are read).
    """
    child = subprocess.Popen(
        [sys.executable, "-m", "evlog", "export", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while True:
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the export never started writing"
        if written is not None and _scratch_files(folder, written) >= 2:
            break
        if written is None and any(folder.glob(".*.tmp")):
            time.sleep(0.3)
            break
        time.sleep(0.01)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=120)
    return child.returncode, err


def _precious(folder: Path, names: list[str]) -> dict[str, bytes | None]:
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        (folder / name).write_bytes(b"precious " + name.encode())
    return everything(folder)


def test_an_interrupted_png_export_keeps_what_was_there(paper_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "pictures"
    before = _precious(out, ["label_map_0020.png", "notes.txt"])
    code, err = _interrupt(
        [str(paper_run), "-o", str(out), "--format", "png", "--force"], out, written=".png"
    )
    assert code == 130, err
    assert "evlog: interrupted by SIGINT: no partial output left behind" in err
    assert "Traceback" not in err
    assert everything(out) == before  # no new picture, the old one as it was


def test_after_an_interrupt_the_same_export_runs_again(paper_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "new" / "pictures"
    code, err = _interrupt([str(paper_run), "-o", str(out), "--format", "png"], out, written=".png")
    assert code == 130, err
    assert not (tmp_path / "new").exists()  # the folders made for it went too
    result = CliRunner().invoke(cli, ["export", str(paper_run), "-o", str(out), "--format", "png"])
    assert result.exit_code == 0, result.output  # no "exists already"
    assert len(list(out.glob("label_map_*.png"))) == 26


@pytest.fixture(scope="module")
def long_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The corridor (600 frames of 400 x 400 cells), every 10th grid kept: exports of
    it take seconds, long enough to be interrupted."""
    run = tmp_path_factory.mktemp("corridor") / "corridor.run.mcap"
    result = CliRunner().invoke(
        cli,
        ["process", str(SAMPLES / "corridor.mcap"), "-o", str(run), "-q",
         "--set", "output.every=10", "--set", "output.perception=false"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return run


@pytest.mark.parametrize(
    ("fmt", "target", "extra"),
    [
        ("gif", "label_map.gif", []),
        ("npz", "grids.npz", ["--field", "m:Hs"]),
        ("csv", "timeline.csv", ["--cell", "200,200"]),
    ],
)
def test_an_interrupted_export_of_one_file_keeps_the_old_one(
    long_run: Path, tmp_path: Path, fmt: str, target: str, extra: list[str]
) -> None:
    out = tmp_path / "export"
    before = _precious(out, [target])
    code, err = _interrupt(
        [str(long_run), "-o", str(out), "--format", fmt, "--force", *extra], out, written=None
    )
    assert code == 130, err
    assert "no partial output left behind" in err
    assert everything(out) == before
