"""No output of any command replaces one of its inputs, whatever --force says.

The same path, a symbolic link to an input, a hard link to it (the same inode), an
output inside an input bag folder and a folder holding an input are all refused
with exit 2 and one line, before anything is written; the inputs keep their bytes.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.output.atomic import ReplacesInputError, atomic_outputs, refuse_replacing_inputs

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def invoke(*args: str | Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def digests(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (links as what they point to) and its SHA-256."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        if p.is_file()
        else "folder"
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Copies of the samples and a run of the paper sample, tracking one cell."""
    folder = tmp_path_factory.mktemp("inputs")
    for name in ("paper.mcap", "paper.yaml", "paper.expect.yaml"):
        shutil.copy(SAMPLES / name, folder / name)
    shutil.copytree(SAMPLES / "paper_ros2", folder / "paper_ros2")
    code, _, err = invoke(
        "process", folder / "paper.mcap", "-o", folder / "paper.run.mcap", "--cell", "36,28"
    )
    assert code == 0, err
    (folder / "evlog.yaml").write_text("filter:\n  gamma: 0.3\n")
    return folder


def _same(work: Path, name: str) -> Path:
    return work / name


def _symlink(work: Path, name: str) -> Path:
    link = work / "links" / f"link-to-{name}"
    link.parent.mkdir(exist_ok=True)
    if not link.is_symlink():
        link.symlink_to(work / name)
    return link


def _hard_link(work: Path, name: str) -> Path:
    link = work / "links" / f"hard-{name}"
    link.parent.mkdir(exist_ok=True)
    if not link.exists():
        os.link(work / name, link)
    return link


LINKS: dict[str, Callable[[Path, str], Path]] = {
    "same path": _same,
    "symbolic link": _symlink,
    "hard link": _hard_link,
}


def _refused(work: Path, args: list[str | Path], what: str, *, force: bool = True) -> None:
    before = digests(work)
    code, out, err = invoke(*args, *(["--force"] if force else []))
    assert code == 2, (args, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("evlog: error: "), err
    assert what in lines[0], err
    assert "even with --force" in lines[0], err
    assert "Traceback" not in err
    assert digests(work) == before  # nothing replaced, nothing written


@pytest.mark.parametrize("link", LINKS)
def test_process_refuses_to_write_its_run_over_the_recording(work: Path, link: str) -> None:
    """``process paper.mcap -o paper.mcap --force`` leaves the recording as it was."""
    target = LINKS[link](work, "paper.mcap")
    _refused(work, ["process", work / "paper.mcap", "-o", target], "paper.mcap")


@pytest.mark.parametrize("link", LINKS)
def test_process_refuses_an_output_over_its_config_file(work: Path, link: str) -> None:
    target = LINKS[link](work, "evlog.yaml")
    args: list[str | Path] = [
        "process",
        work / "paper.mcap",
        "-o",
        work / "r.mcap",
        "--config",
        work / "evlog.yaml",
    ]
    # the run MCAP over the config, then a CSV table over it
    _refused(work, ["process", work / "paper.mcap", "-o", target, "--config", work / "evlog.yaml"],
             "evlog.yaml")  # fmt: skip
    tables = work / "tables"
    tables.mkdir(exist_ok=True)
    frames = tables / "frames.csv"
    if not frames.exists():
        os.link(work / "evlog.yaml", frames)
    _refused(work, [*args, "--csv", tables], "evlog.yaml")


def test_process_refuses_an_output_inside_an_input_bag_folder(work: Path) -> None:
    bag = work / "paper_ros2"
    _refused(work, ["process", bag, "-o", bag / "run.mcap"], "lies inside the input")
    _refused(work, ["process", bag, "-o", work / "r.mcap", "--csv", bag], "lies inside the input")


def test_a_batch_refuses_a_run_over_another_of_its_inputs(work: Path) -> None:
    """``paper.mcap`` makes ``runs/paper.run.mcap``, which is the batch's second input."""
    runs = work / "runs"
    runs.mkdir(exist_ok=True)
    shutil.copy(work / "paper.mcap", runs / "paper.run.mcap")  # a recording, oddly named
    _refused(work, ["process", work / "paper.mcap", runs / "paper.run.mcap", "-o", runs],
             "paper.run.mcap")  # fmt: skip


@pytest.mark.parametrize("link", LINKS)
def test_replay_refuses_to_write_over_its_run(work: Path, link: str) -> None:
    target = LINKS[link](work, "paper.run.mcap")
    _refused(work, ["replay", work / "paper.run.mcap", "-o", target, "--set", "filter.gamma=0.2"],
             "paper.run.mcap")  # fmt: skip


def test_replay_refuses_its_tables_over_its_inputs(work: Path) -> None:
    run = work / "paper.run.mcap"
    tables = work / "replay-tables"
    tables.mkdir(exist_ok=True)
    comparison = tables / "comparison.csv"
    if not comparison.exists():
        os.link(run, comparison)
    _refused(work, ["replay", run, "--set", "filter.gamma=0.2", "--csv", tables], "paper.run.mcap")
    _refused(work, ["replay", run, "-o", work / "evlog.yaml", "--config", work / "evlog.yaml"],
             "evlog.yaml")  # fmt: skip


@pytest.mark.parametrize("link", LINKS)
def test_export_refuses_to_write_over_its_run(work: Path, link: str) -> None:
    """``-o DIR --format csv`` writes ``DIR/timeline.csv``: here the run, or a link to it."""
    folder = work / f"export-{link.replace(' ', '-')}"
    folder.mkdir(exist_ok=True)
    target = folder / "timeline.csv"
    run = work / "paper.run.mcap"
    if not (target.exists() or target.is_symlink()):
        if link == "same path":
            shutil.copy(run, target)  # a run named timeline.csv, exported into its folder
        elif link == "symbolic link":
            target.symlink_to(run)
        else:
            os.link(run, target)
    source = target if link == "same path" else run
    _refused(work, ["export", source, "-o", folder, "--format", "csv"], "timeline.csv")


def test_simulate_refuses_to_write_over_its_scenario(work: Path) -> None:
    scenario = work / "paper.yaml"
    _refused(work, ["simulate", scenario, "-o", scenario], "paper.yaml")
    _refused(work, ["simulate", scenario, "-o", _hard_link(work, "paper.yaml")], "paper.yaml")
    # a bag folder output replacing the folder that holds the scenario
    _refused(work, ["simulate", scenario, "-o", work, "--format", "ros2"], "holds the input")


def test_check_refuses_its_junit_report_over_its_inputs(work: Path) -> None:
    run, expect = work / "paper.run.mcap", work / "paper.expect.yaml"
    # check has no --force: its report is always replaced, but never over an input
    _refused(
        work, ["check", run, "--expect", expect, "--junit", run], "paper.run.mcap", force=False
    )
    _refused(work, ["check", run, "--expect", expect, "--junit", expect], "paper.expect.yaml",
             force=False)  # fmt: skip


def test_an_output_beside_the_inputs_is_fine(work: Path, tmp_path: Path) -> None:
    """What is refused is replacing an input, not writing next to it."""
    code, _, err = invoke(
        "process", work / "paper.mcap", "-o", work / "other.run.mcap", "--force",
        "--config", work / "evlog.yaml", "--csv", work / "csv",
    )  # fmt: skip
    assert code == 0, err
    refuse_replacing_inputs(tmp_path / "new" / "deep" / "x.mcap", [work / "paper.mcap"])


def test_the_library_refuses_too_before_anything_is_written(work: Path) -> None:
    target = work / "paper.mcap"
    before = target.read_bytes()
    with (  # noqa: PT012
        pytest.raises(ReplacesInputError, match="is an input of this command"),
        atomic_outputs(force=True, inputs=[target]) as outputs,
    ):
        outputs.path(work / "fine.csv").write_text("x")
        outputs.path(target).write_bytes(b"lost")
    assert target.read_bytes() == before
    assert not (work / "fine.csv").exists()
