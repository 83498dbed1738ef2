"""``-v``: debug lines on stderr, for a user debugging a recording; stdout stays clean.

Without ``-v`` stderr is exactly what it was: the debug lines are the only difference.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from evlog.cli import cli

DEBUG_LINE = re.compile(r"^evlog(\.\w+)+: ")
"""A debug line: the module that says it, then what it says (``evlog.cli._logging.FORMAT``)."""


def run(*args: str) -> Result:
    return CliRunner().invoke(cli, list(args))


def debug_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if DEBUG_LINE.match(line)]


@pytest.fixture(scope="module")
def plain_and_verbose(
    recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory
) -> tuple[Result, Result]:
    out = tmp_path_factory.mktemp("verbose")
    source = str(recordings["mcap"])
    common = ["--set", "filter.gamma=0.2", "--cell", "25,25"]
    plain = run("process", source, "-o", str(out / "plain.run.mcap"), *common)
    verbose = run("-v", "process", source, "-o", str(out / "verbose.run.mcap"), *common)
    assert plain.exit_code == 0, plain.output
    assert verbose.exit_code == 0, verbose.output
    return plain, verbose


def test_without_v_no_debug_line(plain_and_verbose: tuple[Result, Result]) -> None:
    plain, _ = plain_and_verbose
    assert debug_lines(plain.stderr) == []
    assert debug_lines(plain.stdout) == []


def test_v_adds_only_debug_lines_to_stderr(plain_and_verbose: tuple[Result, Result]) -> None:
    plain, verbose = plain_and_verbose
    rest = [line for line in verbose.stderr.splitlines() if not DEBUG_LINE.match(line)]
    assert rest == plain.stderr.splitlines()
    assert debug_lines(verbose.stdout) == []
    closing = verbose.stdout.splitlines()
    assert len(closing) == 1
    assert closing[0].split(" in ")[0] == plain.stdout.split(" in ")[0]  # but the timing


def test_v_says_what_a_user_debugging_a_recording_needs(
    plain_and_verbose: tuple[Result, Result],
) -> None:
    lines = debug_lines(plain_and_verbose[1].stderr)
    text = "\n".join(lines)
    expected = [
        # the config's source of each value that is not its default
        "evlog.config: filter.gamma = 0.2 from --set filter.gamma=0.2 (default 0.4)",
        "evlog.config: timeline.cells = [[25, 25]] from --cell 25,25 (default [])",
        # the topic of each role and why; what is not read and why
        "evlog.recording.frames: depth: /scan (the only sensor_msgs/msg/LaserScan topic for depth)",
        (
            "evlog.recording.frames: /evlog/ground_truth (evlog_msgs/msg/GroundTruth, 26 "
            "messages) not read: evlog's own message (ground truth or results), not a sensor input"
        ),
        "evlog.recording.placer: world frame 'map': the frame of the map topic /map",
    ]
    for line in expected:
        assert line in lines, text
    # the grid and the cells it has
    assert re.search(r"^evlog\.grid_choice: grid 50 rows x 50 columns .* 2500 cells", text, re.M)
    # each stream's clock offset, against the depth topic's
    assert re.search(r"^evlog\.recording\.clocks: clock of /humans: header stamp - log time is "
                     r"[-+]\d+\.\d{3} s .*from /scan's: the same clock$", text, re.M)  # fmt: skip
    # every frame's pairing, with the stamps
    pairings = [line for line in lines if line.startswith("evlog.recording.frames: frame ")]
    assert len(pairings) == 26
    assert re.match(
        r"evlog\.recording\.frames: frame 0 at 1700000000\.\d{9} s: /scan; humans /humans "
        r"at 1700000000\.\d{9} s \([-+]\d+\.\d ms\); sound /odas/ssl at ",
        pairings[0],
    )
    # the writer's figures, at the end
    assert re.search(r"^evlog\.cli\._logging: \S+verbose\.run\.mcap: \d+ chunks \(zstd\), "
                     r"[\d.]+ [KM]iB of messages in [\d.]+ KiB", text, re.M)  # fmt: skip
    assert lines[-1].startswith("evlog.cli._logging: ")


def test_v_on_the_command_is_v_on_the_group(recordings: dict[str, Path], tmp_path: Path) -> None:
    result = run("process", str(recordings["mcap"]), "-o", str(tmp_path / "r.mcap"), "-v")
    assert result.exit_code == 0, result.output
    assert any("frames: frame 25 at" in line for line in debug_lines(result.stderr))
    info = run("info", str(recordings["mcap"]), "-v")
    assert info.exit_code == 0, info.output
    assert debug_lines(info.stdout) == []


def test_v_and_q_exclude_each_other(recordings: dict[str, Path], tmp_path: Path) -> None:
    for args in (["-v", "process", "-q"], ["process", "-v", "-q"]):
        result = run(*args, str(recordings["mcap"]), "-o", str(tmp_path / "r.mcap"))
        assert result.exit_code == 2
        assert "-v and -q exclude each other" in result.stderr
        assert not (tmp_path / "r.mcap").exists()


def test_the_next_command_is_quiet_again(recordings: dict[str, Path], tmp_path: Path) -> None:
    logger = logging.getLogger("evlog")
    handlers, level = list(logger.handlers), logger.level
    verbose = run("-v", "process", str(recordings["mcap"]), "-o", str(tmp_path / "a.mcap"))
    assert debug_lines(verbose.stderr)
    assert (logger.handlers, logger.level) == (handlers, level)
    plain = run("process", str(recordings["mcap"]), "-o", str(tmp_path / "b.mcap"))
    assert plain.exit_code == 0, plain.output
    assert debug_lines(plain.stderr) == []
