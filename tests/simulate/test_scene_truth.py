"""The recorded ground truth and measurements agree with the scenarios."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from evlog.cell_classes import CellClass, decode_runs
from evlog.simulate.samples import sample_dir
from tests.simulate.recordings import any_reader_messages

SAMPLE_DIR = sample_dir()


def _by_topic(name: str, topic: str) -> Iterator[Any]:
    for found, _type, _time, message in any_reader_messages(SAMPLE_DIR / name):
        if found == topic:
            yield message


def _classes(truth: Any) -> np.ndarray:
    return decode_runs(
        (truth.rows, truth.cols), truth.run_starts, truth.run_lengths, truth.run_classes
    )


@pytest.fixture(scope="module")
def paper_truth() -> list[Any]:
    return list(_by_topic("paper.mcap", "/evlog/ground_truth"))


def test_the_paper_persons_cell_is_a_human_at_every_frame(paper_truth: list[Any]) -> None:
    for frame, truth in enumerate(paper_truth):
        assert truth.frame == frame
        classes = _classes(truth)
        expected_cell = (36, 16 + min(frame, 12))  # one cell per second, then standing
        humans = np.argwhere(
            (classes == CellClass.MOBILE_HUMAN) | (classes == CellClass.STATIC_HUMAN)
        )
        assert [tuple(cell) for cell in humans] == [expected_cell]
        # Static once it has stood for static_after = 6 s: from t = 18 on.
        expected = CellClass.STATIC_HUMAN if frame >= 18 else CellClass.MOBILE_HUMAN
        assert classes[expected_cell] == expected
        (agent,) = truth.agents
        assert agent.name == "talker"
        assert agent.cell_class == expected
        assert agent.talking == (frame <= 13)
        assert agent.in_view == (frame >= 5)


def test_the_paper_wall_is_the_static_map(paper_truth: list[Any]) -> None:
    (grid,) = _by_topic("paper.mcap", "/map")
    occupied = np.asarray(grid.data).reshape(grid.info.height, grid.info.width) == 100
    assert np.argwhere(occupied)[:, 0].tolist() == [40] * 23  # row 40, x = -0.6 .. 3.8
    for truth in paper_truth:
        np.testing.assert_array_equal(_classes(truth) == CellClass.STATIC_OBJECT, occupied)


def test_the_paper_sensors_see_what_the_comments_say() -> None:
    scans = list(_by_topic("paper.mcap", "/scan"))
    detections = list(_by_topic("paper.mcap", "/humans"))
    sounds = list(_by_topic("paper.mcap", "/odas/ssl"))
    for frame in range(26):
        person_x = -1.8 + 0.2 * min(frame, 12)
        found = detections[frame].detections
        assert len(found) == (1 if frame >= 5 else 0)
        if found:
            # The laser looks north: its x is the world's y, its y the world's -x.
            position = found[0].results[0].pose.pose.position
            assert (-position.y, position.x) == pytest.approx((person_x, 2.2), abs=1e-9)
        loud = [source for source in sounds[frame].sources if source.e >= 0.1]
        assert len(loud) == (1 if frame <= 13 else 0)
        if loud:
            bearing = math.atan2(loud[0].y, loud[0].x)  # the array faces north too
            assert bearing == pytest.approx(math.atan2(-person_x, 2.2), abs=1e-9)
    scan = scans[9]  # the person straight ahead, in front of the wall
    centre = round(-scan.angle_min / scan.angle_increment)
    assert scan.ranges[centre] == pytest.approx(2.2 - 0.05, abs=1e-6)
    assert scan.ranges[centre + 20] == pytest.approx(
        2.95 / math.cos(20 * scan.angle_increment), abs=1e-5
    )


def test_the_corridor_sitter_is_static_and_the_walker_moves() -> None:
    for truth in _by_topic("corridor.mcap", "/evlog/ground_truth"):
        agents = {agent.name: agent for agent in truth.agents}
        assert agents["sitter"].cell_class == CellClass.STATIC_HUMAN
        t = truth.frame / 10
        # Stops at t = 21.6 and 44, static 2 s later; walks again from t = 25.6.
        walking = t < 23.6 - 1e-9 or 25.6 < t < 46.0 - 1e-9
        assert (agents["walker"].cell_class == CellClass.MOBILE_HUMAN) == walking, t
        classes = _classes(truth)
        cell = (math.floor(agents["walker"].y / 0.05), math.floor(agents["walker"].x / 0.05))
        assert classes[cell] == agents["walker"].cell_class


def test_the_occlusion_vacuum_is_an_object_that_moves_then_parks() -> None:
    seen = []
    for truth in _by_topic("occlusion.mcap", "/evlog/ground_truth"):
        agents = {agent.name: agent for agent in truth.agents}
        vacuum, watcher = agents["vacuum"], agents["watcher"]
        t = truth.frame / 5
        moving = 30.0 < t < 38.0 - 1e-9
        expected = CellClass.MOBILE_OBJECT if moving else CellClass.STATIC_OBJECT
        assert vacuum.kind == 1
        assert vacuum.cell_class == expected, t
        cell = (math.floor((vacuum.y + 5.0) / 0.1), math.floor((vacuum.x + 5.0) / 0.1))
        assert _classes(truth)[cell] == expected
        assert not agents["hidden"].in_view  # behind the wall all along
        seen.append(watcher.in_view)
    # The watcher is in view for t in about [6.7, 13.3] but hidden by the passer
    # for t in about [8.4, 9.4].
    assert seen[40]
    assert not seen[45]
    assert seen[60]
