"""No-return readings: dropouts told from open space (``video.inf_is``).

The rule on hand-made beams, then fixed lasers in a room written as real ROS 1 bags
(another scan rate, another number of beams, the dropouts elsewhere, an open
doorway), processed with no options and checked against their own scans.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from evlog.config import load_config
from evlog.evidence.focal_sets import THETA_F
from evlog.measurements import GridGeometry, Pose2D
from evlog.pipeline import process_recording
from evlog.recording.depth import BeamReading
from evlog.recording.dropouts import DropoutRule, InfIs, dropout_report
from evlog.runs.run_reader import RunFrame, read_run_info, run_frames
from tests.recording.recordings import Spec, scan, write
from tests.test_real_logs import wall_cells, wall_labels

INF = math.inf
FloatArray = NDArray[np.float64]


def beams(ranges: list[float], *, turn: bool = False, stamp_ns: int = 0) -> BeamReading:
    """Beams 1 degree apart (a full turn when ``turn``), range limits 0.1..10 m."""
    n = len(ranges)
    step = math.tau / n if turn else math.radians(1.0)
    angles: FloatArray = (-math.pi if turn else 0.0) + step * np.arange(n, dtype=np.float64)
    return BeamReading(
        "laser", stamp_ns, angles, np.array(ranges, float), 0.1, 10.0,
        float(angles[0]), float(angles[-1]), optical=False,
    )  # fmt: skip


def test_a_short_gap_between_returns_lies_on_the_segment_between_them() -> None:
    """A flat wall 2 m ahead, x = 2: its dropouts are put back on it."""
    angles = np.radians(np.arange(-3.0, 4.0))
    wall = 2.0 / np.cos(angles)
    ranges = [*wall[:2], INF, INF, INF, *wall[5:]]
    rule = DropoutRule("auto", fixed=True)
    out = rule.apply("/scan", replace(beams(ranges), angles=angles))
    assert out.ranges == pytest.approx(wall, abs=1e-9)
    counts = rule.counts["/scan"]
    assert (counts.no_return, counts.dropouts, counts.by_neighbours) == (3, 3, 3)


def test_a_moving_sensors_no_return_readings_are_open_space() -> None:
    """From a moving sensor a dropout clears a wall once: REP 117's reading stands."""
    rule = DropoutRule("auto", fixed=False)
    ranges = [2.0, 2.0, INF, 2.0, 2.0]
    assert rule.apply("/scan", beams(ranges)).ranges.tolist() == ranges
    assert rule.counts["/scan"].dropouts == 0
    line = dropout_report("/scan", 5, rule.counts["/scan"], "auto")
    assert line is not None
    assert "the sensor moves" in line
    assert "free up to range_max" in line


def test_a_gap_wider_than_the_window_is_open_space() -> None:
    """An open doorway: six degrees of no return between two door posts."""
    rule = DropoutRule("auto", fixed=True)
    ranges = [2.0, *[INF] * 6, 2.0]
    assert rule.apply("/scan", beams(ranges)).ranges.tolist() == ranges
    assert rule.counts["/scan"].dropouts == 0


def test_a_gap_beside_a_return_near_range_max_is_open_space() -> None:
    """The surface may lie just beyond range_max there: out of range, not a dropout."""
    rule = DropoutRule("auto", fixed=True)
    ranges = [9.5, INF, 9.6]
    assert rule.apply("/scan", beams(ranges)).ranges.tolist() == ranges


def test_a_gap_at_the_scans_edge_is_open_space() -> None:
    rule = DropoutRule("auto", fixed=True)
    ranges = [INF, 2.0, 2.0, INF]
    assert rule.apply("/scan", beams(ranges)).ranges.tolist() == ranges


def test_a_full_turn_wraps_round_its_first_beam() -> None:
    rule = DropoutRule("auto", fixed=True)
    ranges = [INF, *[2.0] * 358, INF]
    out = rule.apply("/scan", beams(ranges, turn=True))
    assert [out.ranges[0], out.ranges[-1]] == pytest.approx([2.0, 2.0], rel=1e-3)  # chords


@pytest.mark.parametrize("count", [360, 720, 1440])
def test_the_window_is_in_degrees_whatever_the_number_of_beams(count: int) -> None:
    per_degree = count // 360
    ranges = [2.0] * count
    ranges[100 : 100 + 4 * per_degree] = [INF] * (4 * per_degree)  # 4 degrees: a dropout
    ranges[200 : 200 + 8 * per_degree] = [INF] * (8 * per_degree)  # 8 degrees: open
    out = DropoutRule("auto", fixed=True).apply("/scan", beams(ranges, turn=True)).ranges
    assert out[100 : 100 + 4 * per_degree] == pytest.approx(2.0, rel=1e-2)  # a chord
    assert np.isposinf(out[200 : 200 + 8 * per_degree]).all()


def test_a_fixed_sensors_usual_return_makes_its_no_return_unknown() -> None:
    """A wide run of dropouts at bearings that returned before: NaN (unknown)."""
    rule = DropoutRule("auto", fixed=True)
    wall = [2.0] * 20
    for k in range(10):
        rule.apply("/scan", beams(wall, stamp_ns=k * 100_000_000))
    dropped = [2.0, *[INF] * 10, *[2.0] * 9]
    out = rule.apply("/scan", beams(dropped, stamp_ns=1_000_000_000)).ranges
    assert np.isnan(out[1:11]).all()
    assert rule.counts["/scan"].by_history == 10


def test_a_bearing_a_person_crossed_once_stays_open_space() -> None:
    """From a fixed sensor, a return now and then (people walking by) is not a wall."""
    rule = DropoutRule("auto", fixed=True)
    for k in range(40):
        ranges = [2.0, *[INF] * 10, 2.0]
        if k % 10 == 0:
            ranges[3:8] = [1.5] * 5  # someone crosses the opening
        out = rule.apply("/scan", beams(ranges, stamp_ns=k * 100_000_000)).ranges
    assert np.isposinf(out[1:11]).all()  # the last scan: nobody there, open space


@pytest.mark.parametrize(("inf_is", "expected"), [("no_return", INF), ("invalid", math.nan)])
def test_the_setting_names_one_reading_for_every_no_return(inf_is: InfIs, expected: float) -> None:
    rule = DropoutRule(inf_is, fixed=True)
    out = rule.apply("/scan", beams([2.0, INF, 2.0])).ranges
    assert out[1] == expected or (math.isnan(expected) and math.isnan(out[1]))


# -- a fixed laser in a room, as a ROS 1 bag ------------------------------------------

ROOM = 3.025
"""Half the side of the square room around the laser, metres: its walls run through
the middle of a row of cells (one on a cell edge would put half its returns in each
of two cells, making both conflict whatever the rule)."""
DOOR = (math.radians(80.5), math.radians(99.5))
"""Bearings of an open doorway in the +y wall: no return through it."""


def room_ranges(angles: FloatArray) -> FloatArray:
    """Ranges to the walls of the square room, ``+inf`` through the doorway."""
    c, s = np.abs(np.cos(angles)), np.abs(np.sin(angles))
    with np.errstate(divide="ignore"):
        ranges: FloatArray = np.minimum(ROOM / c, ROOM / s)
    ranges[(angles >= DOOR[0]) & (angles <= DOOR[1])] = INF
    return ranges


@dataclass(frozen=True)
class Variant:
    name: str
    beams: int
    rate_hz: float
    dropout_share: float
    """Share of the wall beams that drop out in a scan (RPLidar: about a third)."""
    wide_runs: int
    """Runs of ten degrees of dropouts per scan, placed anywhere on the walls."""


VARIANTS = [
    Variant("rplidar-like", 360, 10.0, 0.3, 1),
    Variant("fast-dense", 720, 20.0, 0.2, 2),
    Variant("slow", 360, 5.0, 0.35, 1),
]


def room_scans(variant: Variant, seed: int = 7) -> list[BeamReading]:
    """The laser's scans: the room's ranges with 5 mm of noise, then the dropouts."""
    noise, drops = np.random.default_rng(seed), np.random.default_rng(seed + 1)
    increment = math.tau / variant.beams
    angles: FloatArray = -math.pi + increment * np.arange(variant.beams, dtype=np.float64)
    true = room_ranges(angles)
    scans = []
    for k in range(int(12 * variant.rate_hz)):
        ns = 1_000_000_000 + round(k * 1e9 / variant.rate_hz)
        ranges = true + noise.normal(0.0, 0.005, true.size)
        ranges[drops.random(true.size) < variant.dropout_share] = INF
        for _ in range(variant.wide_runs):
            start = int(drops.integers(0, variant.beams))
            ranges[(start + np.arange(round(10 / 360 * variant.beams))) % variant.beams] = INF
        ranges[np.isinf(true)] = INF
        low, high = float(angles[0]), float(angles[-1])
        scans.append(BeamReading("laser", ns, angles, ranges, 0.15, 12.0, low, high, optical=False))
    return scans


def room_bag(folder: Path, variant: Variant) -> Path:
    specs = []
    for beams in room_scans(variant):
        increment = float(beams.angles[1] - beams.angles[0])
        fields = scan(
            beams.stamp_ns, "laser", beams.ranges.tolist(), beams.angle_min, increment,
            beams.range_min, beams.range_max,
        )  # fmt: skip
        specs.append(Spec("/scan", "sensor_msgs/msg/LaserScan", beams.stamp_ns, fields))
    return write(folder, "ros1", specs, name=variant.name)


@dataclass(frozen=True)
class RoomRun:
    variant: Variant
    last: RunFrame
    geometry: GridGeometry
    notes: list[str]
    readings: dict[str, Any]


def process(variant: Variant, folder: Path, *settings: str) -> RoomRun:
    path = room_bag(folder, variant)
    target = path.with_suffix(".run.mcap")
    # the grid spans the doorway's outside too: the margin evlog chooses is the
    # reach of the room's returns
    grid = ["grid.origin=[-7, -7]", "grid.size=[14, 14]"]
    summary = process_recording(path, target, load_config(overrides=[*grid, *settings]))
    info = read_run_info(target)
    last = None
    for frame in run_frames(info, skip=("perception", "timeline", "frame_stats")):
        if frame.label is not None:
            last = frame
    assert last is not None
    return RoomRun(variant, last, info.geometry, summary.notes, info.readings)


@pytest.fixture(scope="module", params=VARIANTS, ids=lambda v: v.name)
def room(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> RoomRun:
    variant: Variant = request.param
    return process(variant, tmp_path_factory.mktemp(variant.name))


def cells_at(run: RoomRun, x: np.ndarray[Any, Any], y: np.ndarray[Any, Any]) -> Any:
    g, frame = run.geometry, run.last
    rows = np.floor((y - g.origin_y) / g.resolution).astype(np.intp)
    cols = np.floor((x - g.origin_x) / g.resolution).astype(np.intp)
    assert frame.label is not None
    return frame.label[rows, cols]


def walls_of(run: RoomRun) -> tuple[float, int]:
    """Mobile share and free count of the wall cells.

    A wall cell holds a return's end point in 80 % of the scans the laser would have
    made had it never dropped out (the same scans, noise and all, without dropouts).
    """
    clean = replace(run.variant, dropout_share=0.0, wide_runs=0)
    walls = wall_cells(room_scans(clean), Pose2D(0.0, 0.0, 0.0), run.geometry)
    assert walls.sum() >= 200  # most of the 4 x 120 cells along the walls
    return wall_labels(run.last, walls)


def test_the_walls_stay_static_and_no_ray_crosses_them(room: RoomRun) -> None:
    mobile, free = walls_of(room)
    assert mobile <= 0.3
    assert free == 0


def test_the_open_doorway_stays_free(room: RoomRun) -> None:
    """Beyond the door's gap no wall returns: open space, free up to range_max."""
    beyond = np.linspace(ROOM + 0.3, ROOM + 3.0, 20)
    labels = cells_at(room, np.zeros_like(beyond), beyond)
    assert (labels == THETA_F).all()


def test_the_room_is_free_inside(room: RoomRun) -> None:
    inside = np.linspace(-ROOM + 0.3, ROOM - 0.3, 30)
    labels = cells_at(room, inside, inside * 0.5)
    assert (labels == THETA_F).mean() >= 0.9


def test_the_report_and_the_metadata_give_the_share(room: RoomRun) -> None:
    line = next(n for n in room.notes if "+inf or beyond range_max" in n)
    assert "video.inf_is: auto took" in line
    depth = room.readings["depth"]["/scan"]
    assert depth["inf_is"] == "auto"
    assert 0 < depth["dropouts"] < depth["no_return"]


def test_taking_every_no_return_as_open_space_crosses_the_walls(tmp_path: Path) -> None:
    """What evlog did before the rule: the dropouts clear the walls behind them."""
    run = process(VARIANTS[0], tmp_path, "video.inf_is=no_return")
    mobile, free = walls_of(run)
    assert mobile > 0.3 or free > 0


def test_a_gap_at_a_depth_edge_is_unknown() -> None:
    """A post 1 m away before a wall 4 m away: the dropout lies on neither."""
    rule = DropoutRule("auto", fixed=True)
    out = rule.apply("/scan", beams([1.0, 1.0, INF, 4.0, 4.0])).ranges
    assert np.isnan(out[2])
    assert rule.counts["/scan"].dropouts == 1
