"""``evlog process``: a recording in, the run's MCAP and CSV summaries out, in one pass.

The command: docs/commands.md#evlog-process; what it cannot use: docs/robustness.md.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from evlog import __version__
from evlog.config import Config, to_yaml
from evlog.errors import ConfigError, RecordingError, SensorError
from evlog.evidence import EvidentialFilter, PerceptionGrid, fuse_sensor_grids
from evlog.grid_choice import GridChoice, choose_grid, needs_extent, place_map, with_grid
from evlog.interrupts import raise_if_interrupted
from evlog.measurements import Frame, FrameIssues, GridGeometry, StaticMap
from evlog.output.atomic import Input
from evlog.output.frame_record import (
    FrameCounts,
    FrameRecord,
    FrameSink,
    SensorView,
    TrackedCells,
)
from evlog.output.grid_every import EVERY_METADATA_KEY, GridEvery, grid_every
from evlog.output.run_outputs import run_outputs
from evlog.output.scene import field_of_view
from evlog.recording.depth import nan_report
from evlog.recording.dropouts import dropout_report, readings_record
from evlog.recording.extent import sensor_extent
from evlog.recording.frames import frames
from evlog.recording.map_input import load_map_yaml, recording_map
from evlog.recording.point_cloud import cloud_report, clouds_record
from evlog.recording.reader import Recording, open_recording
from evlog.recording.reading_stats import ReadingStats
from evlog.recording.roles import RoleAssignment, assign_roles
from evlog.ros.digest import file_digest
from evlog.sensors import AudioGrid, AudioModel, VideoDepthModel, VideoGrid

__all__ = [
    "SENSOR_REFUSED",
    "FilterRun",
    "Progress",
    "RunStart",
    "RunSummary",
    "StrictError",
    "input_records",
    "process_recording",
    "roles_record",
    "run_metadata",
    "timeline_cells",
]

Progress = Callable[[int, float], None]
"""Called after each frame with the frames done and the frame's stamp in seconds."""


@dataclass(frozen=True, slots=True)
class RunStart:
    """What a run knows once its first frame is made: told to the user at the start."""

    notes: tuple[str, ...]
    """What evlog chose on its own: the grid source and the topic of each role."""
    world_frame: str
    """The frame the grid lies in."""
    total_frames: int | None
    """Depth messages the recording's summary (index) lists: the frames to expect, at
    most (None when the recording does not say)."""


STAGES = ("read", "sensor grids", "fusion", "filter", "write")

SENSOR_REFUSED = "sensor model refused the frame"
"""The skip reason of frames a sensor model cannot read; the first such error's
message is kept in :attr:`RunSummary.examples`."""


class Stopwatch:
    """Wall time and the main thread's CPU time per pipeline stage, summed over frames.

    Wall time minus CPU time is what the stage waited: for ``write``, on the writer
    thread's queue; for any stage, for a core (the host's other load) or the GIL.
    """

    def __init__(self) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        self.cpu: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        """Stage -> CPU seconds of the thread that lapped (``time.thread_time``)."""
        self._last = time.perf_counter()
        self._last_cpu = time.thread_time()

    def lap(self, stage: str) -> None:
        """Charge the time since the previous lap to ``stage``."""
        now, now_cpu = time.perf_counter(), time.thread_time()
        self.seconds[stage] += now - self._last
        self.cpu[stage] += now_cpu - self._last_cpu
        self._last, self._last_cpu = now, now_cpu


@dataclass(slots=True)
class RunSummary:
    """What a run did: for the closing summary and for ``--jobs`` reports."""

    input: Path
    output: Path
    frames: int = 0
    written: int = 0
    """Frames whose grids were written (``output.every``, and the last)."""
    every: GridEvery | None = None
    """The frames whose grid the run wrote, as chosen (``output.every``)."""
    window_cells: dict[str, int] = field(default_factory=dict)
    """Cells the run's grid messages covered, per layer (``grid``, ``perception``)."""
    grid_cells: int = 0
    """The cells of the run's whole grid."""
    reading: ReadingStats = field(default_factory=ReadingStats)
    """What reading the recording found: skipped depth messages, bad readings,
    damage, the roles chosen (empty for a replay from the run's own grids)."""
    refused: int = 0
    """Frames the sensor models refused (:data:`SENSOR_REFUSED`)."""
    seconds: float = 0.0
    recording_seconds: float = 0.0
    """Span of the frames' stamps."""
    output_bytes: int = 0
    stages: dict[str, float] = field(default_factory=dict)
    """Stage -> wall seconds in the main thread (``write``: packing the grids, handing
    them over to the writer thread, and waiting for it when it lags)."""
    stages_cpu: dict[str, float] = field(default_factory=dict)
    """Stage -> CPU seconds of the main thread (:attr:`stages` less the waits)."""
    writer_busy: float = 0.0
    """Seconds the writer thread worked (serializing, compressing, writing) beside
    the main thread: near :attr:`seconds`, the output bounds the run's speed."""
    writer_cpu: dict[str, float] = field(default_factory=dict)
    """The writer thread's CPU seconds: ``total``, and of it ``zstd`` and ``crc32``
    (:attr:`RunWriter.cpu_seconds <evlog.output.run_writer.RunWriter.cpu_seconds>`)."""
    grid_notes: list[str] = field(default_factory=list)
    """How the grid was chosen (its source, margin, an opt-in depth model); a replay
    from the run's grids: the run's roles. The first lines of :attr:`chosen`."""
    examples: dict[str, str] = field(default_factory=dict)
    """Skip reason -> the first error behind it, where the reason is a class of errors."""
    totals: FrameCounts = field(default_factory=FrameCounts)
    """The per-frame counts (``frames.csv``'s) summed over the run."""
    output_notes: list[str] = field(default_factory=list)
    """What was found beside the outputs: temporary folders earlier runs left."""

    @property
    def skipped(self) -> Counter[str]:
        """Reason -> frames skipped: depth messages that made no frame, and refusals."""
        skipped = Counter(self.reading.skipped)
        if self.refused:
            skipped[SENSOR_REFUSED] += self.refused
        return skipped

    @property
    def chosen(self) -> list[str]:
        """What evlog chose on its own: grid, roles, world frame, clocks (for the log)."""
        reading = self.reading
        roles = reading.roles
        chosen = [f"{role}: {how}" for role, how in roles.chosen.items()] if roles else []
        return [*self.grid_notes, *chosen, *reading.notes]

    @property
    def notes(self) -> list[str]:
        """:attr:`chosen`, what the run's readings showed (NaN, no-return), the outputs'."""
        reading = self.reading
        nan = [
            nan_report(topic, beams, reading.nan_ranges[topic], reading.nan_is)
            for topic, beams in sorted(reading.beams.items())
        ]
        inf = [
            dropout_report(topic, beams, reading.dropouts[topic], reading.inf_is)
            for topic, beams in sorted(reading.beams.items())
            if topic in reading.dropouts
        ]
        clouds = [
            line
            for topic, tally in sorted(reading.cloud_bins.items())
            for line in cloud_report(topic, tally)
        ]
        lines = [*nan, *inf]
        return [*self.chosen, *(line for line in lines if line), *clouds, *self.output_notes]

    def problems(self) -> list[str]:
        """Everything that was wrong, one line each; empty for a clean run."""
        return self.reading.problem_lines(self.skipped, self.examples)


class StrictError(RecordingError):
    """A ``strict`` run that met damage, skipped frames or bad readings.

    Raised before the outputs are put in place: nothing is written, an existing
    output is left as it was. :attr:`summary` holds the whole report.
    """

    def __init__(self, summary: RunSummary) -> None:
        problems = summary.problems()
        more = f" and {len(problems) - 1} more" if len(problems) > 1 else ""
        super().__init__(f"{summary.input}: --strict: {problems[0]}{more}; no output written")
        self.summary = summary


def input_records(paths: Sequence[Path]) -> list[dict[str, str]]:
    """``[{"name", "sha256", "path", "absolute"}]`` of the recordings at ``paths``.

    ``path`` is the path as given (relative to the folder evlog ran in), ``absolute``
    the same made absolute: where replay and check look for the recording again
    (:func:`~evlog.runs.run_reader.find_run_input`), before looking beside the run.
    """
    return [
        {
            "name": p.name,
            "sha256": file_digest(p),
            "path": str(p),
            "absolute": os.path.abspath(p),
        }
        for p in paths
    ]


def run_metadata(config: Config, inputs: Sequence[Mapping[str, str]]) -> dict[str, str]:
    """The ``evlog`` metadata record: version, effective config, inputs and digests."""
    return {
        "version": __version__,
        "config": to_yaml(config.tree),
        "inputs": json.dumps([dict(record) for record in inputs]),
    }


def roles_record(roles: RoleAssignment, stats: ReadingStats, choice: GridChoice) -> str:
    """The run's ``roles`` metadata, as JSON.

    Each role's topic and how it was found, the world frame and why, and the grid
    and where it came from.
    """
    g = choice.geometry
    record = {
        "depth": roles.depth,
        "humans": roles.humans,
        "sound": roles.sound,
        "pose": roles.pose,
        "tf": list(roles.tf),
        "map": roles.map,
        "fixed_sensor": roles.fixed_sensor,
        "chosen": dict(roles.chosen),
        "world_frame": stats.world_frame,
        "world_why": stats.world_why,
        "grid": {
            "rows": g.rows,
            "cols": g.cols,
            "resolution": g.resolution,
            "origin": [g.origin_x, g.origin_y],
            "source": choice.source,
            "line": choice.line,
            "margin": choice.margin,
        },
    }
    return json.dumps(record)


def _grid_source(
    recording: Recording, config: Config
) -> tuple[GridChoice, StaticMap | None, RoleAssignment]:
    """The grid (:func:`~evlog.grid_choice.choose_grid`), its static map, and the roles.

    The roles leave the map topic out when its frame is not the grid's.
    """
    grid = config.grid
    roles = assign_roles(recording, config.recording)
    extent = None
    if needs_extent(config, roles):
        extent = sensor_extent(recording, config.recording, roles)
        roles = place_map(recording, config, roles, extent)
    static_map = None
    if grid.map_yaml is not None:
        static_map = load_map_yaml(grid.map_yaml)
        source = f"static map {grid.map_yaml}"
    else:
        static_map = recording_map(recording, roles)
        source = "the recording's map topic"
    explicit = grid.size is not None and grid.origin is not None
    if static_map is None and roles.map is not None and recording.damage and not explicit:
        # the map may be what the damage cost: a grid from the trajectory would differ
        raise RecordingError(
            f"{recording.path}: no static map to take the grid from in this damaged "
            f"recording ({recording.damage}); set grid.resolution, grid.size and "
            "grid.origin, or grid.map_yaml"
        )
    choice = choose_grid(
        recording, config, roles, static_map.geometry if static_map else None, source, extent
    )
    if static_map is not None and choice.map_cells is not None:
        first_row, end_row, first_col, end_col = choice.map_cells
        cells = static_map.occupied[first_row:end_row, first_col:end_col].copy()
        static_map = StaticMap(choice.geometry, cells)  # the map cut to what is seen
    if static_map is not None and static_map.geometry != choice.geometry:
        static_map = None  # the map's walls only apply on its own grid
    return choice, static_map, roles


class FilterRun:
    """Perception grids in, filter steps out, each frame's record to the sinks.

    Shared by process and replay. Each :meth:`step` builds the frame's
    :class:`~evlog.output.frame_record.FrameRecord` once and gives it to every sink
    (the run writer, the CSV tables: :func:`~evlog.output.run_outputs.run_outputs`),
    in order; a replay that only compares has none.
    """

    def __init__(
        self,
        geometry: GridGeometry,
        config: Config,
        sinks: Sequence[FrameSink] = (),
        cells: Sequence[tuple[int, int]] = (),
    ) -> None:
        """Start a run of the filter on ``geometry``; ``cells``: the tracked cells."""
        self.geometry = geometry
        self.config = config
        self.filter = EvidentialFilter.from_params(geometry.shape, config.filter)
        self.sinks = list(sinks)
        self.cells = tuple(cells)
        self.flat_cells = np.array([r * geometry.cols + c for r, c in self.cells], np.intp)
        self.frames = 0
        self.watch = Stopwatch()
        self.last_perception: PerceptionGrid | None = None
        """The last frame's perception grid, once :meth:`step` has used it."""

    def step(
        self,
        stamp_ns: int,
        perception: PerceptionGrid,
        conflict_eq2: float,
        counts: FrameCounts,
        *,
        view: SensorView | None = None,
        perception_cdr: bytes | None = None,
    ) -> FrameRecord:
        """Run one frame through the filter, eqs (7)-(19), and give it to the sinks.

        ``conflict_eq2``: the conflict the perception rule moved onto F, eq (2);
        ``view``: the depth sensor's pose and field of view; ``perception_cdr``: the
        ``/evlog/perception`` message already serialized. Returns the frame's
        record, whose arrays are the filter's until its next step.
        """
        raise_if_interrupted()  # a Ctrl-C that a numba compile swallowed stops here
        report = self.filter.step(perception, stamp=stamp_ns * 1e-9)
        planes = self.filter.planes(copy=False)  # packed by the sinks before the next step
        self.watch.lap("filter")
        tracked = None
        if self.cells:
            flat = self.flat_cells
            readings = self.filter.readings()
            tracked = TrackedCells(
                masses=planes.reshape(planes.shape[0], -1)[:, flat].T,
                labels=readings.label.reshape(-1)[flat],
                decisions=readings.decision.reshape(-1)[flat],
                counters=self.filter.counter_at(flat),
            )
        record = FrameRecord(
            index=self.frames,
            stamp_ns=stamp_ns,
            perception=perception,
            planes=planes,
            read=self.filter.readings,
            conflict_eq2=conflict_eq2,
            conflict_eq13=report.conflict_to_mobile,
            conflict_eq14=report.conflict_to_free,
            mean_ignorance=float(planes[-1].mean(dtype=np.float64)),
            counts=counts,
            tracked=tracked,
            view=view,
            perception_cdr=perception_cdr,
            evidence=self.filter.evidence(),
        )
        for sink in self.sinks:
            sink.write(record)
        self.last_perception = perception
        self.frames += 1
        self.watch.lap("write")
        return record


def timeline_cells(geometry: GridGeometry, config: Config, where: str) -> list[tuple[int, int]]:
    """The tracked cells: ``timeline.cells`` and the cells of ``timeline.points``."""
    cells: list[tuple[int, int]] = []
    for row, col in config.timeline.cells:
        if not (0 <= row < geometry.rows and 0 <= col < geometry.cols):
            raise ConfigError(
                f"{where}: timeline cell ({row}, {col}) is outside the "
                f"{geometry.rows} x {geometry.cols} grid"
            )
        cells.append((row, col))
    for x, y in config.timeline.points:
        cell = geometry.cell_of(x, y)
        if cell is None:
            raise ConfigError(f"{where}: timeline point ({x}, {y}) is outside the grid")
        cells.append(cell)
    return list(dict.fromkeys(cells))


def _frame_counts(
    video: VideoGrid, audio: AudioGrid, issues: FrameIssues, refused: int
) -> FrameCounts:
    """What the sensor models made of a frame's readings, and its reading issues.

    ``refused``: the frames the sensor models refused since the previous frame.
    """
    readings, detections = video.readings, video.detections
    return FrameCounts(
        depth_beams=int(readings.beams),
        invalid_ranges=int(readings.invalid),
        no_return_ranges=int(readings.no_return),
        detections_placed=int(detections.placed),
        detections_ignored=int(detections.ignored),
        sound_sources_kept=int(audio.kept),
        sound_sources_ignored=int(audio.faint + audio.not_finite),
        detections_dropped=issues.detections_dropped,
        sound_sources_dropped=issues.sound_sources_dropped,
        skipped_before=issues.skipped_before + refused,
        time_gap=int(issues.time_gap),
        pose_jump=int(issues.pose_jump),
    )


def depth_rate(recording: Recording, roles: RoleAssignment) -> float | None:
    """The depth topic's messages per second, by log time (None: fewer than two).

    One pass over that topic's messages, undecoded.
    """
    if roles.depth is None or roles.depth not in recording.topics:
        return None
    first = last = None
    count = 0
    try:
        for _, _, log_time, _ in recording.raw_messages([roles.depth]):
            first = log_time if first is None else first
            last = log_time
            count += 1
    except RecordingError:  # damage: the rate of what was read
        pass
    if first is None or last is None or count < 2 or last <= first:
        return None
    return (count - 1) / ((last - first) * 1e-9)


def _grid_every(
    summary: RunSummary,
    config: Config,
    geometry: GridGeometry,
    recording: Recording,
    roles: RoleAssignment,
) -> GridEvery:
    """The frames whose grid a run of ``recording`` writes (``output.every``).

    Said in the run's report and kept in ``summary``.
    """
    setting = config.output.every
    rate = depth_rate(recording, roles) if setting == "auto" else None
    every = grid_every(setting, geometry, rate)
    summary.every, summary.grid_cells = every, geometry.rows * geometry.cols
    summary.grid_notes.append(every.line)
    return every


def _depth_count(recording: Recording, roles: RoleAssignment) -> int | None:
    """The depth topic's message count, from the recording's summary (index)."""
    if roles.depth is None or roles.depth not in recording.topics:
        return None
    return recording.topics[roles.depth].count or None


def process_recording(
    source: Path,
    target: Path,
    config: Config,
    *,
    csv_dir: Path | None = None,
    force: bool = False,
    strict: bool = False,
    progress: Progress | None = None,
    on_start: Callable[[RunStart], None] | None = None,
    inputs: Sequence[Path | Input] = (),
) -> RunSummary:
    """Process the recording at ``source`` into the run MCAP ``target`` (and CSVs).

    ``progress``: called after each frame; ``on_start``: called once, when the first
    frame is made, with the choices, world frame and expected frame count.
    ``inputs``: the other files the command reads (a config file, a replayed run);
    no output replaces them, nor ``source`` (:func:`~evlog.output.atomic.
    refuse_replacing_inputs`).

    Raises:
        RecordingError: the recording cannot be read, or holds no usable frame.
        StrictError: ``strict``, and the summary lists problems (no output written).
        OutputError: an output exists (without ``force``) or cannot be written.

    """
    started = time.perf_counter()
    summary = RunSummary(source, target)
    read = (source, *inputs)
    with open_recording(source) as recording, _grid_memory(config) as grid:
        scene = _SensorModels.of(recording, config, summary, grid)
        config = scene.config
        metadata = run_metadata(config, input_records([source]))
        with run_outputs(
            target, csv_dir, force=force, geometry=scene.geometry, cells=scene.cells, inputs=read
        ) as outputs:
            summary.output_notes.extend(outputs.notes)
            run: FilterRun | None = None
            first_stamp = 0
            refused = 0  # frames the sensor models refused since the last one made
            stream = frames(recording, config.recording, scene.roles)
            summary.reading = stream.stats
            for frame in stream:
                if run is None:
                    world = stream.world_frame  # named or chosen: every output's frame_id
                    if stream.stats.estimated_poses is not None:
                        metadata["poses"] = stream.stats.estimated_poses
                    metadata["roles"] = roles_record(scene.roles, stream.stats, scene.choice)
                    every = _grid_every(summary, config, scene.geometry, recording, stream.roles)
                    metadata[EVERY_METADATA_KEY] = every.record()
                    outputs.start_run(
                        world, config.output, metadata, scene.static_map, every=every.every
                    )
                    run = FilterRun(scene.geometry, config, outputs.sinks, scene.cells)
                    first_stamp = frame.stamp_ns
                    if on_start is not None:
                        on_start(
                            RunStart(
                                tuple(summary.chosen), world, _depth_count(recording, stream.roles)
                            )
                        )
                run.watch.lap("read")
                refused = _process_frame(frame, run, scene, config, summary, refused)
                summary.recording_seconds = (frame.stamp_ns - first_stamp) * 1e-9
                if progress is not None and refused == 0:
                    progress(run.frames, frame.stamp)
            if run is None or run.frames == 0:
                reasons = "; ".join(summary.problems()) or "no depth message"
                raise RecordingError(f"{source}: no frame could be made ({reasons})")
            assert outputs.writer is not None  # process always writes a run
            summary.frames = run.frames
            summary.stages, summary.stages_cpu = run.watch.seconds, run.watch.cpu
            if strict and summary.problems():
                summary.seconds = time.perf_counter() - started
                raise StrictError(summary)
            readings = readings_record(stream.stats.dropouts, stream.stats.inf_is)
            readings |= clouds_record(stream.stats.cloud_bins)
            outputs.finish(readings)  # a full disk shows here, before any output is put in place
            run.watch.lap("write")
            writer = outputs.writer
            summary.writer_busy, summary.writer_cpu = writer.busy_seconds, writer.cpu_seconds
            # the grids written, the last frame's included (finish writes it)
            summary.written, summary.window_cells = writer.grids_written, writer.window_cells
    summary.seconds = time.perf_counter() - started
    summary.output_bytes = target.stat().st_size
    return summary


@contextmanager
def _grid_memory(config: Config) -> Iterator[list[GridGeometry]]:
    """Turn running out of memory for the grid into a ConfigError naming its settings.

    The block puts the grid in the list once it is chosen; numpy's
    ``_ArrayMemoryError`` (a ``MemoryError``) says what one array needed.
    """
    grid: list[GridGeometry] = []
    try:
        yield grid
    except MemoryError as err:
        if not grid:
            raise
        raise ConfigError(_no_memory(grid[0], config, err)) from err


def _no_memory(geometry: GridGeometry, config: Config, err: MemoryError) -> str:
    shape, dtype = getattr(err, "shape", None), getattr(err, "dtype", None)
    needed = ""
    if isinstance(shape, tuple) and isinstance(dtype, np.dtype):
        size = math.prod(shape) * dtype.itemsize
        needed = f": one of its arrays alone needs {size / 2**30:,.1f} GiB"
    return (
        f"not enough memory for the grid of {geometry.rows:,} rows x {geometry.cols:,} "
        f"columns of {geometry.resolution:g} m ({geometry.rows * geometry.cols:,} cells)"
        f"{needed}; its size comes from grid.size and grid.resolution (or the map or "
        f"trajectory it is chosen from), and grid.max_cells = {config.grid.max_cells:,} "
        "bounds it"
    )


@dataclass(frozen=True, slots=True)
class _SensorModels:
    """The sensor models a recording's frames are turned into grids with, and their grid."""

    geometry: GridGeometry
    static_map: StaticMap | None
    video: VideoDepthModel
    audio: AudioModel
    cells: list[tuple[int, int]]
    config: Config
    """The run's config, with the grid evlog chose (for the run's metadata)."""
    roles: RoleAssignment
    """The roles the frames are read with (the map topic left out when its frame is
    not the grid's)."""
    choice: GridChoice
    """The grid and where it came from."""

    @classmethod
    def of(
        cls, recording: Recording, config: Config, summary: RunSummary, grid: list[GridGeometry]
    ) -> _SensorModels:
        """The scene of ``recording``; its grid is put in ``grid`` once chosen."""
        choice, static_map, roles = _grid_source(recording, config)
        geometry = choice.geometry
        grid.append(geometry)
        summary.grid_notes.append(choice.line)
        if choice.margin is not None:
            summary.grid_notes.append(choice.margin)
        if config.video.depth_model != "spec":
            summary.grid_notes.append(
                f"depth model: {config.video.depth_model} (video.depth_model; spec 1.1 is "
                "'spec'), an opt-in variant of mapping practice"
            )
        if choice.chosen:
            config = with_grid(config, geometry)
        return cls(
            geometry,
            static_map,
            VideoDepthModel(geometry, config.video, static_map, config.map),
            AudioModel(geometry, config.audio, static_map, config.map),
            timeline_cells(geometry, config, str(recording.path)),
            config,
            roles,
            choice,
        )


def _process_frame(
    frame: Frame,
    run: FilterRun,
    scene: _SensorModels,
    config: Config,
    summary: RunSummary,
    refused: int,
) -> int:
    """One frame through sensor grids, fusion, filter and outputs.

    ``refused``: frames the sensor models refused since the last one made; returns
    the new count (0 when this frame was made).
    """
    try:
        video = scene.video.grid(frame.depth, frame.humans)
        audio = scene.audio.grid(frame.sound)
    except SensorError as err:
        summary.refused += 1
        summary.examples.setdefault(SENSOR_REFUSED, str(err))
        return refused + 1
    # the depth sensor's pose and field of view, for pictures of the run
    view_range = config.video.max_range or frame.depth.range_max
    view = SensorView(frame.depth.pose, field_of_view(frame.depth, view_range))
    run.watch.lap("sensor grids")
    # the previous frame's perception is written out: its planes are reused
    perception, conflict = fuse_sensor_grids(audio.grid, video.grid, into=run.last_perception)
    run.watch.lap("fusion")
    counts = _frame_counts(video, audio, frame.issues, refused)
    summary.totals += counts
    run.step(frame.stamp_ns, perception, conflict, counts, view=view)
    return 0
