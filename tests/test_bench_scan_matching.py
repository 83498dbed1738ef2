"""The scan-matching benchmark runs and reports its figures (no timing is asserted)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bench import scan_matching
from tests.odometry.rooms import trajectory
from tests.recording.recordings import write
from tests.recording.test_scan_poses import scans


def test_scan_matching_benchmark_reports_its_ratio(tmp_path: Path) -> None:
    stamps, poses = trajectory(4.0, 10.0)
    source = write(tmp_path, "ros1", scans(poses, stamps))
    figures = scan_matching.main(source)
    assert figures["matching_ms"] > 0
    assert figures["frame_main_ms"] > 0
    assert np.isclose(
        figures["ratio"],
        figures["matching_ms"] / (figures["frame_main_ms"] + figures["frame_writer_ms"]),
    )


def test_scan_matching_benchmark_skips_without_the_bag(tmp_path: Path) -> None:
    assert scan_matching.main(tmp_path / "absent.bag") == {}
