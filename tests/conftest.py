"""Shared fixtures: the sample recordings, in every format evlog reads."""

from __future__ import annotations

from pathlib import Path

import pytest

from evlog.simulate import RecordingFormat, load_scenario, simulate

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
