"""Every command shown in README.md and docs/*.md runs as shown, in order, after ``make run``.

The pages are read in order (README.md first, then docs/*.md by name) and their
commands run in a folder holding a copy of sample_data/, as a reader would type them
from the repository's folder. What counts as a command, and what as its output:

- in a ```sh block, each line that begins with ``evlog `` (``# ...`` comments and a
  final ``> FILE`` redirection allowed);
- in a plain ``` block, each line that begins with ``$ `` (evlog or another shell
  command: ``cut``, ``python -c``); the lines after it, up to the next ``$ `` line,
  are its output (none: not shown, not compared); ``$ echo $?`` then the number
  gives the last command's exit code;
- a plain ``` block right after a ```sh block of one command is that command's output.

Output is compared line by line, runs of spaces counting as one (a table's rule of
dashes as any such rule): a line ``...``
stands for any number of lines, ``...`` inside a line for any text, and the run's
wall time, rate and sizes (``in 5.3 s (5 frames/s, 4.7x real time)``, ``(60.5 KiB)``)
for any value. Commands on the reader's own files (:data:`READERS_FILES`) are not run.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.runs.run_reader import read_run_info

ROOT = Path(__file__).resolve().parents[2]
PAGES = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))
READERS_FILES = frozenset({"my_robot.bag", "corridor_odom_hokuyo.bag", "leg_benchmark_moving.bag"})
"""Inputs the pages show as the reader's own: their commands are examples, not run. A
real recording's commands take minutes here: tests/check/test_leg_benchmark.py (slow)
runs the leg benchmark's as docs/export_check.md shows them."""

_WALL = (
    (re.compile(r"in \d+(\.\d+)? s \(\d+ frames?/s, \d+(\.\d+)?x real time\)"), "in <wall>"),
    (re.compile(r"\(\d+(\.\d+)? (B|KiB|MiB|GiB)\)"), "(<size>)"),
)


@dataclass
class Command:
    where: str
    line: str
    output: list[str] | None = None
    exit_code: int = 0
    words: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.words = shlex.split(self.line, comments=True)


def _blocks(page: Path) -> list[tuple[str, int, list[str]]]:
    """The page's fenced blocks: (language, line number of the first line, lines)."""
    blocks = []
    language: str | None = None
    start = 0
    body: list[str] = []
    for number, line in enumerate(page.read_text().splitlines(), start=1):
        if line.startswith("```"):
            if language is None:
                language, start, body = line[3:].strip(), number + 1, []
            else:
                blocks.append((language, start, body))
                language = None
        elif language is not None:
            body.append(line)
    return blocks


def _dollar_commands(where: str, start: int, body: list[str]) -> list[Command]:
    """The ``$ `` lines of a plain block, each with the lines after it as its output."""
    found: list[Command] = []
    lines = iter(enumerate(body))
    for i, line in lines:
        if line == "$ echo $?":
            found[-1].exit_code = int(next(lines)[1])
        elif line.startswith("$ "):
            found.append(Command(f"{where}:{start + i}", line[2:], []))
        elif found and found[-1].output is not None:
            found[-1].output.append(line)
    for command in found:
        if command.output is not None and not any(line.strip() for line in command.output):
            command.output = None  # shown without its output
    return found


def page_commands(page: Path) -> list[Command]:
    """The commands of ``page`` with the output and exit code it shows for them."""
    found: list[Command] = []
    after_sh: Command | None = None
    for language, start, body in _blocks(page):
        if language == "sh":
            here = [
                Command(f"{page.name}:{start + i}", line)
                for i, line in enumerate(body)
                if line.startswith("evlog ")
            ]
            found.extend(here)
            after_sh = here[0] if len(here) == 1 else None
        elif not language and any(line.startswith("$ ") for line in body):
            found.extend(_dollar_commands(page.name, start, body))
            after_sh = None
        else:
            if not language and after_sh is not None:
                after_sh.output = body
            after_sh = None
    return found


def _normal(line: str) -> str:
    for pattern, placeholder in _WALL:
        line = pattern.sub(placeholder, line)
    return "---" if set(line.strip()) == {"-"} else " ".join(line.split())


def _pattern(line: str) -> re.Pattern[str]:
    return re.compile(".*".join(re.escape(part) for part in _normal(line).split("...")))


def matches(shown: list[str], printed: list[str]) -> bool:
    """Whether ``printed`` is what ``shown`` shows (``...`` lines: any lines)."""
    want = [_normal(line) for line in shown if line.strip()]
    got = [_normal(line) for line in printed if line.strip()]

    def match(i: int, j: int) -> bool:
        if i == len(want):
            return j == len(got)
        if want[i] == "...":
            return any(match(i + 1, k) for k in range(j, len(got) + 1))
        return (
            j < len(got) and _pattern(want[i]).fullmatch(got[j]) is not None and match(i + 1, j + 1)
        )

    return match(0, 0)


def _run(command: Command) -> tuple[int, str]:
    """Run ``command`` in the current folder: its exit code and what it printed."""
    words = command.words
    if words[0] != "evlog":
        path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
        done = subprocess.run(
            command.line, shell=True, capture_output=True, text=True, env={**os.environ,
            "PATH": path}, check=False,
        )  # fmt: skip
        return done.returncode, done.stdout + done.stderr
    target = None
    if len(words) > 2 and words[-2] == ">":
        words, target = words[:-2], Path(words[-1])
    result = CliRunner().invoke(cli, words[1:])
    if target is not None:
        target.write_text(result.stdout)
        return result.exit_code, result.stderr
    return result.exit_code, result.output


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


def test_the_pages_commands_run_as_shown_in_order_after_make_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copytree(ROOT / "sample_data", tmp_path / "sample_data")
    monkeypatch.chdir(tmp_path)
    for args in _recipe("run"):
        assert CliRunner().invoke(cli, args).exit_code == 0, args
    ran = []
    for page in PAGES:
        for command in page_commands(page):
            if READERS_FILES & {Path(word).name for word in command.words}:
                continue
            exit_code, printed = _run(command)
            assert exit_code == command.exit_code, (command.where, command.line, printed)
            if command.output is not None:
                assert matches(command.output, printed.splitlines()), (
                    f"{command.where}: {command.line}\nshown:\n"
                    + "\n".join(command.output)
                    + f"\nprinted:\n{printed}"
                )
            ran.append(command.words[1] if command.words[0] == "evlog" else command.words[0])
    # the sample's run still holds the cell make run tracked
    config = read_run_info(Path("out/paper.run.mcap")).config
    assert config["timeline"]["cells"] == [[36, 28]], "out/paper.run.mcap lost its tracked cell"
    assert {"process", "check", "replay", "export", "info", "simulate"} <= set(ran), ran


def test_the_comparison_allows_placeholders_and_nothing_else() -> None:
    shown = ["a.mcap: 26 frames (0 skipped) in 5.3 s (5 frames/s, 4.7x real time) -> r (60.5 KiB)"]
    assert matches(
        shown,
        ["a.mcap: 26 frames (0 skipped) in 1.0 s (26 frames/s, 25.0x real time) -> r (1 MiB)"],
    )
    assert not matches(
        shown,
        ["a.mcap: 25 frames (0 skipped) in 1.0 s (26 frames/s, 25.0x real time) -> r (1 MiB)"],
    )
    assert matches(["x", "...", "z"], ["x", "y1", "y2", "z"])
    assert matches(["x", "...", "z"], ["x", "z"])
    assert not matches(["x", "z"], ["x", "y", "z"])
    assert matches(["6 frames, ... threshold"], ["6   frames, 6.00 s   threshold"])
    assert not matches(["12 frames, 12.00 s"], ["11 frames, 11.00 s"])


def test_the_parser_finds_commands_outputs_and_exit_codes(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "```sh\nevlog info a.mcap   # a comment\n```\n\n```\nshown\n```\n\n"
        "```sh\nevlog process --print-config > c.yaml\nevlog info b.mcap\n```\n\n"
        "```\nnot output\n```\n\n"
        "```\n$ evlog check r.mcap --expect e.yaml\n...\nfailed\n$ echo $?\n1\n"
        "$ cut -f1 x\ny\n```\n"
    )
    commands = page_commands(page)
    assert [c.words for c in commands] == [
        ["evlog", "info", "a.mcap"],
        ["evlog", "process", "--print-config", ">", "c.yaml"],
        ["evlog", "info", "b.mcap"],
        ["evlog", "check", "r.mcap", "--expect", "e.yaml"],
        ["cut", "-f1", "x"],
    ]
    assert [c.output for c in commands] == [["shown"], None, None, ["...", "failed"], ["y"]]
    assert [c.exit_code for c in commands] == [0, 0, 0, 1, 0]


def test_no_page_waits_to_be_merged_elsewhere() -> None:
    for page in PAGES:
        assert "to be merged" not in page.read_text(), page


def _anchors(page: Path) -> set[str]:
    """The page's headings as GitHub makes their anchors."""
    return {
        re.sub(r"[^\w\- ]", "", line.lstrip("#").strip().lower()).replace(" ", "-")
        for line in page.read_text().splitlines()
        if line.startswith("#")
    }


def test_every_link_of_the_pages_leads_to_a_file_and_heading() -> None:
    pages = [*PAGES, ROOT / "CHANGES.md", ROOT / "bench" / "README.md"]
    broken = []
    for page in pages:
        for link in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if link.startswith(("http://", "https://")):
                continue
            name, _, anchor = link.partition("#")
            target = (page.parent / name) if name else page
            if not target.exists():
                broken.append(f"{page.name}: {link} (no such file)")
            elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
                broken.append(f"{page.name}: {link} (no such heading)")
    assert broken == []
