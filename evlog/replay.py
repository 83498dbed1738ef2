"""``evlog replay``: a run again with altered parameters, and what changed.

The new configuration is the run's own (from its metadata) with the replay's
``--config`` and ``--set`` on top. When only filter, output or timeline keys
change, the filter re-runs from the run's ``/evlog/perception`` grids: no sensor
work, no need for the recording. When a sensor-model key changes (``video``,
``audio``, ``sync``, ``map``, ``inputs``, ``grid``), the original recording is read
again (found by its name beside the run, or given with ``--input``) after checking
its SHA-256 against the run's metadata. Either way the new run is then compared
with the old one, frame by frame: cells whose max-mass label changed, and the
largest mass difference.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Final

from evlog.config import Config, changed_keys, load_config
from evlog.errors import ConfigError, RecordingError
from evlog.output._pack import estimate_difference
from evlog.output.atomic import atomic_output
from evlog.output.messages import FRAME_COUNTS
from evlog.output.run_reader import (
    RunFrame,
    RunInfo,
    find_run_input,
    read_run_info,
    run_frames,
    run_static_map,
)
from evlog.output.run_writer import RunWriter
from evlog.pipeline import (
    FilterRun,
    RunSummary,
    csv_tables,
    file_digest,
    process_recording,
    run_metadata,
    timeline_cells,
)

__all__ = ["FILTER_ONLY_SECTIONS", "FrameChange", "ReplayResult", "compare_runs", "replay"]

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
    changes: dict[str, tuple[Any, Any]]
    frames: list[FrameChange] = field(default_factory=list)


def _filter_only(
    info: RunInfo, target: Path, config: Config, csv_dir: Path | None, force: bool
) -> tuple[RunSummary, list[FrameChange]]:
    """Re-run the filter from the stored perception grids.

    The new estimate is compared with the stored one as the frames go by: one read of
    the run, one write of the new one.
    """
    started = time.perf_counter()
    summary = RunSummary(info.path, target)
    cells = timeline_cells(info.geometry, config, str(info.path))
    metadata = run_metadata(config, info.inputs)
    metadata["replayed_from"] = json.dumps(
        {"name": info.path.name, "sha256": file_digest(info.path)}
    )
    with (
        atomic_output(target, force=force) as scratch,
        scratch.open("wb") as stream,
        csv_tables(csv_dir, force, bool(cells)) as (frames_table, timeline_table),
    ):
        writer = RunWriter(stream, info.geometry, info.frame_id, config.output, metadata, cells)
        run = FilterRun(info.geometry, config, writer, frames_table, timeline_table)
        first: int | None = None
        changes: list[FrameChange] = []
        static_map = run_static_map(info)
        for frame in run_frames(info):
            if frame.perception is None:
                raise RecordingError(
                    f"{info.path}: frame at {frame.stamp_ns * 1e-9:.3f} s has no "
                    "/evlog/perception grid (the run was made with output.perception "
                    "false); replay it from the recording with --input"
                )
            stats = frame.stats
            conflict = float(stats.conflict_eq2) if stats is not None else 0.0
            # runs from before a count existed do not hold it: 0
            counts = {n: int(getattr(stats, n, 0)) for n in FRAME_COUNTS} if stats else {}
            readings = run.step(frame.stamp_ns, frame.perception, conflict, counts)
            if frame.masses is not None and frame.label is not None:
                changed, largest = estimate_difference(
                    frame.masses.reshape(frame.masses.shape[0], -1),
                    run.filter.planes(copy=False).reshape(frame.masses.shape[0], -1),
                    frame.label.reshape(-1),
                    readings.label.reshape(-1),
                )
                changes.append(FrameChange(run.frames - 1, frame.stamp_ns, changed, largest))
            # the scene, copied as the run holds it: the map once, then pose and view
            if static_map is not None and run.frames == 1:
                writer.write_static_map(frame.stamp_ns, static_map)
            if frame.sensor is not None and frame.field_of_view is not None:
                writer.write_scene(frame.stamp_ns, frame.sensor, frame.field_of_view)
            first = frame.stamp_ns if first is None else first
            summary.recording_seconds = (frame.stamp_ns - first) * 1e-9
        writer.finish()
    summary.frames, summary.written = run.frames, run.written
    summary.seconds = time.perf_counter() - started
    summary.output_bytes = target.stat().st_size
    return summary, changes


def replay(
    run: Path,
    target: Path,
    *,
    config_file: Path | None = None,
    overrides: Iterable[str] = (),
    recording: Path | None = None,
    csv_dir: Path | None = None,
    force: bool = False,
) -> ReplayResult:
    """Re-run ``run`` with altered parameters into ``target``; compare the two."""
    info = read_run_info(run)
    config = load_config(config_file, overrides, base=info.config, base_name=f"{run} metadata")
    changes = changed_keys(info.config, config.tree)
    sections = {key.split(".")[0] for key in changes}
    if target.resolve() == run.resolve():
        raise ConfigError(f"-o {target}: the replay cannot overwrite the run it replays")
    if recording is None and sections <= FILTER_ONLY_SECTIONS:
        summary, frames = _filter_only(info, target, config, csv_dir, force)
        return ReplayResult(summary, "filter", changes, frames)
    source, _ = find_run_input(info, recording, needed_for="sensor-model changes", option="--input")
    summary = process_recording(source, target, config, csv_dir=csv_dir, force=force)
    frames = list(compare_runs(info, read_run_info(target)))
    return ReplayResult(summary, "recording", changes, frames)


def compare_runs(old: RunInfo, new: RunInfo) -> Iterator[FrameChange]:
    """How the new run differs, frame by frame, from the old one.

    Frames are matched by stamp and streamed; those with grids in both runs give the
    cells whose label changed and the largest mass difference.
    """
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
        changed, largest = estimate_difference(
            old_frame.masses.reshape(old_frame.masses.shape[0], -1),
            frame.masses.reshape(frame.masses.shape[0], -1),
            old_frame.label.reshape(-1),
            frame.label.reshape(-1),
        )
        yield FrameChange(index, frame.stamp_ns, changed, largest)


@contextlib.contextmanager
def comparison_table(path: Path | None, force: bool) -> Iterator[IO[str] | None]:
    """``comparison.csv`` under ``path`` (atomically), or None."""
    if path is None:
        yield None
        return
    with atomic_output(path / "comparison.csv", force=force) as scratch, scratch.open("w") as f:
        f.write("frame,stamp,labels_changed,max_mass_difference\n")
        yield f
