"""replay's compare table on long runs: the frames that changed and a summary.

``--all`` prints every frame.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

import evlog.cli.replay as replay_cli
from evlog.cli import cli
from evlog.cli.replay import shown_rows
from evlog.config import load_config
from evlog.pipeline import process_recording
from evlog.run_replay import FrameChange


def _changes(changed: set[int], frames: int = 600) -> list[FrameChange]:
    return [
        FrameChange(i, 10**9 * i, 3 if i in changed else 0, 0.5 if i in changed else 0.0)
        for i in range(frames)
    ]


def test_a_short_run_shows_every_frame() -> None:
    frames = _changes({3}, frames=30)
    assert shown_rows(frames, show_all=False) == (frames, None)


def test_a_long_run_shows_the_frames_that_changed() -> None:
    frames = _changes({10, 11, 400})
    rows, note = shown_rows(frames, show_all=False)
    assert [r.frame for r in rows if isinstance(r, FrameChange)] == [10, 11, 400]
    assert note == "(the 3 that changed, of 600 frames; 597 unchanged; --all shows every frame)"


def test_many_changes_show_the_first_and_last_few() -> None:
    frames = _changes(set(range(100, 300)))
    rows, note = shown_rows(frames, show_all=False)
    assert rows[5] == 190  # the changed frames left out
    shown = [r.frame for r in rows if isinstance(r, FrameChange)]
    assert shown == [100, 101, 102, 103, 104, 295, 296, 297, 298, 299]
    assert note is not None
    assert "first and last 5 of the 200 that changed" in note


def test_all_shows_every_frame() -> None:
    frames = _changes(set(range(100, 300)))
    assert shown_rows(frames, show_all=True) == (frames, None)


def test_a_mass_change_alone_counts_as_a_change() -> None:
    frames = _changes(set())
    frames[7] = FrameChange(7, 7, 0, 1e-6)
    rows, _ = shown_rows(frames, show_all=False)
    assert rows == [frames[7]]


@pytest.fixture(scope="module")
def run(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    target = tmp_path_factory.mktemp("table") / "run.mcap"
    # the figures below are those of the paper's step taken literally
    process_recording(recordings["mcap"], target, load_config(overrides=["filter.decay=per_frame"]))
    return target


def _table(output: str) -> list[str]:
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("frame"))
    return [line for line in lines[start + 1 :] if not line.startswith(("(", "26 frames"))]


def test_the_cli_condenses_a_long_table(run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(replay_cli, "TABLE_LIMIT", 10)  # the paper run's 26 frames are "long"
    args = ["replay", str(run), "--set", "filter.delta_t=3"]
    output = CliRunner().invoke(cli, args).output
    table = _table(output)
    assert len(table) == 11  # 5 changed frames, "...", 5 more
    assert "more changed frames" in table[5]
    assert "; 3 unchanged; --all shows every frame)" in output
    assert "26 frames compared, 15 with label changes (frames 3 to 17)" in output
    assert "largest mass difference 0.964758 at frame 15" in output
    every = CliRunner().invoke(cli, [*args, "--all"]).output
    assert len(_table(every)) == 26
    assert "--all shows" not in every


def test_the_paper_run_is_short_enough_to_show_whole(run: Path) -> None:
    output = CliRunner().invoke(cli, ["replay", str(run), "--set", "filter.delta_t=3"]).output
    assert len(_table(output)) == 26
