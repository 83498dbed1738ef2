"""The mathematics of the evidential filter (Labourey et al.): arrays in, arrays out, no I/O.

Where each equation lives: docs/architecture.md#what-it-computes-and-where.

>>> from evlog.evidence import fuse_perception, refine, EvidentialFilter
>>> m_p = fuse_perception(m_audio, m_video)   # (..., 8) -> (..., 8) over Omega
>>> f = EvidentialFilter((rows, cols), gamma=0.4, delta=0.5, delta_t=6)
>>> f.step(m_p, stamp=None)
>>> f.masses()                                # (rows, cols, 32) over Theta
"""

from typing import TYPE_CHECKING

from evlog._lazy import export_lazily

if TYPE_CHECKING:
    from evlog.evidence.comparison import estimate_difference
    from evlog.evidence.focal_sets import omega_name, omega_set, theta_name, theta_set
    from evlog.evidence.perception import (
        PERCEPTION_SETS,
        PerceptionGrid,
        fuse_perception,
        fuse_sensor_grids,
    )
    from evlog.evidence.readings import (
        Decision,
        belief,
        decision,
        max_mass_label,
        occupancy,
        pignistic,
        plausibility,
    )
    from evlog.evidence.refinement import refine
    from evlog.evidence.support import SimpleSupportGrid
    from evlog.evidence.temporal_filter import (
        FILTER_SETS,
        CellReadings,
        Decay,
        EvidentialFilter,
        FilterParams,
        StepReport,
    )

# each name's module is imported at its first use: docs/architecture.md#start-up
export_lazily(
    __name__,
    {
        "comparison": ["estimate_difference"],
        "focal_sets": ["omega_name", "omega_set", "theta_name", "theta_set"],
        "perception": ["PERCEPTION_SETS", "PerceptionGrid", "fuse_perception", "fuse_sensor_grids"],
        "readings": [
            "Decision",
            "belief",
            "decision",
            "max_mass_label",
            "occupancy",
            "pignistic",
            "plausibility",
        ],
        "refinement": ["refine"],
        "support": ["SimpleSupportGrid"],
        "temporal_filter": [
            "FILTER_SETS",
            "CellReadings",
            "Decay",
            "EvidentialFilter",
            "FilterParams",
            "StepReport",
        ],
    },
)

__all__ = [
    "FILTER_SETS",
    "PERCEPTION_SETS",
    "CellReadings",
    "Decay",
    "Decision",
    "EvidentialFilter",
    "FilterParams",
    "PerceptionGrid",
    "SimpleSupportGrid",
    "StepReport",
    "belief",
    "decision",
    "estimate_difference",
    "fuse_perception",
    "fuse_sensor_grids",
    "max_mass_label",
    "occupancy",
    "omega_name",
    "omega_set",
    "pignistic",
    "plausibility",
    "refine",
    "theta_name",
    "theta_set",
]
