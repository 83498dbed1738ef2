"""The sensor's motion from its own scans, for recordings that carry no pose.

Arrays in, planar poses out: docs/recordings.md#a-moving-sensor-with-no-pose.
"""

from typing import TYPE_CHECKING

from evlog._lazy import export_lazily

if TYPE_CHECKING:
    from evlog.odometry.scan_matching import MatcherParams, MatchResult, ScanMatcher, scan_points
    from evlog.odometry.stillness import StillnessTest, beams_agree

# each name's module is imported at its first use: docs/architecture.md#start-up
export_lazily(
    __name__,
    {
        "scan_matching": ["MatcherParams", "MatchResult", "ScanMatcher", "scan_points"],
        "stillness": ["StillnessTest", "beams_agree"],
    },
)

__all__ = [
    "MatchResult",
    "MatcherParams",
    "ScanMatcher",
    "StillnessTest",
    "beams_agree",
    "scan_points",
]
