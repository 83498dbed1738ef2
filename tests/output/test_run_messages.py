"""The messages evlog writes: field tables that match the cell layouts, CDR round trips."""

from __future__ import annotations

import numpy as np
import pytest

from evlog.evidence import FILTER_SETS, PERCEPTION_SETS, omega_name, theta_name
from evlog.measurements import GridGeometry
from evlog.output.run_messages import (
    COMPACT_GRID_CELL,
    COMPACT_GRID_FIELDS,
    GRID_CELL,
    GRID_FIELDS,
    GRID_TYPE,
    OCCUPANCY_TYPE,
    PERCEPTION_CELL,
    PERCEPTION_FIELDS,
    TIMELINE_TYPE,
    grid_message,
    occupancy_message,
    timeline_message,
)
from tests.output.records import round_trip

GEOMETRY = GridGeometry(rows=3, cols=4, resolution=0.25, origin_x=-1.0, origin_y=2.5)
STAMP = 1_700_000_001_000_000_007
NUMPY_OF = {7: np.dtype("<f4"), 3: np.dtype("<u2"), 1: np.dtype("u1"), 2: np.dtype("i1")}
"""foxglove_msgs/PackedElementField types -> the numpy type of a cell's field."""


@pytest.mark.parametrize(
    ("fields", "cell", "names"),
    [
        (GRID_FIELDS, GRID_CELL, [f"m:{theta_name(s)}" for s in FILTER_SETS]),
        (COMPACT_GRID_FIELDS, COMPACT_GRID_CELL, [f"m:{theta_name(s)}" for s in FILTER_SETS]),
        (PERCEPTION_FIELDS, PERCEPTION_CELL, [f"m:{omega_name(s)}" for s in PERCEPTION_SETS]),
    ],
)
def test_each_field_is_where_the_cell_layout_puts_it(
    fields: tuple[tuple[str, int, int], ...], cell: np.dtype[np.void], names: list[str]
) -> None:
    """Readers that go by the message's field table read what the writer packed."""
    layout = cell.fields
    assert layout is not None
    mass = cell["masses"].base  # float32, or uint16 in the compact grid
    kind = next(k for k, v in NUMPY_OF.items() if v == mass)
    expected = [
        (name, layout["masses"][1] + mass.itemsize * i, kind) for i, name in enumerate(names)
    ]
    scene = [
        (name, layout[name][1], next(k for k, v in NUMPY_OF.items() if v == cell[name]))
        for name in ("occupancy", "decision", "label")
        if name in layout
    ]
    # the scene's fields first (a viewer colours a Grid by its first field), then the masses
    assert list(fields) == scene + expected


def test_a_grid_message_round_trips_with_its_geometry_and_cells() -> None:
    rng = np.random.default_rng(0)
    cells = np.zeros(GEOMETRY.rows * GEOMETRY.cols, GRID_CELL)
    cells["masses"] = rng.random(cells["masses"].shape)
    cells["label"] = rng.integers(0, 32, cells.size)
    cells["occupancy"] = rng.integers(-1, 101, cells.size)
    back = round_trip(grid_message(cells, GRID_FIELDS, GEOMETRY, "map", STAMP), GRID_TYPE)
    assert (back.timestamp.sec, back.timestamp.nanosec) == (1_700_000_001, 7)
    assert back.frame_id == "map"
    assert (back.pose.position.x, back.pose.position.y) == (-1.0, 2.5)
    assert (back.column_count, back.cell_size.x, back.cell_size.y) == (4, 0.25, 0.25)
    assert (back.cell_stride, back.row_stride) == (36, 36 * 4)
    assert [(f.name, f.offset, f.type) for f in back.fields] == list(GRID_FIELDS)
    assert bytes(back.data) == cells.tobytes()


def test_an_occupancy_message_is_row_major_from_the_origin() -> None:
    occupancy = np.arange(12, dtype=np.int8).reshape(3, 4) - 1
    back = round_trip(occupancy_message(occupancy, GEOMETRY, "odom", STAMP), OCCUPANCY_TYPE)
    assert (back.header.frame_id, back.info.width, back.info.height) == ("odom", 4, 3)
    assert back.info.resolution == 0.25
    assert (back.info.origin.position.x, back.info.origin.position.y) == (-1.0, 2.5)
    assert back.info.origin.orientation.w == 1.0
    np.testing.assert_array_equal(np.asarray(back.data).reshape(3, 4), occupancy)


def test_a_timeline_message_holds_each_cell_at_its_centre() -> None:
    cells = [(0, 0), (2, 3)]
    masses = (np.arange(16).reshape(2, 8) / 16).astype(np.float32)
    message = timeline_message(
        12, STAMP, "map", cells, GEOMETRY, masses, np.array([4, 31], np.uint8),
        np.array([0.5, 3.0]),
    )  # fmt: skip
    back = round_trip(message, TIMELINE_TYPE)
    assert (back.frame, back.header.frame_id) == (12, "map")
    assert list(back.sets) == [theta_name(s) for s in FILTER_SETS]
    for entry, (row, col), row_masses, label, counter in zip(
        back.cells, cells, masses, (4, 31), (0.5, 3.0), strict=True
    ):
        assert (entry.row, entry.col) == (row, col)
        assert (entry.x, entry.y) == GEOMETRY.centre_of(row, col)
        np.testing.assert_array_equal(entry.masses, row_masses)
        assert (entry.label, entry.staticity_counter) == (label, counter)
