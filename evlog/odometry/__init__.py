"""The sensor's motion from its own scans, for recordings that carry no pose.

Arrays in, planar poses out: docs/recordings.md#a-moving-sensor-with-no-pose.
"""

from evlog.odometry.scan_matching import MatcherParams, MatchResult, ScanMatcher, scan_points
from evlog.odometry.stillness import StillnessTest, beams_agree

__all__ = [
    "MatchResult",
    "MatcherParams",
    "ScanMatcher",
    "StillnessTest",
    "beams_agree",
    "scan_points",
]
