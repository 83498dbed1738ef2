"""Writing results: the output MCAP, CSV summaries and per-cell timelines.

Each frame of a run reaches its outputs as one record
(:class:`~evlog.output.frame_record.FrameRecord`), taken by each output's
:class:`~evlog.output.frame_record.FrameSink`: the run MCAP
(:mod:`~evlog.output.run_writer`) and the CSV tables (:mod:`~evlog.output.csv_tables`),
opened and put in place together by :func:`~evlog.output.run_outputs.run_outputs`.
:mod:`evlog.runs` reads runs back; nothing here imports it. The package imports only
its parameters here, so that the configuration can load them without the writers.
"""

from evlog.output.output_params import Compression, OutputParams, TimelineParams

__all__ = ["Compression", "OutputParams", "TimelineParams"]
