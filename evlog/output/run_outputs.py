"""The outputs of one run, opened and closed as one: the run MCAP and the CSV tables.

All put in place, or on any failure all removed: docs/architecture.md, "Types, records".

>>> with run_outputs(target, csv_dir, force=False, geometry=g, cells=[(36, 28)]) as out:
...     out.start_run("map", config.output, metadata)
...     run = FilterRun(g, config, out.sinks, [(36, 28)])
...     for ...: run.step(...)
...     out.finish()
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Final

from evlog.interrupts import raise_if_interrupted
from evlog.measurements import GridGeometry, StaticMap
from evlog.output.atomic import Input, atomic_outputs, open_output
from evlog.output.csv_tables import FramesTable, TimelineTable
from evlog.output.frame_record import FrameSink
from evlog.output.output_params import OutputParams
from evlog.output.run_writer import RunWriter

__all__ = ["RUN_TABLES", "RunOutputs", "run_outputs"]

RUN_TABLES: Final = ("frames.csv", "timeline.csv", "comparison.csv")
"""The tables a run's CSV folder may hold (``comparison.csv``: a replay's). Those a
run does not write go when its tables are put in place: none of an earlier run
stays beside them."""


class RunOutputs:
    """The open outputs of a run; :attr:`sinks` take its frames' records.

    Made by :func:`run_outputs`: the CSV tables are sinks from the start, the run
    MCAP's writer once :meth:`start_run` has made it (its frame of reference may be
    known only at the first frame).
    """

    def __init__(
        self,
        stack: contextlib.ExitStack,
        stream: IO[bytes] | None,
        geometry: GridGeometry,
        cells: Sequence[tuple[int, int]],
        tables: Sequence[FramesTable | TimelineTable],
        streams: Sequence[IO[str]],
        notes: list[str],
    ) -> None:
        self.geometry = geometry
        self.cells = tuple(cells)
        self.sinks: list[FrameSink] = list(tables)
        """Where each frame's record goes: the CSV tables, then the run writer."""
        self.writer: RunWriter | None = None
        self.finished = False
        self.notes = notes
        """What was found beside the outputs (temporary folders earlier runs left)."""
        self._stack = stack
        self._stream = stream
        self._streams = streams

    def start_run(
        self,
        frame_id: str,
        params: OutputParams,
        metadata: Mapping[str, str],
        static_map: StaticMap | None = None,
        every: int | None = None,
    ) -> RunWriter | None:
        """Start the run MCAP in ``frame_id`` (None: this run writes no MCAP).

        ``every``: the frames whose grid it writes, every ``every``-th and the last
        (:class:`~evlog.output.run_writer.RunWriter`).

        The writer joins the outputs' exit stack at once: from here on any failure
        aborts it, and its thread ends before its file is removed.
        """
        if self._stream is None:
            return None
        assert self.writer is None, "the run MCAP is started already"
        writer = RunWriter(
            self._stream, self.geometry, frame_id, params, metadata, self.cells, static_map, every
        )
        self._stack.enter_context(writer)
        self.writer = writer
        self.sinks.append(writer)
        return writer

    def finish(self, readings: Mapping[str, str] | None = None) -> None:
        """Complete every output before any is put in place.

        The run MCAP's summary and footer are written (after its ``readings``
        metadata record, :meth:`RunWriter.finish`) and every file is flushed, so
        that a full disk shows here, while nothing has been renamed yet.
        """
        if self.finished:
            return
        raise_if_interrupted()  # nothing is put in place after a swallowed Ctrl-C
        if self._stream is not None:
            assert self.writer is not None, "finish() before start_run()"
            self.writer.finish(readings)
            self._stream.flush()
        for stream in self._streams:
            stream.flush()
        self.finished = True


@contextlib.contextmanager
def run_outputs(
    target: Path | None,
    csv_dir: Path | None,
    *,
    force: bool,
    geometry: GridGeometry,
    cells: Sequence[tuple[int, int]] = (),
    inputs: Sequence[Path | Input] = (),
) -> Iterator[RunOutputs]:
    """Open a run's outputs: the run MCAP ``target`` and the tables under ``csv_dir``.

    ``target`` None: no run MCAP (a replay that only compares); ``csv_dir`` None: no
    tables. ``frames.csv``, and ``timeline.csv`` when ``cells`` are tracked; the
    other :data:`RUN_TABLES` an earlier run left there go with the commit. An
    existing output is an error unless ``force``; none may replace one of ``inputs``
    (the files the command reads: :func:`~evlog.output.atomic.refuse_replacing_inputs`).
    The files are one :func:`~evlog.output.atomic.atomic_outputs` group, put in place
    together or not at all. Leaving the ``with`` normally
    finishes the outputs (:meth:`RunOutputs.finish`) and puts them in place; an
    exception removes them and aborts the writer.

    Raises:
        OutputError: an output exists (without ``force``) or cannot be written.
        ReplacesInputError: an output would replace one of ``inputs`` (exit 2).

    """
    with contextlib.ExitStack() as stack:
        # entered first, left last: the files are put in place once all are closed
        files = stack.enter_context(atomic_outputs(force=force, inputs=inputs))
        stream = None
        if target is not None:
            stream = stack.enter_context(open_output(files.path(target), target))
        tables: list[FramesTable | TimelineTable] = []
        streams: list[IO[str]] = []
        if csv_dir is not None:
            written = ("frames.csv", "timeline.csv") if cells else ("frames.csv",)
            for name in written:
                path = files.path(csv_dir / name)
                streams.append(stack.enter_context(open_output(path, csv_dir / name, text=True)))
            for name in RUN_TABLES:  # a CSV folder is one run's, whole
                if name not in written:
                    files.remove(csv_dir / name)
            tables.append(FramesTable(streams[0]))
            if cells:
                tables.append(TimelineTable(streams[1], geometry, cells))
        outputs = RunOutputs(stack, stream, geometry, cells, tables, streams, files.notes)
        yield outputs
        outputs.finish()
