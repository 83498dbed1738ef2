"""Writing results: the output MCAP, CSV summaries and per-cell timelines."""

from evlog.output.params import Compression, OutputParams, TimelineParams

__all__ = ["Compression", "OutputParams", "TimelineParams"]
