"""Frame records for the output tests: a real filter stepped on a small grid; messages
through CDR and back with rosbags."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from evlog.evidence import EvidentialFilter, PerceptionGrid
from evlog.measurements import GridGeometry, Pose2D
from evlog.output.frame_record import FrameCounts, FrameRecord, SensorView, TrackedCells
from evlog.ros.typestore import ros2_typestore

GEOMETRY = GridGeometry(rows=6, cols=5, resolution=0.5, origin_x=-1.0, origin_y=-1.5)
CELLS = ((1, 2), (4, 0))


def round_trip(message: Any, typename: str) -> Any:
    """``message`` serialized to CDR and read back by rosbags (its own classes: ``Any``)."""
    store = ros2_typestore()
    return store.deserialize_cdr(store.serialize_cdr(message, typename), typename)


def perception(rng: np.random.Generator) -> PerceptionGrid:
    """A perception grid with mass on H, {H,O}, F and Omega in random cells."""
    planes = np.zeros((4, *GEOMETRY.shape), np.float32)
    focal = rng.integers(0, 4, GEOMETRY.shape)
    mass = rng.uniform(0.2, 0.9, GEOMETRY.shape).astype(np.float32)
    for k in range(3):
        planes[k][focal == k] = mass[focal == k]
    planes[3] = 1.0 - planes[:3].sum(axis=0)
    return PerceptionGrid(planes)


def records(
    frames: int, cells: Sequence[tuple[int, int]] = CELLS, seed: int = 0
) -> Iterator[FrameRecord]:
    """``frames`` records of a filter run, each valid until the next is made."""
    rng = np.random.default_rng(seed)
    f = EvidentialFilter(GEOMETRY.shape, gamma=0.4, delta=0.5, delta_t=3, decay="per_frame")
    flat = np.array([r * GEOMETRY.cols + c for r, c in cells], np.intp)
    for index in range(frames):
        grid = perception(rng)
        report = f.step(grid)
        planes, readings = f.planes(copy=False), f.readings()
        tracked = (
            TrackedCells(
                planes.reshape(8, -1)[:, flat].T,
                readings.label.reshape(-1)[flat],
                readings.decision.reshape(-1)[flat],
                f.counter_at(flat),
            )
            if cells
            else None
        )
        corners = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, -0.5]])
        yield FrameRecord(
            index=index,
            stamp_ns=1_700_000_000_000_000_000 + index * 100_000_123,
            perception=grid,
            planes=planes,
            read=f.readings,
            conflict_eq2=0.125 * index,
            conflict_eq13=report.conflict_to_mobile,
            conflict_eq14=report.conflict_to_free,
            mean_ignorance=float(planes[-1].mean(dtype=np.float64)),
            counts=FrameCounts(*range(index, index + 12)),
            tracked=tracked,
            view=SensorView(Pose2D(0.1 * index, 0.0, 0.2), corners),
        )
