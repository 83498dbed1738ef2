"""The README's commands work in the order they are written, after ``make run``.

Issue 14.6: ``make test`` replaced the ``out/paper.run.mcap`` that ``make run`` wrote
(its tracked cell lost), and the README's export then failed with "timeline.csv
exists already". The Makefile's recipes are read with ``make -n``; the commands of
``make run``, of the paper's ``check-samples`` and then every ``evlog`` command of
the README and of docs/export_check.md whose inputs exist are run in a folder
holding the samples, in order. Each must succeed (or exit as the page says).
"""

from __future__ import annotations

import shlex
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.output.run_reader import read_run_info

ROOT = Path(__file__).resolve().parents[2]
PAGES = (ROOT / "README.md", ROOT / "docs" / "commands.md", ROOT / "docs" / "export_check.md")


@dataclass(frozen=True)
class Command:
    where: str
    args: list[str]
    exit_code: int = 0


def _recipe(*targets: str) -> list[list[str]]:
    """The evlog commands ``make -n TARGETS`` would run, as argument lists."""
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    text = subprocess.run(
        ["make", "-n", "-s", *targets], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    commands = []
    for line in text.replace("\\\n", " ").splitlines():
        words = shlex.split(line)
        if words and words[0].endswith("/evlog"):
            commands.append(words[1:])
    return commands


def _page_commands(page: Path) -> list[Command]:
    """``evlog ...`` lines of the page's ``sh`` blocks and ``$ evlog ...`` lines.

    A ``$ echo $?`` after a command gives its expected exit code (the line after it).
    """
    lines = page.read_text().splitlines()
    found: list[Command] = []
    block = None
    for number, line in enumerate(lines):
        if line.startswith("```"):
            block = None if block is not None else line[3:].strip()
            continue
        text = line.removeprefix("$ ") if line.startswith("$ ") else line
        if block is None or not text.startswith("evlog ") or (block != "sh" and text == line):
            if line == "$ echo $?" and found:
                last = found[-1]
                found[-1] = Command(last.where, last.args, int(lines[number + 1]))
            continue
        words = shlex.split(text, comments=True)
        found.append(Command(f"{page.name}:{number + 1}", words[1:]))
    return found


def _inputs_exist(args: list[str]) -> bool:
    """Whether the command's first argument (its input) exists: else it is a sketch
    (``rec.mcap``, ``a.mcap b_ros2/``) that needs the reader's own files."""
    positional = [a for a in args[1:] if not a.startswith("-")]
    return bool(positional) and Path(positional[0]).exists()


def test_check_samples_writes_into_a_folder_of_its_own() -> None:
    run = _recipe("run")
    samples = _recipe("check-samples")
    assert run, "make run has no evlog command"
    assert len(samples) == 8  # process and check of each of the four samples
    outputs = [a[i + 1] for a in samples for i, w in enumerate(a) if w in {"-o", "--junit"}]
    assert outputs
    assert all(o.startswith("out/check/") for o in outputs), outputs
    made_by_run = {a[i + 1] for a in run for i, w in enumerate(a) if w in {"-o", "--csv"}}
    assert made_by_run == {"out/paper.run.mcap", "out/paper"}


def test_the_readme_commands_work_in_order_after_make_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(ROOT / "sample_data", tmp_path / "sample_data")
    monkeypatch.chdir(tmp_path)
    paper_check = _recipe("check-sample-paper")
    commands = [
        *(Command("make run", a) for a in _recipe("run")),
        *(Command("make check-sample-paper", a) for a in paper_check),
        *(c for page in PAGES for c in _page_commands(page)),
    ]
    ran = []
    for command in commands:
        if not _inputs_exist(command.args):
            continue
        result = CliRunner().invoke(cli, command.args)
        assert result.exit_code == command.exit_code, (command, result.output)
        ran.append(" ".join(command.args[:1]))
    # the sample's run still holds the cell make run tracked
    config = read_run_info(Path("out/paper.run.mcap")).config
    assert config["timeline"]["cells"] == [[36, 28]], "out/paper.run.mcap lost its tracked cell"
    assert {"process", "check", "replay", "export", "info", "simulate"} <= set(ran), ran


def test_the_export_and_check_page_is_a_page_of_its_own() -> None:
    """Issue 14.17: it began "Sections for the README (to be merged there)"."""
    text = (ROOT / "docs" / "export_check.md").read_text()
    assert text.startswith("# Exporting and checking runs")
    assert "to be merged" not in text
    assert "Sections for the README" not in text
