"""Shared fixtures: the sample recordings, in every format evlog reads."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

from evlog.simulate import RecordingFormat, load_scenario, simulate
from tests.simulate.variants import PAPER_VARIANTS, paper_variant

# make fuzz: many random examples for the tests marked fuzz (see tests/fuzzing.py)
settings.register_profile(
    "fuzz",
    max_examples=int(os.environ.get("EVLOG_FUZZ_EXAMPLES", "2000")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
# make test: the same examples on every run, so that the gate fails only on a change
# (random search, which finds new cases, is make fuzz's and HYPOTHESIS_PROFILE's)
settings.register_profile("gate", derandomize=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "gate"))

SAMPLES = Path(__file__).resolve().parents[1] / "sample_data"
SUFFIX = {
    RecordingFormat.MCAP: ".mcap",
    RecordingFormat.ROS2: "_ros2",
    RecordingFormat.ROS1: ".bag",
}


def sample(name: str, fmt: RecordingFormat, scratch: Path) -> Path:
    """The bundled recording ``name`` in ``fmt``, simulated into ``scratch`` if absent."""
    bundled = SAMPLES / f"{name}{SUFFIX[fmt]}"
    if bundled.exists():
        return bundled
    target = scratch / f"{name}{SUFFIX[fmt]}"
    if not target.exists():
        simulate(load_scenario(SAMPLES / f"{name}.yaml"), target, fmt=fmt)
    return target


@pytest.fixture(scope="session")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``{'mcap': ..., 'ros2': ..., 'ros1': ...}``: the ``paper`` sample in each format."""
    scratch = tmp_path_factory.mktemp("samples")
    return {fmt.value: sample("paper", fmt, scratch) for fmt in RecordingFormat}


@pytest.fixture(scope="session")
def paper_variants(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Path]]:
    """Variant -> ``{'mcap': ..., 'ros2': ..., 'ros1': ...}``: the ``paper`` scene with
    a PointCloud2 lidar and people_msgs detections (:mod:`tests.simulate.variants`)."""
    scratch = tmp_path_factory.mktemp("variants")
    out: dict[str, dict[str, Path]] = {}
    for name in PAPER_VARIANTS:
        scenario = paper_variant(name)
        stem = name.replace("+", "_")
        out[name] = {
            fmt.value: simulate(scenario, scratch / f"{stem}{SUFFIX[fmt]}", fmt=fmt).path
            for fmt in RecordingFormat
        }
    return out
