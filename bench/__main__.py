"""``make bench``: evlog's benchmarks, each against a reference measured in the same run."""

from __future__ import annotations

from bench import (
    auto_grid,
    filter_step,
    point_cloud,
    process,
    scale,
    scan_matching,
    sensors,
    startup,
)

filter_step.main()
print()
sensors.main()
print()
point_cloud.main()
print()
process.main()
print()
scale.main()
print()
startup.main()
print()
auto_grid.main()
print()
scan_matching.main()
