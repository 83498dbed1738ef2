"""One typed record per frame: the counts' names, and the sinks that take the record."""

from __future__ import annotations

import csv
import dataclasses
import io

import numpy as np
import pytest

from evlog.output.csv_tables import FramesTable, TimelineTable
from evlog.output.frame_record import FRAME_COUNTS, FrameCounts, FrameRecord
from evlog.output.run_messages import FRAME_STATS_TYPE, frame_counts, frame_stats_message
from evlog.ros import ros2_typestore
from tests.output.records import CELLS, GEOMETRY, records, round_trip


def test_the_counts_are_the_frame_stats_fields_in_order() -> None:
    """FrameStats.msg and FrameCounts name the same counts, in the same order."""
    fields = [name for name, _ in ros2_typestore().fielddefs[FRAME_STATS_TYPE][1]]
    conflicts = ["conflict_eq2", "conflict_eq13", "conflict_eq14", "mean_ignorance"]
    assert fields == ["header", "frame", *conflicts, *FRAME_COUNTS]


def test_a_misspelt_count_is_an_error_not_a_zero() -> None:
    with pytest.raises(TypeError, match="depth_beam"):
        FrameCounts(depth_beam=3)  # type: ignore[call-arg]
    with pytest.raises(dataclasses.FrozenInstanceError):
        FrameCounts().depth_beams = 3  # type: ignore[misc]


def test_counts_add_up_field_by_field() -> None:
    a, b = FrameCounts(*range(12)), FrameCounts(*range(100, 112))
    assert (a + b).values() == tuple(x + y for x, y in zip(range(12), range(100, 112), strict=True))
    assert FrameCounts() + a == a


def test_frame_stats_round_trip_through_cdr() -> None:
    for record in records(3):
        back = round_trip(frame_stats_message(record, "map"), FRAME_STATS_TYPE)
        assert frame_counts(back) == record.counts
        assert back.frame == record.index
        assert (back.conflict_eq2, back.conflict_eq13, back.conflict_eq14) == (
            record.conflict_eq2,
            record.conflict_eq13,
            record.conflict_eq14,
        )
        assert back.header.stamp.sec * 10**9 + back.header.stamp.nanosec == record.stamp_ns


def test_a_count_missing_from_an_older_run_reads_as_zero() -> None:
    class Older:  # a FrameStats from before sound_sources_dropped and later counts
        depth_beams = 7
        detections_placed = 2

    counts = frame_counts(Older())
    assert counts == FrameCounts(depth_beams=7, detections_placed=2)


def test_frames_csv_rows_hold_the_records_quantities() -> None:
    stream = io.StringIO()
    table = FramesTable(stream)
    kept: list[tuple[int, FrameCounts, float, np.ndarray]] = []
    for record in records(4):
        table.write(record)
        kept.append((record.index, record.counts, record.mean_ignorance, record.readings.label))
    rows = list(csv.DictReader(io.StringIO(stream.getvalue())))
    assert len(rows) == 4
    for row, (index, counts, ignorance, label) in zip(rows, kept, strict=True):
        assert int(row["frame"]) == index
        assert tuple(int(row[name]) for name in FRAME_COUNTS) == counts.values()
        assert float(row["mean_ignorance"]) == pytest.approx(ignorance, rel=1e-8)
        assert sum(int(v) for k, v in row.items() if k.startswith("cells:")) == label.size


def test_timeline_csv_rows_are_the_tracked_cells() -> None:
    """Each row is a tracked cell's masses at a frame, exactly (float32 round-trips)."""
    stream = io.StringIO()
    table = TimelineTable(stream, GEOMETRY, CELLS)
    expected: list[tuple[int, int, int, tuple[float, ...]]] = []
    for record in records(3):
        table.write(record)
        assert record.tracked is not None
        for (row, col), masses in zip(CELLS, record.tracked.masses, strict=True):
            expected.append((record.index, row, col, tuple(masses.tolist())))
    rows = list(csv.DictReader(io.StringIO(stream.getvalue())))
    mass_columns = [name for name in rows[0] if name.startswith("m:")]
    assert len(mass_columns) == 8
    got = [
        (
            int(r["frame"]),
            int(r["row"]),
            int(r["col"]),
            tuple(float(np.float32(r[name])) for name in mass_columns),
        )
        for r in rows
    ]
    assert got == expected
    assert any(any(m > 0 for m in masses[:-1]) for *_, masses in expected)
    x, y = GEOMETRY.centre_of(*CELLS[1])
    assert (float(rows[1]["x"]), float(rows[1]["y"])) == (x, y)


def test_a_frame_without_tracked_cells_writes_no_timeline_row() -> None:
    stream = io.StringIO()
    table = TimelineTable(stream, GEOMETRY, CELLS)
    record = next(records(1, cells=()))
    assert record.tracked is None
    table.write(record)
    assert stream.getvalue().count("\n") == 1  # the header alone


def test_records_are_frozen() -> None:
    record: FrameRecord = next(records(1))
    with pytest.raises(dataclasses.FrozenInstanceError):
        record.index = 3  # type: ignore[misc]
