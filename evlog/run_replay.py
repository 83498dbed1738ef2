"""``evlog replay``: a run again with altered parameters, and what changed.

When it re-runs the filter alone and when the recording: docs/commands.md#evlog-replay.
"""

from __future__ import annotations

import contextlib
import csv
import enum
import json
import os
import tempfile
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog import __version__
from evlog.config import Config, changed_keys, load_config
from evlog.errors import ConfigError, RecordingError
from evlog.evidence import CellReadings, EvidentialFilter, estimate_difference
from evlog.output.atomic import Input, atomic_output
from evlog.output.csv_tables import float64_text, seconds_text
from evlog.output.frame_record import FrameCounts, SensorView
from evlog.output.grid_every import EVERY_METADATA_KEY, grid_every
from evlog.output.run_messages import frame_counts
from evlog.output.run_outputs import run_outputs
from evlog.pipeline import (
    FilterRun,
    Progress,
    RunSummary,
    process_recording,
    run_metadata,
    timeline_cells,
)
from evlog.ros.digest import file_digest
from evlog.runs.origin import run_roles_line
from evlog.runs.run_reader import (
    RunFrame,
    RunInfo,
    find_run_input,
    read_run_info,
    run_frames,
    run_static_map,
)

__all__ = [
    "COMPARISON_COLUMNS",
    "FILTER_ONLY_SECTIONS",
    "FrameChange",
    "ReplayResult",
    "compare_runs",
    "replay",
    "replay_inputs",
    "write_comparison",
]

FILTER_ONLY_SECTIONS: Final = frozenset({"filter", "output", "timeline"})
"""Sections whose changes the stored perception grids suffice for."""


@dataclass(frozen=True, slots=True)
class FrameChange:
    """How one frame of the new run differs from the old one."""

    frame: int
    stamp_ns: int
    labels_changed: int
    """Cells whose max-mass label differs."""
    max_mass_difference: float
    """Largest absolute difference of any focal set's mass in any cell."""


@dataclass(slots=True)
class ReplayResult:
    """What a replay did and found."""

    summary: RunSummary
    mode: str
    """``"filter"`` (from the stored perception) or ``"recording"`` (read again)."""
    changes: dict[str, tuple[object, object]]
    frames: list[FrameChange] = field(default_factory=list)
    compared_with: str = "the run's grids"
    """What the new estimate was compared with: the run's stored grids, or the run's
    estimate recomputed from its perception grids (filter-only replays)."""
    first_stamp_ns: int | None = None
    """The stamp of the new run's first frame, that ``comparison.csv``'s ``t`` counts
    from (None: no frame)."""


class _Baseline(enum.Enum):
    """Where the run's own estimate, to compare the new one with, comes from."""

    STORED = "the run's stored grids"
    RECOMPUTED = "the run's estimate, recomputed from its perception grids"
    SAME = "the run's estimate (the same filter parameters: no change)"


class _RunEstimate:
    """The replayed run's own estimate at each frame, to compare the new one with.

    Three sources, because each is the cheapest right one in its case. The run's
    stored grids (``STORED``) are always right, but reading them means
    decompressing and decoding a 36-byte cell per grid cell, every frame, which
    costs more than the new filter's step itself; so when this evlog reproduces
    the run, a second filter with the run's own parameters recomputes its estimate
    from the perception grids that the replay reads anyway (``RECOMPUTED``), and
    when the filter parameters did not change either, that second filter would be
    the new one, step for step, and nothing is computed at all (``SAME``). Whether
    this evlog reproduces the run is decided by :func:`_reproduces_run`: the
    run's first two grids must come out bit for bit, and the run must have been
    written by this very version, since two grids cannot show every later
    difference (a staticity counter that reaches ``delta_t``, a rule that only a
    later frame meets) and only the same code guarantees the same arithmetic
    throughout. A run of another version is compared with its stored grids, so that
    what the new version changes shows as changes, not as nothing.
    """

    __slots__ = ("baseline", "info", "shadow", "tolerance")

    def __init__(self, info: RunInfo, old: Config, new: Config) -> None:
        self.info = info
        self.tolerance = info.grid.tolerance
        if not _reproduces_run(info, old):
            self.baseline = _Baseline.STORED
        elif old.filter == new.filter:
            self.baseline = _Baseline.SAME
        else:
            self.baseline = _Baseline.RECOMPUTED
        self.shadow = (
            EvidentialFilter.from_params(info.geometry.shape, old.filter)
            if self.baseline is _Baseline.RECOMPUTED
            else None
        )

    @property
    def reads_grids(self) -> bool:
        """Whether the comparison needs the run's stored grids."""
        return self.baseline is _Baseline.STORED

    @property
    def description(self) -> str:
        """What the comparison is made against, for the user."""
        if self.baseline is _Baseline.STORED and self.tolerance:
            return f"{self.baseline.value} ({_within(self.tolerance)})"
        return self.baseline.value

    def change(
        self, index: int, frame: RunFrame, planes: NDArray[np.float32], readings: CellReadings
    ) -> FrameChange | None:
        """How the new estimate ``planes`` / ``readings`` differs at frame ``index``.

        None at frames the run wrote no grid for. Call once per frame, in order.
        """
        if self.shadow is not None and frame.perception is not None:
            self.shadow.step(frame.perception, stamp=frame.stamp_ns * 1e-9)
        if not self.info.wrote_grid(index):
            return None
        if self.baseline is _Baseline.SAME:
            return FrameChange(index, frame.stamp_ns, 0, 0.0)
        if self.shadow is not None:
            theirs, label = self.shadow.planes(copy=False), self.shadow.readings().label
        elif frame.masses is not None and frame.label is not None:
            theirs, label = frame.masses, frame.label
        else:
            return None
        # stored uint16 masses: a difference the rounding explains is none
        tolerance = self.tolerance if self.shadow is None else 0.0
        return _frame_change(
            index, frame.stamp_ns, (theirs, label), (planes, readings.label), tolerance
        )


def _within(tolerance: float) -> str:
    """How a comparison with compact (uint16) masses counts differences, for the user."""
    return (
        f"uint16 masses: differences up to {tolerance:.3g} count as none, the rounding's "
        "bound (one step of 1/65535, plus the float32 sum's distance from 1); labels "
        "are compared exactly"
    )


def _frame_change(
    index: int,
    stamp_ns: int,
    theirs: tuple[NDArray[np.float32], NDArray[np.uint8]],
    ours: tuple[NDArray[np.float32], NDArray[np.uint8]],
    tolerance: float,
) -> FrameChange:
    """How estimate ``ours`` (mass planes, labels) differs from ``theirs`` at one frame.

    A largest mass difference within ``tolerance`` (what stored uint16 masses' rounding
    explains) counts as none.
    """
    (their_planes, their_label), (our_planes, our_label) = theirs, ours
    changed, largest = estimate_difference(
        their_planes.reshape(their_planes.shape[0], -1),
        our_planes.reshape(our_planes.shape[0], -1),
        their_label.reshape(-1),
        our_label.reshape(-1),
    )
    return FrameChange(index, stamp_ns, changed, largest if largest > tolerance else 0.0)


def _reproduces_run(info: RunInfo, old: Config, grids: int = 2) -> bool:
    """Whether a filter with the run's parameters gives the run's first ``grids`` grids.

    Two grids: the first frame is the perception alone, the second also goes
    through the discounting and the conflict rules.
    """
    if info.version != __version__:
        return False
    probe = EvidentialFilter.from_params(info.geometry.shape, old.filter)
    frames = run_frames(info, skip=("timeline", "frame_stats", "robot", "field_of_view"))
    try:
        for frame in frames:
            if frame.perception is None:
                return False
            probe.step(frame.perception, stamp=frame.stamp_ns * 1e-9)
            if frame.masses is None or frame.label is None:
                continue
            if not (  # compact (uint16) masses: rounded as the run's were, then equal
                np.array_equal(info.grid.stored(probe.planes(copy=False)), frame.masses)
                and np.array_equal(probe.readings().label, frame.label)
            ):
                return False
            grids -= 1
            if grids == 0:
                break
    finally:
        frames.close()
    return True


def _filter_only(
    info: RunInfo,
    target: Path | None,
    config: Config,
    csv_dir: Path | None,
    *,
    force: bool,
    progress: Progress | None,
    inputs: Sequence[Path | Input] = (),
) -> tuple[RunSummary, list[FrameChange], str, int | None]:
    """Re-run the filter from the stored perception grids (into ``target``, if given).

    The new estimate is compared with the run's as the frames go by: one read of the
    run (of its perception grids only, when :class:`_RunEstimate` recomputes the
    run's estimate), one write of the new one. With no ``target`` nothing is
    written but the CSV tables.
    """
    started = time.perf_counter()
    old = load_config(base=info.config, base_name=f"{info.path} metadata")
    baseline = _RunEstimate(info, old, config)
    summary = RunSummary(info.path, target if target is not None else Path(os.devnull))
    roles = run_roles_line(info.roles)  # the frames replayed are the run's, so its roles
    summary.grid_notes += [roles] if roles else []
    cells = timeline_cells(info.geometry, config, str(info.path))
    changes: list[FrameChange] = []
    with run_outputs(
        target, csv_dir, force=force, geometry=info.geometry, cells=cells, inputs=inputs
    ) as outputs:
        summary.output_notes.extend(outputs.notes)
        if target is not None:
            metadata = run_metadata(config, info.inputs)
            if info.roles:  # the frames, and so the roles, are the run's
                metadata["roles"] = json.dumps(info.roles)
            metadata["replayed_from"] = json.dumps(
                {"name": info.path.name, "sha256": file_digest(info.path)}
            )
            # output.every: auto resolves with the run's own rate (the same frames)
            every = grid_every(config.output.every, info.geometry, info.rate_hz)
            metadata[EVERY_METADATA_KEY] = every.record()
            summary.every = every
            summary.grid_notes.append(every.line)
            outputs.start_run(
                info.frame_id, config.output, metadata, run_static_map(info), every=every.every
            )
        run = FilterRun(info.geometry, config, outputs.sinks, cells)
        copies_perception = _copies_perception(info, config)
        first: int | None = None
        for frame in run_frames(info, skip=() if baseline.reads_grids else ("grid",)):
            if frame.perception is None:
                raise RecordingError(
                    f"{info.path}: frame at {frame.stamp_ns * 1e-9:.3f} s has no "
                    "/evlog/perception grid (the run was made with output.perception "
                    "false); replay it from the recording with --input"
                )
            stats = frame.stats
            conflict = float(stats.conflict_eq2) if stats is not None else 0.0
            counts = frame_counts(stats) if stats is not None else FrameCounts()
            # the scene and the perception, copied as the run holds them (the
            # perception's bytes when the layouts are this evlog's too)
            view = (
                SensorView(frame.sensor, frame.field_of_view)
                if frame.sensor is not None and frame.field_of_view is not None
                else None
            )
            cdr = frame.perception_cdr if copies_perception else None
            record = run.step(
                frame.stamp_ns, frame.perception, conflict, counts, view=view, perception_cdr=cdr
            )
            change = baseline.change(record.index, frame, record.planes, record.readings)
            if change is not None:
                changes.append(change)
            first = frame.stamp_ns if first is None else first
            summary.recording_seconds = (frame.stamp_ns - first) * 1e-9
            if progress is not None:
                progress(run.frames, frame.stamp_ns * 1e-9)
        # the readings the processed run found, carried over (replay reads no recording)
        readings = {key: json.dumps(value) for key, value in info.readings.items()}
        outputs.finish(readings)  # a full disk shows here, before any output is put in place
        if outputs.writer is not None:
            summary.written = outputs.writer.grids_written
            summary.window_cells = outputs.writer.window_cells
            summary.grid_cells = info.geometry.rows * info.geometry.cols
            summary.writer_busy = outputs.writer.busy_seconds
    summary.frames = run.frames
    summary.seconds = time.perf_counter() - started
    summary.output_bytes = target.stat().st_size if target is not None else 0
    return summary, changes, baseline.description, first


def _copies_perception(info: RunInfo, config: Config) -> bool:
    """Whether the run's perception messages are what the replay writes, byte for byte.

    The same layouts, and windows (``output.windows``) as the run's: a run written
    before windows holds whole grids.
    """
    output = info.config.get("output")
    windowed = output.get("windows", False) if isinstance(output, dict) else False
    return info.same_layouts and windowed == config.output.windows


def replay_inputs(
    run: Path,
    config_file: Path | None = None,
    recording: Path | None = None,
    info: RunInfo | None = None,
) -> tuple[Path | Input, ...]:
    """The files a replay reads or its run was made from: no output may replace them.

    The recording the run was made from is one, whether the replay reads it or not
    (a filter-only replay does not): at the paths the run's metadata gives, and
    beside the run by its name when it is that file (its SHA-256). ``info``: the
    run's, when read already.
    """
    info = read_run_info(run) if info is None else info
    made_from = f"the recording {run} was made from"
    sources: list[Path | Input] = [p for p in (run, config_file, recording) if p is not None]
    if config_file is not None:
        sources[1] = Input(config_file, "the config file")
    for recorded in info.inputs:
        stored = [Path(recorded[key]) for key in ("path", "absolute") if recorded.get(key)]
        sources += [Input(path, made_from) for path in stored if path.exists()]
        beside = info.path.parent / recorded["name"]
        elsewhere = beside.is_file() and not any(
            os.path.samefile(beside, p) for p in stored if p.exists()
        )
        if elsewhere and file_digest(beside) == recorded["sha256"]:
            sources.append(Input(beside, made_from))
    return tuple(sources)


def replay(
    run: Path,
    target: Path | None,
    *,
    config_file: Path | None = None,
    overrides: Iterable[str] = (),
    recording: Path | None = None,
    csv_dir: Path | None = None,
    force: bool = False,
    progress: Progress | None = None,
) -> ReplayResult:
    """Re-run ``run`` with altered parameters into ``target``; compare the two.

    ``target`` None: write no new run, only compare (and the CSV tables).
    ``progress``: called after each frame, as by :func:`~evlog.pipeline.
    process_recording`.
    """
    info = read_run_info(run)
    config = load_config(config_file, overrides, base=info.config, base_name=f"{run} metadata")
    changes = changed_keys(info.config, config.tree)
    sections = {key.split(".")[0] for key in changes}
    read = replay_inputs(run, config_file, recording, info)
    if recording is None and sections <= FILTER_ONLY_SECTIONS:
        summary, frames, compared_with, first = _filter_only(
            info, target, config, csv_dir, force=force, progress=progress, inputs=read
        )
        return ReplayResult(summary, "filter", changes, frames, compared_with, first)
    source, _ = find_run_input(info, recording, needed_for="sensor-model changes", option="--input")
    with contextlib.ExitStack() as scratch:
        if target is None:  # compared, then thrown away
            target = Path(scratch.enter_context(tempfile.TemporaryDirectory())) / run.name
        summary = process_recording(
            source, target, config, csv_dir=csv_dir, force=force, progress=progress, inputs=read
        )
        new = read_run_info(target)
        frames = list(compare_runs(info, new))
        first = _first_stamp(new)
        compared = _compared_runs(info, new)
    return ReplayResult(summary, "recording", changes, frames, compared, first)


def _first_stamp(info: RunInfo) -> int | None:
    """The stamp of the run's first frame (read from its small per-frame messages)."""
    frames = run_frames(info, skip=("perception", "grid", "timeline", "robot", "field_of_view"))
    try:
        return next((frame.stamp_ns for frame in frames), None)
    finally:
        frames.close()


def compare_runs(old: RunInfo, new: RunInfo) -> Iterator[FrameChange]:
    """How the new run differs, frame by frame, from the old one.

    Frames are matched by stamp and streamed; those with grids in both runs give the
    cells whose label changed and the largest mass difference. When either run stores
    uint16 masses, a difference up to their rounding's bound
    (:data:`~evlog.output.grid_layout.QUANTIZATION_TOLERANCE`) counts as none.
    """
    tolerance = max(old.grid.tolerance, new.grid.tolerance)
    if old.geometry.shape != new.geometry.shape:
        raise ConfigError(
            f"the runs' grids differ ({old.geometry.shape} and {new.geometry.shape}): "
            "no cell-by-cell comparison"
        )
    theirs = enumerate(run_frames(old))
    before: tuple[int, RunFrame] | None = next(theirs, None)
    for frame in run_frames(new):
        while before is not None and before[1].stamp_ns < frame.stamp_ns:
            before = next(theirs, None)
        if before is None:
            return
        index, old_frame = before
        if old_frame.stamp_ns != frame.stamp_ns:
            continue
        if old_frame.masses is None or frame.masses is None:
            continue
        assert old_frame.label is not None
        assert frame.label is not None
        yield _frame_change(
            index,
            frame.stamp_ns,
            (old_frame.masses, old_frame.label),
            (frame.masses, frame.label),
            tolerance,
        )


def _compared_runs(old: RunInfo, new: RunInfo) -> str:
    """What :func:`compare_runs` compares, for the user: the grids, and how exactly."""
    tolerance = max(old.grid.tolerance, new.grid.tolerance)
    return f"the run's grids ({_within(tolerance)})" if tolerance else "the run's grids"


COMPARISON_COLUMNS: Final = ("frame", "stamp_ns", "t", "labels_changed", "max_mass_difference")
"""The columns of ``comparison.csv``, in order."""


def write_comparison(
    path: Path, result: ReplayResult, *, force: bool, inputs: Sequence[Path | Input] = ()
) -> None:
    """``comparison.csv`` under ``path`` (atomically): one row per compared frame.

    Stamped like ``frames.csv`` (:mod:`evlog.output.csv_tables`): ``stamp_ns`` the
    frame's header stamp, ``t`` seconds since the new run's first frame. It may not
    replace one of ``inputs``.
    """
    first = result.first_stamp_ns
    with (
        atomic_output(path / "comparison.csv", force=force, inputs=inputs) as scratch,
        scratch.open("w", newline="") as stream,
    ):
        table = csv.writer(stream, lineterminator="\n")
        table.writerow(COMPARISON_COLUMNS)
        for change in result.frames:
            since = change.stamp_ns - (first if first is not None else change.stamp_ns)
            table.writerow(
                [
                    change.frame,
                    change.stamp_ns,
                    seconds_text(since),
                    change.labels_changed,
                    float64_text(change.max_mass_difference),
                ]
            )
