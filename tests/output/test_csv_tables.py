"""The CSV tables of a run join on ``stamp_ns`` with each other and with the MCAPs.

Stamps are the header stamps in integer nanoseconds
(``frames.csv`` once said ``1700000000.000902176`` for ``...902025``), ``t`` is exact
seconds since the first frame, and numbers print as their shortest round-trip
decimal (``0.6``, not ``0.600000024``; ``0``, not ``7.59959224e-08``).
"""

from __future__ import annotations

import csv
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader

from evlog.cli import cli
from evlog.evidence import FILTER_SETS, theta_name
from evlog.output.csv_tables import (
    FRAMES_COLUMNS,
    TIMELINE_COLUMNS,
    float32_text,
    float64_text,
    seconds_text,
)
from evlog.ros import ros2_typestore
from evlog.run_replay import COMPARISON_COLUMNS
from evlog.runs.run_reader import read_run_info, run_frames

CELL = (36, 28)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as stream:
        return list(csv.DictReader(stream))


def _log_and_header_stamps(path: Path, topic: str) -> list[tuple[int, int]]:
    """``(log time, message stamp)`` in ns of every message on ``topic`` of ``path``."""
    typestore = ros2_typestore()
    stamps = []
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, _, message in reader.iter_messages(topics=[topic]):
            assert schema is not None
            decoded: Any = typestore.deserialize_cdr(message.data, schema.name)
            # ROS messages' header stamp; foxglove_msgs/Grid's own timestamp
            stamp = decoded.header.stamp if hasattr(decoded, "header") else decoded.timestamp
            stamps.append((message.log_time, stamp.sec * 10**9 + stamp.nanosec))
    return stamps


@pytest.fixture(scope="module")
def tables(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper run with ``--csv`` and a tracked cell, and a replay's ``--csv``."""
    out = tmp_path_factory.mktemp("stamps")
    runner = CliRunner()
    result = runner.invoke(
        cli,
        ["process", str(recordings["mcap"]), "-o", str(out / "run.mcap"), "--csv",
         str(out / "csv"), "--cell", f"{CELL[0]},{CELL[1]}"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    result = runner.invoke(
        cli,
        ["replay", str(out / "run.mcap"), "--set", "filter.delta_t=3", "--csv",
         str(out / "replay")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return out


def test_the_headers_name_stamp_ns_t_and_the_sums(tables: Path) -> None:
    for path, columns in [
        (tables / "csv" / "frames.csv", FRAMES_COLUMNS),
        (tables / "csv" / "timeline.csv", TIMELINE_COLUMNS),
        (tables / "replay" / "comparison.csv", COMPARISON_COLUMNS),
    ]:
        header = path.read_text().splitlines()[0].split(",")
        assert header == list(columns)
        assert header[1:3] == ["stamp_ns", "t"]
    assert {"conflict_eq2_sum", "conflict_eq13_sum", "conflict_eq14_sum"} <= set(FRAMES_COLUMNS)
    assert "decision" in TIMELINE_COLUMNS


def test_stamps_join_across_the_tables_and_the_mcaps(
    tables: Path, recordings: dict[str, Path]
) -> None:
    frames = _rows(tables / "csv" / "frames.csv")
    timeline = _rows(tables / "csv" / "timeline.csv")
    comparison = _rows(tables / "replay" / "comparison.csv")
    replayed = _rows(tables / "replay" / "frames.csv")
    by_frame = {int(r["frame"]): int(r["stamp_ns"]) for r in frames}
    assert len(by_frame) == len(frames) == 26
    # every table gives a frame the same stamp
    for rows in (timeline, comparison, replayed):
        assert {int(r["frame"]): int(r["stamp_ns"]) for r in rows} == by_frame
        assert [r["t"] for r in rows] == [r["t"] for r in frames]
    # the run MCAP: log time and header stamp of each frame's messages are stamp_ns
    run = tables / "run.mcap"
    for topic in ("/evlog/frame_stats", "/evlog/perception", "/evlog/timeline"):
        stamps = _log_and_header_stamps(run, topic)
        assert stamps == [(s, s) for s in by_frame.values()], topic
    assert [f.stamp_ns for f in run_frames(read_run_info(run))] == list(by_frame.values())
    # the recording: each frame is a depth scan, by its header stamp
    scans = {header for _, header in _log_and_header_stamps(recordings["mcap"], "/scan")}
    assert set(by_frame.values()) <= scans
    # t: exact seconds since the first frame
    first = by_frame[0]
    for row in frames:
        assert Decimal(row["t"]) * 10**9 == int(row["stamp_ns"]) - first
    assert frames[0]["t"] == "0"


def test_numbers_are_their_shortest_round_trip_decimals(tables: Path) -> None:
    timeline = _rows(tables / "csv" / "timeline.csv")
    masses = [f"m:{theta_name(s)}" for s in FILTER_SETS]
    frames = list(run_frames(read_run_info(tables / "run.mcap")))
    for row, frame in zip(timeline, frames, strict=True):
        assert frame.masses is not None
        for i, name in enumerate(masses):
            value = float(np.float32(row[name]))
            assert value == frame.masses[i, CELL[0], CELL[1]]  # reads back exactly
            assert row[name] == float32_text(value)  # and in the fewest digits
            digits = row[name].partition("e")[0].replace("-", "").replace(".", "")
            assert len(digits.lstrip("0")) <= 9
        for name, text in row.items():
            if name.startswith(("bel:", "pl:")):
                assert text == float32_text(float(np.float32(text)))
    x, y = (float(timeline[0]["x"]), float(timeline[0]["y"]))
    assert (timeline[0]["x"], timeline[0]["y"]) == (float64_text(x), float64_text(y))
    assert len(timeline[0]["x"]) <= 6  # the centre, not a binary approximation of it
    assert {r["decision"] for r in timeline} <= {"unknown", "human", "object", "free"}
    for row in _rows(tables / "csv" / "frames.csv"):
        for name in ("mean_ignorance", "conflict_eq2_sum"):
            assert row[name] == float64_text(float(row[name]))


@pytest.mark.parametrize(
    ("value", "text"),
    [(0.6, "0.6"), (0.0, "0"), (1.0, "1"), (7.59959224e-08, "7.599592e-08"), (-0.25, "-0.25")],
)
def test_float32_text(value: float, text: str) -> None:
    assert float32_text(value) == text
    assert np.float32(text) == np.float32(value)


def test_seconds_text_is_exact() -> None:
    assert seconds_text(1_700_000_000_000_902_025) == "1700000000.000902025"
    assert seconds_text(0) == "0"
    assert seconds_text(1_500_000_000) == "1.5"
    assert seconds_text(-100) == "-0.0000001"
