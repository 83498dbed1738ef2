"""``video.nan_is``: a NaN range is invalid (REP 117) or no return, and the report says so.

A laser standing still at the origin of its frame (``inputs.pose: ""``), looking
along +x over a half turn: the beams left of its axis read NaN, those right of it
hit at 2 m, and a few read 0.01 m, below ``range_min`` (a driver's error code).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.config import load_config
from evlog.evidence.focal_sets import THETA_SIZE
from evlog.pipeline import process_recording
from evlog.recording.depth import NAN_REPORT_SHARE, nan_report
from evlog.runs.run_reader import read_run_info, run_frames
from tests.recording.recordings import SEC, Spec, scan, write

SCAN = "sensor_msgs/msg/LaserScan"
BEAMS = 61
F_LABEL = 16
THETA_LABEL = THETA_SIZE - 1


def still_laser(nan_beams: int, frames: int = 12) -> list[Spec]:
    """Scans whose last ``nan_beams`` beams (left of the axis) are NaN, 3 error codes."""
    specs = []
    for i in range(frames):
        ranges = [2.0] * BEAMS
        ranges[BEAMS - nan_beams :] = [math.nan] * nan_beams
        ranges[5:8] = [0.01] * 3  # error codes below range_min, right of the axis
        t = (i + 1) * SEC // 10
        fields = scan(t, "laser", ranges, -math.pi / 2, math.pi / (BEAMS - 1), 0.1, 5.0)
        specs.append(Spec("/scan", SCAN, t, fields))
    return specs


def process(tmp_path: Path, nan_beams: int, *settings: str) -> Any:
    source = write(tmp_path, "mcap", still_laser(nan_beams))
    # a grid out to range_max: the margin evlog chooses is the finite returns' reach
    grid = ["grid.origin=[-6, -6]", "grid.size=[12, 12]"]
    config = load_config(overrides=['inputs.pose=""', *grid, *settings])
    return process_recording(source, tmp_path / "run.mcap", config)


def last_labels(run: Path) -> tuple[np.ndarray[Any, Any], Any]:
    info = read_run_info(run)
    *_, last = run_frames(info, skip=("perception", "timeline"))
    assert last.label is not None
    return last.label, info.geometry


def label_at(run: Path, x: float, y: float) -> int:
    labels, geometry = last_labels(run)
    cell = geometry.cell_of(x, y)
    assert cell is not None
    return int(labels[cell])


def test_nan_is_invalid_by_default_and_the_report_names_the_option(tmp_path: Path) -> None:
    summary = process(tmp_path, 30)
    nan = 30 * 12
    assert summary.reading.invalid[("/scan", "NaN range")] == nan
    assert summary.reading.invalid[("/scan", "range below range_min")] == 3 * 12
    assert summary.totals.invalid_ranges == nan + 3 * 12
    assert summary.totals.no_return_ranges == 0
    [note] = [n for n in summary.notes if "NaN" in n]
    assert note.startswith(f"/scan: {100 * 30 / BEAMS:.1f} % of the {BEAMS * 12} beams are NaN")
    assert "set video.nan_is: no_return" in note
    # NaN beams tell nothing: the space left of the axis stays unknown
    assert label_at(tmp_path / "run.mcap", 1.0, 1.0) == THETA_LABEL
    assert label_at(tmp_path / "run.mcap", 1.0, -1.0) == F_LABEL


def test_nan_as_no_return_frees_the_space_and_leaves_error_codes_invalid(tmp_path: Path) -> None:
    summary = process(tmp_path, 30, "video.nan_is=no_return")
    assert ("/scan", "NaN range") not in summary.reading.invalid
    assert summary.reading.invalid[("/scan", "range below range_min")] == 3 * 12
    assert summary.totals.invalid_ranges == 3 * 12
    assert summary.totals.no_return_ranges == 30 * 12
    [note] = [n for n in summary.notes if "NaN" in n]
    assert "taken as no return (video.nan_is: no_return)" in note
    run = tmp_path / "run.mcap"
    assert label_at(run, 1.0, 1.0) == F_LABEL
    assert label_at(run, 3.0, 3.0) == F_LABEL  # up to range_max (5 m)
    assert label_at(run, 4.0, 4.0) == THETA_LABEL  # beyond it
    # the error codes' beams (bearings about -75 degrees) stay unknown
    bearing = -math.pi / 2 + 6 * math.pi / (BEAMS - 1)
    assert label_at(run, math.cos(bearing), math.sin(bearing)) == THETA_LABEL
    assert read_run_info(run).config["video"]["nan_is"] == "no_return"


def test_rare_nan_are_not_worth_a_line(tmp_path: Path) -> None:
    summary = process(tmp_path, 3)  # 3 of 61 beams: 4.9 %
    assert 3 / BEAMS <= NAN_REPORT_SHARE
    assert not [n for n in summary.notes if "NaN" in n]
    assert summary.reading.invalid[("/scan", "NaN range")] == 3 * 12


@pytest.mark.parametrize(
    ("beams", "nan", "expected"), [(100, 5, None), (100, 6, "/scan: 6.0 % of the 100")]
)
def test_the_line_comes_beyond_five_percent(beams: int, nan: int, expected: str | None) -> None:
    line = nan_report("/scan", beams, nan, "invalid")
    assert line == expected if expected is None else line is not None and line.startswith(expected)


def test_a_bad_value_is_a_usage_error_naming_key_value_and_allowed(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", still_laser(3, frames=2))
    result = CliRunner().invoke(
        cli, ["process", str(source), "-o", str(tmp_path / "r.mcap"), "--set", "video.nan_is=free"]
    )
    assert result.exit_code == 2
    assert "video.nan_is must be 'invalid' or 'no_return', got 'free'" in result.stderr


def test_the_cli_says_the_nan_share_once_for_the_whole_recording(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", still_laser(30))
    result = CliRunner().invoke(
        cli, ["process", str(source), "-o", str(tmp_path / "run.mcap"), "--set", 'inputs.pose=""']
    )
    assert result.exit_code == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if "beams are NaN" in line]
    assert len(lines) == 1, result.stderr  # not also at the start, from the first scan
    assert f"of the {BEAMS * 12} beams" in lines[0]
