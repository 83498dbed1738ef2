"""The sensor's motion from its own scans, for recordings that carry no pose.

Plain arrays in, planar poses out (no messages): :class:`ScanMatcher` estimates the
depth sensor's poses, :class:`StillnessTest` tells a fixed sensor from a moving one.
See docs/recordings.md, "A moving sensor with no pose".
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
