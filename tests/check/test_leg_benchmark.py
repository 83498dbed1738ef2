"""The real leg-tracker benchmark against its hand-annotated people, with its expectation file.

The bag is a shared fixture (``../shared/real``; tests skip without it). It is
processed once, as docs/export_check.md shows, and checked with
``tests/expectations/leg_benchmark_moving.expect.yaml``.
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
