"""``evlog simulate`` on the command line."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from evlog.cli import cli
from evlog.simulate.samples import sample_dir

PAPER = str(sample_dir() / "paper.yaml")


def test_help_has_examples() -> None:
    result = CliRunner().invoke(cli, ["simulate", "--help"])
    assert result.exit_code == 0
    assert "Examples:" in result.output
    assert "evlog simulate sample_data/paper.yaml -o out/paper.mcap" in result.output


def test_writes_and_reports(tmp_path: Path) -> None:
    out = tmp_path / "paper.bag"
    result = CliRunner().invoke(cli, ["simulate", PAPER, "-o", str(out), "--format", "ros1"])
    assert result.exit_code == 0, result.output
    assert out.read_bytes().startswith(b"#ROSBAG V2.0\n")
    assert f"wrote {out} (ros1, scenario 'paper', seed 5, 26 frames" in result.output
    assert "  /scan: 26" in result.output


def test_seed_override_is_reported(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli, ["simulate", PAPER, "-o", str(tmp_path / "p.mcap"), "--seed", "12"]
    )
    assert result.exit_code == 0, result.output
    assert "seed 12," in result.output


def test_an_existing_output_fails_with_exit_1_unless_forced(tmp_path: Path) -> None:
    out = tmp_path / "paper.mcap"
    out.write_bytes(b"keep")
    result = CliRunner().invoke(cli, ["simulate", PAPER, "-o", str(out)])
    assert result.exit_code == 1
    assert "exists already (use --force to replace it)" in result.output
    assert out.read_bytes() == b"keep"
    forced = CliRunner().invoke(cli, ["simulate", PAPER, "-o", str(out), "--force"])
    assert forced.exit_code == 0, forced.output


def test_a_bad_scenario_is_a_usage_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("time: {rate: 1, frames: 0}\n")
    result = CliRunner().invoke(cli, ["simulate", str(bad), "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2
    assert "time.frames must be in [1, 1000000], got 0" in result.output
    assert not (tmp_path / "x.mcap").exists()
