"""The ground truth a simulated recording holds (``evlog_msgs/msg/GroundTruth``), per frame.

Found by the digest the run names, then paired with the run's frames by stamp.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from evlog.cell_classes import decode_runs
from evlog.check.stamped import nearest
from evlog.errors import RecordingError
from evlog.measurements import GridGeometry
from evlog.recording import open_recording
from evlog.ros.digest import file_digest
from evlog.ros.message_types import RosMessage
from evlog.runs.run_reader import RunInfo, find_run_input

__all__ = [
    "GROUND_TRUTH_TYPE",
    "AgentTruth",
    "GroundTruth",
    "TruthFrame",
    "find_recording",
    "load_ground_truth",
]

GROUND_TRUTH_TYPE: Final = "evlog_msgs/msg/GroundTruth"
_DEFAULT_TOPIC: Final = "/evlog/ground_truth"


@dataclass(frozen=True, slots=True)
class AgentTruth:
    """One person or moving object at one frame (``GroundTruthAgent.msg``)."""

    name: str
    human: bool
    cell_class: int
    """The class its cells take: STATIC_HUMAN 1, MOBILE_HUMAN 2, ... (CellClass)."""
    x: float
    y: float
    radius: float
    in_view: bool
    """Its centre is in the depth sensor's view and range, and not hidden."""


@dataclass(frozen=True, slots=True)
class TruthFrame:
    """The ground truth at one instant, classes still run-length encoded."""

    stamp_ns: int
    shape: tuple[int, int]
    starts: NDArray[np.uint32]
    lengths: NDArray[np.uint32]
    values: NDArray[np.uint8]
    agents: tuple[AgentTruth, ...]

    def classes(self) -> NDArray[np.uint8]:
        """``(rows, cols)`` uint8 CellClass of every cell."""
        return decode_runs(self.shape, self.starts, self.lengths, self.values)


@dataclass(frozen=True, slots=True)
class GroundTruth:
    """A recording's ground truth: its grid and its frames in time order."""

    path: Path
    topic: str
    geometry: GridGeometry
    static_after: float
    motion_tolerance: float
    frames: Sequence[TruthFrame]

    def near(self, stamp_ns: int, tolerance_s: float) -> TruthFrame | None:
        """The frame nearest ``stamp_ns`` within ``tolerance_s``, or None."""
        return nearest(self.frames, stamp_ns, tolerance_s)

    def check_grid(self, geometry: GridGeometry) -> None:
        """Raise unless the ground truth lies on the run's grid ``geometry``."""
        g = self.geometry
        same = (
            g.shape == geometry.shape
            and math.isclose(g.resolution, geometry.resolution, rel_tol=1e-6)
            and math.isclose(g.origin_x, geometry.origin_x, abs_tol=1e-6)
            and math.isclose(g.origin_y, geometry.origin_y, abs_tol=1e-6)
        )
        if not same:
            raise RecordingError(
                f"{self.path}: the ground truth's grid ({g.rows} x {g.cols} cells of "
                f"{g.resolution:g} m from ({g.origin_x:g}, {g.origin_y:g})) is not the run's "
                f"({geometry.rows} x {geometry.cols} of {geometry.resolution:g} m from "
                f"({geometry.origin_x:g}, {geometry.origin_y:g})): metrics compare cells "
                "one to one; process the recording on its map's grid"
            )


def find_recording(info: RunInfo, given: Path | None, named: Path | None) -> tuple[Path, list[str]]:
    """The run's recording, its SHA-256 checked; and notes on the candidates skipped.

    ``given`` (``--recording``) must match; else ``named`` (the expectation file's
    ``recording``) and the file beside the run with the input's name are tried. An
    expectation file that names another recording than the run's is an error naming
    both (its expectations are about that recording), even where the run's own is found.
    """
    if given is None and named is not None and named.is_file() and len(info.inputs) == 1:
        expected = info.inputs[0]
        digest = file_digest(named)
        if digest != expected["sha256"]:
            raise RecordingError(
                f"{info.path} was made from another recording: {expected['name']!r} "
                f"(SHA-256 {expected['sha256'][:12]}...), not {named} (SHA-256 "
                f"{digest[:12]}...), which the expectation file names; check the run of "
                "that recording, or give the run's own with --recording"
            )
    return find_run_input(info, given, (named,), needed_for="metrics", option="--recording")


def _agents(message: RosMessage) -> tuple[AgentTruth, ...]:
    return tuple(
        AgentTruth(
            name=str(a.name),
            human=int(a.kind) == 0,
            cell_class=int(a.cell_class),
            x=float(a.x),
            y=float(a.y),
            radius=float(a.radius),
            in_view=bool(a.in_view),
        )
        for a in message.agents
    )


def load_ground_truth(path: Path) -> GroundTruth:
    """The ground truth of the recording at ``path``.

    Raises:
        RecordingError: the recording has no ground-truth topic (or several), or its
            messages disagree on the grid.

    """
    with open_recording(path) as recording:
        topics = recording.topics_of_type(GROUND_TRUTH_TYPE)
        if _DEFAULT_TOPIC in topics:
            topics = [_DEFAULT_TOPIC]
        if len(topics) != 1:
            raise RecordingError(
                f"{path}: metrics need one {GROUND_TRUTH_TYPE} topic (evlog simulate writes "
                f"{_DEFAULT_TOPIC}); the recording has {topics or 'none'}"
            )
        frames: list[TruthFrame] = []
        geometry: GridGeometry | None = None
        static_after = motion_tolerance = math.nan
        for record in recording.messages(topics):
            m = record.message
            here = GridGeometry(
                int(m.rows), int(m.cols), float(m.resolution), float(m.origin_x),
                float(m.origin_y),
            )  # fmt: skip
            if geometry is not None and here != geometry:
                raise RecordingError(f"{path}: {topics[0]}: the grid changes between messages")
            geometry = here
            static_after, motion_tolerance = float(m.static_after), float(m.motion_tolerance)
            frames.append(
                TruthFrame(
                    int(m.header.stamp.sec) * 10**9 + int(m.header.stamp.nanosec),
                    here.shape,
                    np.asarray(m.run_starts, np.uint32),
                    np.asarray(m.run_lengths, np.uint32),
                    np.asarray(m.run_classes, np.uint8),
                    _agents(m),
                )
            )
    if geometry is None:
        raise RecordingError(f"{path}: {topics[0]} holds no message")
    frames.sort(key=lambda f: f.stamp_ns)
    return GroundTruth(path, topics[0], geometry, static_after, motion_tolerance, frames)
