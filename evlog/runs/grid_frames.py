"""The frames of a run that have a grid, chosen by a frame range and read in order."""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.errors import ConfigError
from evlog.output.run_writer import TOPICS
from evlog.runs.frame_index import frame_stamps
from evlog.runs.run_reader import RunFrame, RunInfo, run_frames
from evlog.runs.selection import FrameRange

__all__ = [
    "GridFrame",
    "chosen_frames",
    "no_frame_error",
    "run_frame_count",
    "run_name",
    "tracked_cells",
]


@dataclass(frozen=True, slots=True)
class GridFrame:
    """A run frame that has a grid: its index, its time since the run's first frame."""

    index: int
    time_s: float
    stamp_ns: int
    masses: NDArray[np.float32]
    """``(8, rows, cols)`` planes in FILTER_SETS order."""
    label: NDArray[np.uint8]
    """``(rows, cols)`` bitmasks of the max-mass sets."""
    decision: NDArray[np.uint8]
    occupancy: NDArray[np.int8]
    source: RunFrame
    """Everything else the run holds at this frame (timeline, scene, stats)."""

    def layers(self) -> tuple[NDArray[np.uint8], NDArray[np.uint8], NDArray[np.int8]]:
        """``label``, ``decision``, ``occupancy``, in :mod:`~evlog.output.grid_fields` order."""
        return self.label, self.decision, self.occupancy


def run_name(info: RunInfo) -> str:
    """``out/paper.run.mcap`` -> ``'paper'``: the name pictures are titled with."""
    return info.path.name.removesuffix(".mcap").removesuffix(".run")


_FRAME_LAYERS: Final = ("perception", "grid", "timeline", "frame_stats", "robot", "field_of_view")
"""The layers a frame of a run consists of (:func:`~evlog.runs.run_reader.run_frames`)."""


def chosen_frames(
    info: RunInfo, frames: FrameRange, skip: Collection[str] = ("perception",)
) -> Iterator[GridFrame]:
    """The run's frames in ``frames`` that have a grid, streamed in order.

    ``skip``: layers of the run not to read (see :func:`~evlog.runs.run_reader.
    run_frames`). A selection short of every frame seeks: the frames' stamps come
    from the file's message indexes (:func:`~evlog.runs.frame_index.frame_stamps`)
    and only the chunks of the chosen frames are read. Raises
    :class:`~evlog.errors.ConfigError` at the end when no frame was chosen.
    """
    topics = [TOPICS[layer] for layer in _FRAME_LAYERS if layer not in skip]
    stamps = None if frames.everything else frame_stamps(info.path, topics)
    given = 0
    if stamps is None:  # every frame, or a run without an index: read it through
        first: int | None = None
        seen = 0
        for index, frame in enumerate(run_frames(info, skip)):
            first = frame.stamp_ns if first is None else first
            seen += 1
            if index in frames and frame.masses is not None:
                given += 1
                yield _grid_frame(index, first, frame)
            if given and frames.stop is not None and index + 1 >= frames.stop:
                break  # nothing chosen beyond
        if not given:
            raise no_frame_error(info, frames, seen)
        return
    for block in _blocks(frames.indices(len(stamps))):
        start, end = stamps[block[0]], stamps[block[-1]]
        # frames sharing the block's first stamp before it (duplicated frames) come first
        before = sum(1 for i in range(block[0]) if stamps[i] == start)
        read = run_frames(info, skip, start, end + 1)
        for index, frame in zip(range(block[0] - before, block[-1] + 1), read, strict=False):
            if index >= block[0] and frame.masses is not None:
                given += 1
                yield _grid_frame(index, stamps[0], frame)
    if not given:
        raise no_frame_error(info, frames, len(stamps))


def _blocks(indices: list[int]) -> list[list[int]]:
    """``[0, 1, 2, 5, 9, 10]`` -> ``[[0, 1, 2], [5], [9, 10]]``: one read each."""
    blocks: list[list[int]] = []
    for index in indices:
        if blocks and blocks[-1][-1] == index - 1:
            blocks[-1].append(index)
        else:
            blocks.append([index])
    return blocks


def _grid_frame(index: int, first_ns: int, frame: RunFrame) -> GridFrame:
    assert frame.masses is not None
    assert frame.label is not None
    assert frame.decision is not None
    assert frame.occupancy is not None
    return GridFrame(
        index, (frame.stamp_ns - first_ns) * 1e-9, frame.stamp_ns, frame.masses, frame.label,
        frame.decision, frame.occupancy, frame,
    )  # fmt: skip


def run_frame_count(info: RunInfo) -> int:
    """How many frames the run holds: one statistics message each, whatever ``output.every``."""
    return max(info.frames, info.grids, info.messages.get(TOPICS["frame_stats"], 0))


def no_frame_error(info: RunInfo, frames: FrameRange, seen: int) -> ConfigError:
    """The error for a range ``frames`` holding no frame with a grid, of ``seen``."""
    last = " and at the last" if info.every is not None else ""
    return ConfigError(
        f"--frames {frames} selects no frame with a grid: {info.path} has frames "
        f"0..{seen - 1}, with grids written every {info.grid_every} frame(s){last}"
    )


def tracked_cells(info: RunInfo) -> list[tuple[int, int]]:
    """The cells the run tracked in its timeline (``timeline.cells`` and ``.points``)."""
    timeline = info.config.get("timeline", {})
    cells = [(int(r), int(c)) for r, c in timeline.get("cells", [])]
    for x, y in timeline.get("points", []):
        cell = info.geometry.cell_of(float(x), float(y))
        if cell is not None:
            cells.append(cell)
    return list(dict.fromkeys(cells))
