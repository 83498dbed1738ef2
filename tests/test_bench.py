"""The benchmarks still run on today's defaults (a small grid; no timing is asserted).

``make bench`` is not part of ``make test``; without this, a change of default (spec
1.1's per-second decay needs every frame's stamp) broke the filter-step benchmark
unnoticed.
"""

from __future__ import annotations

from bench import filter_step


def test_filter_step_benchmark_runs_and_reports_its_figures() -> None:
    figures = filter_step.main(repeats=2, shape=(24, 24))
    assert figures["bytes_per_cell"] == 40
    assert all(figures[key] > 0 for key in ("step_s", "step_api_s", "dense_reference_s"))
