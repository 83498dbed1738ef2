"""Every frame's ``/evlog/perception`` of real runs against section 2 read literally.

``evlog process`` runs on the ``paper``, ``occlusion`` and ``corridor`` samples; each
frame's perception grid, as the run stores it, must equal cell for cell, in float32
and exactly, the one :mod:`tests.sensors.spec_reading` computes from the spec's text
with a plain loop over cells and beams, field-of-view edges included. The sensor
poses, the detections' world positions and the sound bearings come from evlog's
recording reader (synchronization and transforms are not section 2); the beams come
from the LaserScan messages themselves.

The paper and occlusion samples are checked at every frame; the corridor (600 frames
of 400 x 400 cells, a pure-Python loop of 160 000 cells a frame) at every 100th
frame; its run writes the estimate's grid at the first frame only (the perception
is written at every frame), to keep the test short.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from evlog.cli import cli
from evlog.config import load_config
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording
from evlog.runs.run_reader import read_run_info, run_frames
from tests.sensors.spec_reading import LaserBeams, spec_perception

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"
EVERY = {"paper": 1, "occlusion": 1, "corridor": 100}


def _scans(recording: Path, topic: str) -> dict[int, LaserBeams]:
    """The recording's LaserScans by header stamp (ns), decoded by the mcap library."""
    scans = {}
    with recording.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, _, message in reader.iter_decoded_messages(topics=[topic]):
            stamp = message.header.stamp
            scans[stamp.sec * 10**9 + stamp.nanosec] = LaserBeams(message)
    return scans


@pytest.mark.parametrize("name", sorted(EVERY))
def test_every_perception_grid_is_the_spec_s(name: str, tmp_path: Path) -> None:
    recording, run = SAMPLES / f"{name}.mcap", tmp_path / f"{name}.run.mcap"
    args = ["process", str(recording), "-o", str(run), "-q"]
    if EVERY[name] > 1:
        args += ["--set", "output.every=100000"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    info = read_run_info(run)
    config: dict[str, Any] = info.config
    assert config["map"]["walls_exclude_humans"] is False  # not section 2's plain model
    stored = {f.stamp_ns: f.perception for f in run_frames(info)}
    every = EVERY[name]

    options = load_config(base=config).recording
    checked = edge_cells = 0
    with open_recording(recording) as source:
        scans: dict[int, LaserBeams] | None = None
        stream = frames(source, options)
        for frame in stream:
            if scans is None:
                assert stream.roles.depth is not None
                scans = _scans(recording, stream.roles.depth)
            if frame.index % every:
                continue
            perception = stored[frame.stamp_ns]
            assert perception is not None, f"{name}: frame {frame.index} has no perception"
            beams = scans[frame.stamp_ns]
            humans = np.asarray(frame.humans.positions, dtype=np.float64).reshape(-1, 2)
            expected = spec_perception(
                info.geometry, config, beams, frame.depth.pose, humans, frame.sound
            )
            got = perception.planes
            wrong = np.argwhere((got != expected).any(axis=0))
            assert wrong.size == 0, (
                f"{name}: frame {frame.index}: {len(wrong)} cells differ, first (row, col) "
                f"{wrong[:5].tolist()}: stored {got[:, wrong[0][0], wrong[0][1]].tolist()}, "
                f"spec {expected[:, wrong[0][0], wrong[0][1]].tolist()}"
            )
            checked += 1
            edge_cells += _past_the_last_beam(info.geometry, beams, frame.depth.pose, expected)
    assert checked == -(-info.frames // every)
    # the edges of the view were exercised: cells within half an increment outside
    # the beams' span, that the spec 1.1 rule puts in view, held evidence
    assert edge_cells > 0


def _past_the_last_beam(geometry: Any, beams: LaserBeams, pose: Any, planes: Any) -> int:
    """Cells outside ``[first, last]`` beam but within half an increment, not vacuous."""
    n = len(beams.ranges)
    if n * beams.inc >= 2 * np.pi:
        return 0
    xs, ys = geometry.cell_centres()
    dx, dy = xs[None, :] - pose.x, ys[:, None] - pose.y
    phi = np.mod(np.arctan2(dy, dx) - pose.yaw - beams.angle_min + beams.inc / 2, 2 * np.pi)
    phi -= beams.inc / 2
    last = (n - 1) * beams.inc
    edge = ((phi < 0) | (phi > last)) & (phi < last + beams.inc / 2)
    return int((edge & (planes[-1] < 1.0)).sum())
