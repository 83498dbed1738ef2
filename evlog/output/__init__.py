"""Writing runs: the run MCAP, CSV summaries and per-cell timelines (write-only).

Only the parameters load with the package, so that the configuration needs no writer.
"""

from evlog.output.output_params import Compression, OutputParams, TimelineParams

__all__ = ["Compression", "OutputParams", "TimelineParams"]
