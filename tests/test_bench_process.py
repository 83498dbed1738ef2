"""``bench/process.py`` still runs and reports every figure (a small sample; no timing asserted)."""

from __future__ import annotations

from pathlib import Path

from bench import process

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "paper.mcap"


def test_process_benchmark_reports_its_figures_and_references(tmp_path: Path) -> None:
    figures = process.one(SAMPLE, tmp_path)
    for key in ("wall_ms", "main_cpu_ms", "writer_cpu_ms", "write_ref_ms", "codec_ref_ms"):
        assert figures[key] > 0, key
    # neither thread's CPU time exceeds the run's wall time: the floor is no slower
    assert figures["floor_real_time"] >= figures["real_time"]
