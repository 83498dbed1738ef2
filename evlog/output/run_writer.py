"""The run MCAP: grids, perception, occupancy and timelines per frame, byte for byte repeatable.

Its topics and metadata: docs/outputs.md#the-run-mcap.
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from types import TracebackType
from typing import IO, Final, cast

import numpy as np
from mcap.writer import CompressionType, Writer

from evlog import __version__
from evlog.errors import OutputError
from evlog.measurements import GridGeometry, StaticMap
from evlog.output import chunk_codec
from evlog.output._pack import pack_planes_window
from evlog.output.frame_record import FrameRecord, TrackedCells
from evlog.output.grid_cdr import CdrLayout
from evlog.output.grid_layout import grid_layout
from evlog.output.output_params import OutputParams
from evlog.output.run_messages import (
    FRAME_STATS_TYPE,
    GRID_TYPE,
    OCCUPANCY_TYPE,
    PERCEPTION_CELL,
    PERCEPTION_FIELDS,
    TIMELINE_TYPE,
    frame_stats_message,
    grid_message,
    occupancy_message,
    timeline_message,
)
from evlog.output.scene import (
    POLYGON_TYPE,
    POSE_TYPE,
    field_of_view_message,
    map_message,
    pose_message,
)
from evlog.output.windows import (
    GRID_METADATA_KEY,
    Window,
    estimate_window,
    geometry_record,
    perception_window,
)
from evlog.ros.message_types import RosMessage
from evlog.ros.qos import qos_metadata
from evlog.ros.typestore import ros2_msgdef, ros2_typestore

__all__ = ["LATCHED", "METADATA_NAME", "READINGS_METADATA_NAME", "TOPICS", "RunWriter"]

METADATA_NAME: Final = "evlog"
READINGS_METADATA_NAME: Final = "evlog.readings"
"""The metadata record written at the end of a run: what its readings showed."""
TOPICS: Final = {
    "grid": "/evlog/grid",
    "perception": "/evlog/perception",
    "occupancy": "/evlog/occupancy",
    "timeline": "/evlog/timeline",
    "frame_stats": "/evlog/frame_stats",
    "robot": "/evlog/robot",
    "field_of_view": "/evlog/field_of_view",
    "map": "/evlog/map",
}
LATCHED: Final = frozenset({"map"})
"""The layers written once and offered latched (transient local), as a map server does."""
_QUEUE_BYTES: Final = 256 * 1024 * 1024
"""About how many bytes of messages the writer thread may lag behind."""
_COMPRESSION: Final = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}


class RunWriter:
    """Writes one run's MCAP to an open binary stream: a ``FrameSink``.

    Each frame's record (:meth:`write`) becomes ``/evlog/perception``, every
    ``params.every`` frames ``/evlog/grid`` (and ``/evlog/occupancy``), the tracked
    cells' ``/evlog/timeline`` (no channel at all when no cell is tracked),
    ``/evlog/frame_stats``, and the scene (:mod:`evlog.output.scene`): ``/evlog/map``
    once, at the first frame, then the depth sensor's ``/evlog/robot`` and
    ``/evlog/field_of_view``.

    Serialization, compression and writing happen on a writer thread fed through a
    bounded queue, so that they overlap the next frame's computation; messages are
    written in the order they are given, so the bytes do not depend on timing.
    :meth:`finish` completes the file; :meth:`abort` stops the thread of a run that
    failed, without writing what is queued. As a context manager the writer
    finishes on success and aborts on any exception (Ctrl-C included): either way
    its thread has ended when the ``with`` does.
    """

    def __init__(
        self,
        stream: IO[bytes],
        geometry: GridGeometry,
        frame_id: str,
        params: OutputParams,
        metadata: Mapping[str, str],
        timeline_cells: Sequence[tuple[int, int]] = (),
        static_map: StaticMap | None = None,
        every: int | None = None,
    ) -> None:
        """Start the file on ``stream`` (header, schemas, channels, metadata).

        ``timeline_cells``: the tracked cells, in the order of the records'
        :class:`~evlog.output.frame_record.TrackedCells`; ``static_map``: the walls
        written once as ``/evlog/map``; ``every``: the grids of every ``every``-th
        frame are written, and the last frame's (None: ``params.every``, 1 for
        ``auto``, which the caller resolves: :func:`~evlog.output.grid_every.grid_every`).
        """
        self.geometry = geometry
        self.frame_id = frame_id
        self.params = params
        self.every = every if every is not None else (params.every if params.every != "auto" else 1)
        self.timeline_cells = tuple(timeline_cells)
        self._static_map = static_map
        chunk_codec.install()  # ISA-L's CRC-32 and output.zstd_level in mcap's Writer
        self._writer = Writer(
            stream,
            chunk_size=params.chunk_size,
            compression=_COMPRESSION[params.compression],
            enable_crcs=params.crc,
        )
        self._writer.start(profile="ros2", library=f"evlog {__version__}")
        self._channels: dict[str, tuple[int, str]] = {}
        layers = {"grid": GRID_TYPE, "frame_stats": FRAME_STATS_TYPE}
        if self.timeline_cells:  # no tracked cell: no (empty) /evlog/timeline channel
            layers["timeline"] = TIMELINE_TYPE
        # the scene (evlog.output.scene): what pictures of the run draw over the grid; no
        # static map, no (empty) /evlog/map channel
        layers |= {"robot": POSE_TYPE, "field_of_view": POLYGON_TYPE}
        if static_map is not None:
            layers["map"] = OCCUPANCY_TYPE
        if params.perception:
            layers["perception"] = GRID_TYPE
        if params.occupancy:
            layers["occupancy"] = OCCUPANCY_TYPE
        self._register(layers)
        # output.grid_masses: float32 cells, or uint16 ones (lossy, said in the metadata)
        self._grid = grid_layout(params.grid_masses)
        # the full grid: each grid message covers a window of it (evlog.output.windows)
        whole = {GRID_METADATA_KEY: geometry_record(geometry, frame_id)}
        self._writer.add_metadata(METADATA_NAME, dict(metadata) | self._grid.metadata | whole)
        self._cells = geometry.rows * geometry.cols
        # the grids' CDR is made in place: a window's prefix, the cells packed after it
        self._layouts: dict[str, tuple[Window, CdrLayout]] = {}
        self._whole = Window.whole(geometry)
        self.messages = 0
        self.grids_written = 0
        """Frames whose ``/evlog/grid`` was written (``output.every``, and the last)."""
        self.window_cells: dict[str, int] = {"grid": 0, "perception": 0}
        """Cells written in each layer's windows, over the run (``-v``)."""
        self._last: tuple[FrameRecord | None, int] = (None, -1)
        """The last frame's record, whose grid :meth:`finish` writes if the rule did not
        (its arrays are the filter's, unchanged since no step follows the last frame),
        and the index of the last frame whose grid was written."""
        self.busy_seconds = 0.0
        """Time the writer thread spent serializing, compressing and writing: when it
        nears the run's wall time, the output bounds the run's speed."""
        self.cpu_seconds: dict[str, float] = {"total": 0.0, "zstd": 0.0, "crc32": 0.0}
        """The writer thread's CPU seconds (``time.thread_time``), set when it ends:
        ``total``, and of it compressing (``zstd``) and checksumming (``crc32``)
        chunks (:func:`~evlog.output.chunk_codec.thread_seconds`); the rest is mcap's
        Python, its copy of each message into the chunk, serializing the small
        messages and the file writes. :meth:`finish` adds the summary section's."""
        # a frame is up to five messages: grid, perception, occupancy, timeline, stats
        frame_bytes = self._cells * (self._grid.cell.itemsize + PERCEPTION_CELL.itemsize + 1)
        depth = 5 * max(1, min(4, _QUEUE_BYTES // frame_bytes))
        self._queue: queue.Queue[tuple[int, str, RosMessage, int] | None] = queue.Queue(depth)
        self._failure: BaseException | None = None
        self._aborted = False
        self._finished = False
        self._thread = threading.Thread(target=self._drain, name="evlog-writer", daemon=True)
        self._thread.start()

    def _register(self, layers: Mapping[str, str]) -> None:
        """Declare a channel for each of ``layers`` (layer -> type), in :data:`TOPICS` order."""
        schemas: dict[str, int] = {}
        for layer in TOPICS:
            if layer not in layers:
                continue
            typename = layers[layer]
            if typename not in schemas:
                schemas[typename] = self._writer.register_schema(
                    typename, "ros2msg", ros2_msgdef(typename).encode()
                )
            channel = self._writer.register_channel(
                TOPICS[layer], "cdr", schemas[typename], qos_metadata(latched=layer in LATCHED)
            )
            self._channels[layer] = (channel, typename)

    def _drain(self) -> None:
        """The writer thread: serialize and add messages in the order they came."""
        typestore = ros2_typestore()
        with chunk_codec.zstd_level(self.params.zstd_level), self._cpu_tally():
            while (item := self._queue.get()) is not None:
                if self._failure is not None or self._aborted:
                    continue  # keep draining so that the producer never blocks
                channel, typename, message, stamp_ns = item
                started = time.perf_counter()
                try:
                    # a memoryview: mcap's writer takes any buffer (its annotation says
                    # bytes), and a copy costs time
                    data = (
                        message
                        if isinstance(message, bytes | memoryview)
                        else typestore.serialize_cdr(message, typename)
                    )
                    self._writer.add_message(
                        channel, log_time=stamp_ns, data=cast(bytes, data), publish_time=stamp_ns
                    )
                # the writer thread hands any failure to the main thread (_check), which
                # raises it; left uncaught it would end the thread silently
                except BaseException as err:  # noqa: BLE001
                    self._failure = err
                self.busy_seconds += time.perf_counter() - started

    @contextlib.contextmanager
    def _cpu_tally(self) -> Iterator[None]:
        """Add the calling thread's CPU time within the block to :attr:`cpu_seconds`."""
        total, codec = time.thread_time(), chunk_codec.thread_seconds()
        try:
            yield
        finally:
            self.cpu_seconds["total"] += time.thread_time() - total
            for step, seconds in chunk_codec.thread_seconds().items():
                self.cpu_seconds[step] += seconds - codec[step]

    def _check(self) -> None:
        if self._failure is not None:
            raise OutputError(f"writing the run failed: {self._failure}") from self._failure

    def _write(self, layer: str, message: RosMessage, stamp_ns: int) -> None:
        self._check()
        channel, typename = self._channels[layer]
        self._queue.put((channel, typename, message, stamp_ns))
        self.messages += 1

    def write(self, record: FrameRecord) -> None:
        """Queue the messages of one frame, in the order they are written."""
        stamp_ns = record.stamp_ns
        self._write_perception(record)
        if record.index % self.every == 0:
            self._write_estimate(record)
        self._last = (record, self._last[1])
        if record.tracked is not None and self.timeline_cells:
            self._write_timeline(record.index, stamp_ns, record.tracked)
        self._write("frame_stats", frame_stats_message(record, self.frame_id), stamp_ns)
        if self._static_map is not None:
            self._write("map", map_message(self._static_map, self.frame_id, stamp_ns), stamp_ns)
            self._static_map = None
        if record.view is not None:
            self._write("robot", pose_message(record.view.pose, self.frame_id, stamp_ns), stamp_ns)
            message = field_of_view_message(record.view.field_of_view, self.frame_id, stamp_ns)
            self._write("field_of_view", message, stamp_ns)

    def _write_perception(self, record: FrameRecord) -> None:
        """``/evlog/perception`` for a frame (every frame: replay needs them all).

        Copied as :attr:`~FrameRecord.perception_cdr` holds it, when it does.
        """
        if "perception" not in self._channels:
            return
        if record.perception_cdr is not None:
            self._write("perception", record.perception_cdr, record.stamp_ns)
            return
        planes = record.perception.planes
        box = record.perception.bounds
        window = perception_window(planes, box) if self.params.windows else self._whole
        message, cells = self._layout("perception", window).buffer(record.stamp_ns)
        floats = cells.view(np.float32).reshape(window.cells, len(PERCEPTION_FIELDS))
        pack_planes_window(planes, window.row, window.col, window.cols, floats)
        self._write("perception", message, record.stamp_ns)
        self.window_cells["perception"] += window.cells

    def _write_estimate(self, record: FrameRecord) -> None:
        """``/evlog/grid`` (and ``/evlog/occupancy``) for a frame.

        The window of its cells that are not vacuous (:func:`~evlog.output.windows.
        estimate_window`).
        """
        planes, readings, stamp_ns = record.planes, record.readings, record.stamp_ns
        evidence = record.evidence
        window = estimate_window(planes, evidence) if self.params.windows else self._whole
        message, cells = self._layout("grid", window).buffer(stamp_ns)
        layers = readings.label, readings.decision, readings.occupancy
        self._grid.pack_window(planes, layers, window, cells)
        self._write("grid", message, stamp_ns)
        self.grids_written += 1
        self.window_cells["grid"] += window.cells
        self._last = (self._last[0], record.index)
        if "occupancy" in self._channels:
            message, cells = self._layout("occupancy", window).buffer(stamp_ns)
            part = readings.occupancy[
                window.row : window.row + window.rows, window.col : window.col + window.cols
            ]
            cells.reshape(window.rows, window.cols)[...] = part.view(np.uint8)
            self._write("occupancy", message, stamp_ns)

    def _layout(self, layer: str, window: Window) -> CdrLayout:
        """The CDR layout of ``layer``'s message over ``window`` (the last one kept)."""
        kept = self._layouts.get(layer)
        if kept is not None and kept[0] == window:
            return kept[1]
        geometry = window.geometry(self.geometry)
        if layer == "occupancy":
            empty = occupancy_message(np.zeros((0, 0), np.int8), geometry, self.frame_id, 0)
            layout = CdrLayout.of_size(empty, OCCUPANCY_TYPE, window.cells)
        else:
            cell, fields = (
                (PERCEPTION_CELL, PERCEPTION_FIELDS)
                if layer == "perception"
                else (self._grid.cell, self._grid.fields)
            )
            empty = grid_message(np.zeros(0, cell), fields, geometry, self.frame_id, 0)
            layout = CdrLayout.of_size(empty, GRID_TYPE, window.cells * cell.itemsize)
        self._layouts[layer] = (window, layout)
        return layout

    def _write_timeline(self, frame: int, stamp_ns: int, tracked: TrackedCells) -> None:
        """``/evlog/timeline``: the tracked cells at this frame."""
        message = timeline_message(
            frame,
            stamp_ns,
            self.frame_id,
            self.timeline_cells,
            self.geometry,
            tracked.masses,
            tracked.labels,
            tracked.counters,
        )
        self._write("timeline", message, stamp_ns)

    def finish(self, readings: Mapping[str, str] | None = None) -> None:
        """Wait for the writer thread, then write the summary section and the footer.

        ``readings``: what the whole run's readings showed, written as the
        :data:`READINGS_METADATA_NAME` metadata record. Once only: a second call
        does nothing.
        """
        if self._finished:
            return
        last, written = self._last
        if last is not None and written != last.index:
            # the last frame's grid, after its other messages (same stamp): checks and
            # pictures of "the end of the run" read it
            self._write_estimate(last)
        self._stop()
        self._check()
        if readings:
            self._writer.add_metadata(READINGS_METADATA_NAME, dict(readings))
        started = time.perf_counter()
        with chunk_codec.zstd_level(self.params.zstd_level), self._cpu_tally():
            self._writer.finish()  # type: ignore[no-untyped-call]
        self.busy_seconds += time.perf_counter() - started
        self._finished = True

    def abort(self) -> None:
        """Stop the writer thread and wait for it, dropping what is still queued.

        For a run that failed or was interrupted: the file stays incomplete (its
        atomic output throws it away), and no thread outlives the run holding grids.
        """
        self._aborted = True
        self._stop()

    def _stop(self) -> None:
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()

    def __enter__(self) -> RunWriter:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        if kind is None:
            self.finish()
        else:
            self.abort()
