"""Checks against annotated people: each source, placed by TF, and bounds on the figures.

A small ROS 1 bag of a robot creeping along x past a wall, a person walking across
its view, and the person's position on every kind of people topic (and in CSVs),
in frames other than the run's, placed by the bag's TF.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Bag1Writer
from rosbags.typesys import get_types_from_msg

from evlog.check import CheckReport, check_run
from evlog.check.expectation_file import load_expectations
from evlog.check.people_truth import PeopleSource, load_people
from evlog.config import load_config
from evlog.errors import ConfigError, RecordingError
from evlog.pipeline import process_recording
from evlog.ros import ros1_typestore
from evlog.ros.typestore import typestore_with
from tests.recording.recordings import (
    SEC,
    build,
    people,
    position_measurements,
    scan,
    tf,
    transform,
)

PERSON_MSG = "geometry_msgs/Pose pose\nuint32 id\n"
"""leg_tracker's ``Person``: no header (its frame and stamp are the annotator's)."""
FRAMES = 40
PERIOD = SEC // 10
LASER_X = 0.2
"""The laser's place on the robot (base_link -> laser)."""
SPEED = 0.1
WALL_X = 4.5
BEAMS = np.linspace(-1.0, 1.0, 181)


def robot_x(i: int) -> float:
    return SPEED * i * PERIOD / SEC


def person(i: int) -> tuple[float, float]:
    """The person in odom: walking along +y at 1 m/s, 3 m ahead."""
    return 3.0, -1.5 + i * PERIOD / SEC


def in_laser(i: int, x: float, y: float) -> tuple[float, float]:
    return x - robot_x(i) - LASER_X, y


def ranges(i: int) -> list[float]:
    """Ray-cast the wall (x = 4.5, |y| <= 3) and the person (a 0.2 m disc)."""
    lx = robot_x(i) + LASER_X
    px, py = person(i)
    out = []
    for bearing in BEAMS:
        c, s = math.cos(bearing), math.sin(bearing)
        best = math.inf
        t = (WALL_X - lx) / c
        if abs(t * s) <= 3.0:
            best = t
        # |(lx, 0) + t (c, s) - (px, py)| = 0.2
        bx, by = lx - px, -py
        b = bx * c + by * s
        disc = b * b - (bx * bx + by * by - 0.04)
        if disc >= 0 and -b - math.sqrt(disc) > 0:
            best = min(best, -b - math.sqrt(disc))
        out.append(best if best <= 5.0 else math.inf)
    return out


def write_bag(path: Path) -> Path:
    """The bag: /tf, /tf_static, /scan and every people topic, with Person's own definition."""
    store = typestore_with(
        ros1_typestore(), get_types_from_msg(PERSON_MSG, "leg_tracker/msg/Person")
    )
    specs: list[tuple[str, str, int, dict[str, Any]]] = []
    start = 100 * SEC
    specs.append(
        ("/tf_static", "tf2_msgs/msg/TFMessage", start,
         tf(transform(start, "base_link", "laser", LASER_X, 0.0, 0.0)))
    )  # fmt: skip
    for i in range(-2, FRAMES + 2):
        ns = start + i * PERIOD
        specs.append(
            ("/tf", "tf2_msgs/msg/TFMessage", ns,
             tf(transform(ns, "odom", "base_link", robot_x(i), 0.0, 0.0)))
        )  # fmt: skip
    for i in range(FRAMES):
        ns = start + i * PERIOD
        increment = float(BEAMS[1] - BEAMS[0])
        specs.append(
            ("/scan", "sensor_msgs/msg/LaserScan", ns + 1000,
             scan(ns, "laser", ranges(i), float(BEAMS[0]), increment, 0.05, 5.0))
        )  # fmt: skip
        lx, ly = in_laser(i, *person(i))
        specs.append(
            ("/people", "people_msgs/msg/People", ns + 2000, people(ns, "laser", [(lx, ly)]))
        )
        specs.append(
            ("/measurements", "people_msgs/msg/PositionMeasurementArray", ns + 2000,
             position_measurements(ns, "laser", [(lx, ly)]))
        )  # fmt: skip
        # a Person carries no stamp: its log time is the scan's stamp
        specs.append(
            ("/ground_truth_people_tracks", "leg_tracker/msg/Person", ns,
             {"pose": {"position": {"x": lx, "y": ly, "z": 0.0}}, "id": 1})
        )  # fmt: skip
    specs.sort(key=lambda s: s[2])
    with Bag1Writer(path) as writer:
        connections: dict[str, Any] = {}
        for topic, typename, log_ns, fields in specs:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, typename, typestore=store)
            message = build(store, typename, fields)
            writer.write(connections[topic], log_ns, store.serialize_ros1(message, typename))
    return path


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The bag and its run (in odom) side by side."""
    folder = tmp_path_factory.mktemp("people")
    bag = write_bag(folder / "walk.bag")
    config = load_config(
        overrides=[
            "grid.resolution=0.1",
            "grid.origin=[-1, -4]",
            "grid.size=[7, 8]",
            'inputs.humans=""',
        ]
    )
    process_recording(bag, folder / "walk.run.mcap", config)
    return folder / "walk.run.mcap"


def expected() -> np.ndarray:
    return np.array([person(i) for i in range(FRAMES)])


def placed(run: Path, source: PeopleSource) -> np.ndarray:
    annotated = load_people(run.parent / "walk.bag", source, "odom", {})
    assert annotated.unplaced == {}
    return np.array([a.positions[0] for a in annotated.instants])


@pytest.mark.parametrize(
    "source",
    [
        PeopleSource(topic="/people"),
        PeopleSource(topic="/measurements"),
        PeopleSource(topic="/ground_truth_people_tracks"),
    ],
    ids=["People", "PositionMeasurementArray", "Person"],
)
def test_each_people_topic_is_placed_in_the_runs_frame_by_tf(
    run: Path, source: PeopleSource
) -> None:
    # the People topics name the laser frame; a Person names none and is taken to be
    # in the depth sensor's (the laser, 0.2 m ahead of base_link on a moving robot)
    np.testing.assert_allclose(placed(run, source), expected(), atol=1e-9)


def test_a_headerless_person_takes_the_frame_it_is_given(run: Path) -> None:
    # the same numbers said to be in base_link land 0.2 m behind the person
    got = placed(run, PeopleSource(topic="/ground_truth_people_tracks", frame="base_link"))
    np.testing.assert_allclose(got, expected() - [LASER_X, 0.0], atol=1e-9)


def test_a_csv_in_the_runs_frame_or_in_another_frame(run: Path, tmp_path: Path) -> None:
    start = 100.0
    odom = tmp_path / "odom.csv"
    odom.write_text(
        "t,x,y\n"
        + "".join(f"{start + i / 10:.9f},{x},{y}\n" for i, (x, y) in enumerate(expected()))
    )
    np.testing.assert_allclose(placed(run, PeopleSource(csv=odom)), expected(), atol=1e-6)
    laser = tmp_path / "laser.csv"
    laser.write_text(
        "".join(
            f"{start + i / 10:.9f},{in_laser(i, x, y)[0]},{y},laser\n"
            for i, (x, y) in enumerate(expected())
        )
    )
    np.testing.assert_allclose(placed(run, PeopleSource(csv=laser)), expected(), atol=1e-6)


def test_positions_tf_cannot_place_are_counted(run: Path, tmp_path: Path) -> None:
    late = tmp_path / "late.csv"
    late.write_text("100.5,1,0,laser\n900,1,0,laser\n")
    annotated = load_people(run.parent / "walk.bag", PeopleSource(csv=late), "odom", {})
    assert len(annotated.instants) == 1
    assert sum(annotated.unplaced.values()) == 1
    assert "laser -> odom" in next(iter(annotated.unplaced))


def test_a_recording_with_several_people_topics_needs_one_named(run: Path) -> None:
    with pytest.raises(RecordingError, match=r"people\.topic"):
        load_people(run.parent / "walk.bag", PeopleSource(), "odom", {})


def check(run: Path, tmp_path: Path, body: str) -> CheckReport:
    expect = tmp_path / "walk.expect.yaml"
    expect.write_text("people: {topic: /people}\nexpect:\n" + body)
    return check_run(run, expect, recording=run.parent / "walk.bag")


@pytest.fixture(scope="module")
def measured(run: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, float]:
    """The three figures, as the report's note gives them."""
    report = check(run, tmp_path_factory.mktemp("figures"), "  - {metric: people_mobile, min: 0}\n")
    notes = "\n".join(report.notes)
    return {name: float(value) for name, value in re.findall(r"(\w+_mobile) ([0-9.]+)", notes)}


def test_the_walking_person_is_mobile_the_control_is_not_the_wall_mostly_not(
    measured: dict[str, float],
) -> None:
    assert measured["people_mobile"] >= 0.9, measured
    # spec 1.1 makes some of the wall mobile as the robot moves (its cells' nearest
    # beams change from frame to frame), far less of it than of the person
    assert measured["static_mobile"] <= 0.5, measured
    assert measured["control_mobile"] <= 0.1, measured


def test_a_bound_fails_the_check_when_the_figure_breaks_it(
    run: Path, tmp_path: Path, measured: dict[str, float]
) -> None:
    bounds: list[tuple[str, str, bool]] = []
    for metric, value in measured.items():
        low, high = max(value - 0.001, 0.0), value + 0.001
        bounds += [(metric, f"min: {low}, max: {high}", True), (metric, f"min: {high}", False)]
        if value > 0.001:
            bounds.append((metric, f"max: {low}", False))
    body = "".join(f"  - {{metric: {metric}, {bound}}}\n" for metric, bound, _ in bounds)
    report = check(run, tmp_path, body)
    assert [o.passed for o in report.outcomes] == [ok for _, _, ok in bounds], report.outcomes
    assert not report.passed


@pytest.mark.parametrize(
    ("people_key", "message"),
    [
        ("{topic: /people, csv: a.csv}", "topic or csv, not both"),
        ("{radius: 0}", r"people\.radius must be a finite length > 0"),
        ("{colour: red}", "unknown key 'colour'"),
        ("[/people]", "people must be a mapping"),
    ],
)
def test_a_bad_people_key_is_refused_naming_it(
    tmp_path: Path, people_key: str, message: str
) -> None:
    expect = tmp_path / "bad.expect.yaml"
    expect.write_text(f"people: {people_key}\nexpect:\n  - {{metric: people_mobile, min: 0.5}}\n")
    with pytest.raises(ConfigError, match=message):
        load_expectations(expect)
