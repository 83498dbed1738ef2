"""A run checked against another sample's expectations names both recordings.

``check out/paper.run.mcap --expect sample_data/corridor.expect.yaml`` said "not
found at sample_data/corridor.mcap", though that file exists: it is another
recording than the run's.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from click.testing import CliRunner

from evlog.cli import cli

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def invoke(*args: str | Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def test_the_expectation_files_recording_is_another_one(tmp_path: Path) -> None:
    run = tmp_path / "out" / "paper.run.mcap"
    code, _, err = invoke("process", SAMPLES / "paper.mcap", "-o", run)
    assert code == 0, err
    code, _, err = invoke("check", run, "--expect", SAMPLES / "corridor.expect.yaml")
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(f"evlog: error: {run} was made from another recording: 'paper.mcap'")
    assert f"not {SAMPLES / 'corridor.mcap'} (SHA-256 " in line  # the one that exists, named
    assert "which the expectation file names" in line
    assert "not found" not in line
    assert line.endswith("with --recording")


def test_a_recording_beside_the_run_that_is_another_one(tmp_path: Path) -> None:
    """The name matches, the content does not: both are named, no "not found"."""
    run = tmp_path / "paper.run.mcap"
    source = tmp_path / "gone" / "paper.mcap"  # where the run was made from: gone since
    source.parent.mkdir()
    shutil.copy(SAMPLES / "paper.mcap", source)
    code, _, err = invoke("process", source, "-o", run)
    assert code == 0, err
    shutil.rmtree(source.parent)
    shutil.copy(SAMPLES / "occlusion.mcap", tmp_path / "paper.mcap")
    expect = tmp_path / "metrics.expect.yaml"
    expect.write_text("expect:\n  - metric: detection_delay\n    max_frames: 1\n")
    code, _, err = invoke("check", run, "--expect", expect)
    assert code == 1
    assert "was made from another recording: 'paper.mcap' (SHA-256 " in err
    assert f"not {tmp_path / 'paper.mcap'} (SHA-256 " in err
    assert f"not found at {source}" in err  # the stored path, tried first
    # the right one, given: the check runs
    code, _, err = invoke("check", run, "--expect", expect, "--recording", SAMPLES / "paper.mcap")
    assert code == 0, err
