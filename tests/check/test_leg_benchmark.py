"""Real recordings against their expectation files: annotated people, and walls.

The bags are shared fixtures (``../shared/real``; tests skip without them), processed
as docs/export_check.md shows and checked with the files in ``tests/expectations/``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from evlog.check import check_run
from evlog.config import load_config
from evlog.pipeline import process_recording
from tests.test_real_logs import REAL, needs

LEG_BENCHMARK = REAL / "leg_benchmark_moving.bag"
EXPECT = Path(__file__).resolve().parents[1] / "expectations" / "leg_benchmark_moving.expect.yaml"
SETTINGS = (
    "inputs.world_frame=odom",
    'inputs.map=""',
    "grid.origin=[4, 3]",
    "grid.size=[33, 39]",
    "grid.resolution=0.1",
    "output.grid_masses=uint16",
)
"""The settings the docs give: the annotated part of the run on a grid of 0.1 m."""

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    needs(LEG_BENCHMARK)
    target = tmp_path_factory.mktemp("leg") / "leg.run.mcap"
    process_recording(LEG_BENCHMARK, target, load_config(overrides=list(SETTINGS)))
    return target


def test_the_leg_benchmark_meets_its_expectations(run: Path) -> None:
    report = check_run(run, EXPECT, LEG_BENCHMARK)
    assert report.passed, report.outcomes
    note = next(n for n in report.notes if n.startswith("annotated people"))
    # every annotation is placed (left_laser -> odom by the bag's TF) and paired
    assert "153 positions at 123 stamps (0 not placed)" in note
    assert "123 frames of the run paired" in note
    figures = {k: float(v) for k, v in re.findall(r"(\w+_mobile) ([0-9.]+)", note)}
    # people are mobile far more often than the places 3 m from them
    assert figures["people_mobile"] > figures["control_mobile"] + 0.5


def test_the_real_corridor_meets_its_walls_expectation(tmp_path: Path) -> None:
    # nobody annotated: its CSV holds no one on the grid, at the run's first and last
    # stamps, so static_mobile counts the walls over the whole run
    corridor = REAL / "corridor_odom_hokuyo.bag"
    needs(corridor)
    target = tmp_path / "corridor.run.mcap"
    process_recording(corridor, target, load_config())
    report = check_run(run=target, expect=EXPECT.with_name("corridor_odom_hokuyo.expect.yaml"),
                       recording=corridor)  # fmt: skip
    assert report.passed, report.outcomes
    assert "2 positions at 2 stamps (0 not placed)" in report.notes[-1]
