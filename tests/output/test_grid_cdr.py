"""Grid messages serialized in place are byte for byte what rosbags' serializer gives."""

from __future__ import annotations

import io

import numpy as np
import pytest
from mcap.reader import make_reader

from evlog.evidence import CellReadings, PerceptionGrid
from evlog.measurements import GridGeometry
from evlog.output.frame_record import FrameCounts, FrameRecord
from evlog.output.grid_cdr import CdrLayout
from evlog.output.output_params import OutputParams
from evlog.output.run_messages import (
    GRID_CELL,
    GRID_FIELDS,
    GRID_TYPE,
    OCCUPANCY_TYPE,
    PERCEPTION_CELL,
    PERCEPTION_FIELDS,
    grid_message,
    occupancy_message,
)
from evlog.output.run_writer import TOPICS, RunWriter
from evlog.ros.typestore import ros2_typestore

GEOMETRIES = [
    GridGeometry(1, 1, 0.05, 0.0, 0.0),
    GridGeometry(3, 7, 0.1, -1.25, 2.5),
    GridGeometry(50, 50, 0.2, -5.0, -5.0),
    GridGeometry(41, 33, 0.05, 1e3, -7.125),
]
FRAME_IDS = ["", "m", "map", "odom", "base_laser_link"]  # every alignment of what follows
STAMPS = [0, 1, 999_999_999, 1_700_000_000_000_902_025, 2**31 * 10**9 - 1]


def _serialized(message: object, typename: str) -> bytes:
    return bytes(ros2_typestore().serialize_cdr(message, typename))


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_grid_and_perception_match_rosbags(geometry: GridGeometry, frame_id: str) -> None:
    rng = np.random.default_rng(geometry.rows * 31 + len(frame_id))
    n = geometry.rows * geometry.cols
    for cell, fields in ((GRID_CELL, GRID_FIELDS), (PERCEPTION_CELL, PERCEPTION_FIELDS)):
        template = grid_message(np.zeros(n, cell), fields, geometry, frame_id, 0)
        layout = CdrLayout(template, GRID_TYPE, n * cell.itemsize)
        for stamp in STAMPS:
            cells = np.frombuffer(rng.bytes(n * cell.itemsize), cell)
            message, data = layout.buffer(stamp)
            assert data.ctypes.data % 64 == 0
            data[:] = cells.view(np.uint8)
            expected = grid_message(cells, fields, geometry, frame_id, stamp)
            assert bytes(message) == _serialized(expected, GRID_TYPE)


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_occupancy_matches_rosbags(geometry: GridGeometry, frame_id: str) -> None:
    rng = np.random.default_rng(7)
    zeros = np.zeros(geometry.shape, np.int8)
    layout = CdrLayout(occupancy_message(zeros, geometry, frame_id, 0), OCCUPANCY_TYPE, zeros.size)
    for stamp in STAMPS:
        occupancy = rng.integers(-1, 101, geometry.shape).astype(np.int8)
        message, data = layout.buffer(stamp)
        data[:] = occupancy.reshape(-1).view(np.uint8)
        expected = occupancy_message(occupancy, geometry, frame_id, stamp)
        assert bytes(message) == _serialized(expected, OCCUPANCY_TYPE)


def test_a_template_that_does_not_end_in_its_cells_is_refused() -> None:
    geometry = GEOMETRIES[1]
    template = grid_message(np.zeros(21, GRID_CELL), GRID_FIELDS, geometry, "map", 0)
    with pytest.raises(ValueError, match="does not end in its"):
        CdrLayout(template, GRID_TYPE, 21 * GRID_CELL.itemsize - 1)
    stamped = grid_message(np.zeros(21, GRID_CELL), GRID_FIELDS, geometry, "map", 5)
    with pytest.raises(ValueError, match="does not end in its"):
        CdrLayout(stamped, GRID_TYPE, 21 * GRID_CELL.itemsize)


def test_the_run_writer_writes_what_rosbags_serializes() -> None:
    """Every grid the writer packs in place decodes and re-serializes to its own bytes:
    the estimate, the occupancy and the perception of each frame."""
    geometry = GEOMETRIES[1]
    rng = np.random.default_rng(3)
    stream = io.BytesIO()
    planes = rng.random((8, *geometry.shape)).astype(np.float32)
    readings = CellReadings(
        label=rng.integers(0, 32, geometry.shape).astype(np.uint8),
        decision=rng.integers(0, 4, geometry.shape).astype(np.uint8),
        occupancy=rng.integers(-1, 101, geometry.shape).astype(np.int8),
    )
    perception = rng.random((4, *geometry.shape)).astype(np.float32)
    with RunWriter(stream, geometry, "odom", OutputParams(), {"version": "test"}) as writer:
        for index, stamp in enumerate(STAMPS[:3]):
            writer.write(
                FrameRecord(
                    index=index,
                    stamp_ns=stamp,
                    perception=PerceptionGrid(perception / perception.sum(axis=0)),
                    planes=planes,
                    read=lambda: readings,
                    conflict_eq2=0.0,
                    conflict_eq13=0.0,
                    conflict_eq14=0.0,
                    mean_ignorance=0.5,
                    counts=FrameCounts(),
                )
            )
    store = ros2_typestore()
    seen = 0
    reader = make_reader(io.BytesIO(stream.getvalue()), validate_crcs=True)
    for schema, channel, message in reader.iter_messages():
        assert schema is not None
        if channel.topic not in (TOPICS["grid"], TOPICS["occupancy"], TOPICS["perception"]):
            continue
        decoded = store.deserialize_cdr(message.data, schema.name)
        assert _serialized(decoded, schema.name) == message.data
        seen += 1
    assert seen == 9


@pytest.mark.parametrize("geometry", GEOMETRIES)
@pytest.mark.parametrize("frame_id", FRAME_IDS)
def test_a_layout_made_from_the_message_without_cells_is_the_same(
    geometry: GridGeometry, frame_id: str
) -> None:
    """A window's layout is made from its message with no cells (no copy of the cells)."""
    n = geometry.rows * geometry.cols
    for cell, fields in ((GRID_CELL, GRID_FIELDS), (PERCEPTION_CELL, PERCEPTION_FIELDS)):
        full = grid_message(np.zeros(n, cell), fields, geometry, frame_id, 0)
        empty = grid_message(np.zeros(0, cell), fields, geometry, frame_id, 0)
        size = n * cell.itemsize
        assert CdrLayout.of_size(empty, GRID_TYPE, size).prefix == (
            CdrLayout(full, GRID_TYPE, size).prefix
        )
    zeros = np.zeros(geometry.shape, np.int8)
    full = occupancy_message(zeros, geometry, frame_id, 0)
    empty = occupancy_message(np.zeros((0, 0), np.int8), geometry, frame_id, 0)
    assert CdrLayout.of_size(empty, OCCUPANCY_TYPE, n).prefix == (
        CdrLayout(full, OCCUPANCY_TYPE, n).prefix
    )
