"""The problem lines of a reading, worded in one place for every report."""

from __future__ import annotations

from pathlib import Path

from evlog.pipeline import SENSOR_REFUSED, RunSummary
from evlog.recording import ReadingStats


def _stats() -> ReadingStats:
    stats = ReadingStats(frames=3, world_frame="map", damage="chunk at byte 90 unreadable")
    stats.lost["/scan"] = (24, 26)
    stats.skip("duplicate stamp")
    stats.skip("duplicate stamp")
    stats.bad("/scan", "NaN range", 5)
    return stats


def test_each_problem_has_one_line() -> None:
    assert _stats().problem_lines() == [
        "damaged recording: chunk at byte 90 unreadable",
        "/scan: read 24 of the 26 messages the index lists",
        "skipped 2 frame(s): duplicate stamp",
        "/scan: 5 x NaN range",
    ]
    assert ReadingStats().problem_lines() == []


def test_the_summary_heads_the_problems() -> None:
    stats = _stats()
    assert stats.lines() == ["3 frames in world frame 'map'", *stats.problem_lines()]


def test_a_run_adds_its_refused_frames_with_the_first_error() -> None:
    summary = RunSummary(Path("in.mcap"), Path("out.mcap"), reading=_stats(), refused=4)
    summary.examples[SENSOR_REFUSED] = "bad beam count"
    assert summary.problems() == [
        "damaged recording: chunk at byte 90 unreadable",
        "/scan: read 24 of the 26 messages the index lists",
        "skipped 2 frame(s): duplicate stamp",
        f"skipped 4 frame(s): {SENSOR_REFUSED} (first: bad beam count)",
        "/scan: 5 x NaN range",
    ]
    assert RunSummary(Path("in.mcap"), Path("out.mcap")).problems() == []
