"""The ground truth's "in view" is the depth model's rule (spec 1.1), not a copy of it.

Each beam covers half an increment on either side, so a person a little past the
last beam (``fov/2``) but within half an increment of it is in view, as the depth
grid puts its cell in view; farther out it is not. The simulator asks the sensors'
own function (:func:`evlog.sensors.inverse_sensor_model.sees`) of the scan it
publishes.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from evlog.measurements import DepthScan
from evlog.sensors.inverse_sensor_model import sees
from evlog.simulate.scenario_file import parse_scenario
from evlog.simulate.sensing import SensorSimulator
from evlog.simulate.world import mount_pose

FOV_DEG = 45.0
BEAMS = 10  # 5 degrees apart: the view reaches 2.5 degrees past each end beam
# bearings left of the robot's heading (north), degrees, and whether each is in view
PEOPLE = {22.5 + 2.4: True, -(22.5 + 2.4): True, 22.5 + 2.6: False, -(22.5 + 2.6): False}


def _scenario(depth: dict[str, Any]) -> dict[str, Any]:
    humans = []
    for index, bearing in enumerate(PEOPLE):
        heading = math.radians(90.0 + bearing)  # the robot faces north
        x, y = 3.0 * math.cos(heading), 3.0 * math.sin(heading)
        humans.append(
            {
                "name": f"p{index}",
                "radius": 0.05,
                "height": 1.75,
                "path": [{"t": 0.0, "x": x, "y": y}, {"t": 10.0, "x": x, "y": y}],
            }
        )
    return {
        "time": {"rate": 1.0, "frames": 2, "start": 1700000000.0},
        "map": {"rows": 40, "cols": 40, "resolution": 0.2, "origin": [-4.0, -4.0]},
        "robot": {"poses": [{"t": 0.0, "x": 0.0, "y": 0.0, "yaw_deg": 90.0}]},
        "humans": humans,
        "sensors": {"depth": depth},
    }


LASER = {
    "type": "laser_scan",
    "topic": "/scan",
    "frame": "laser",
    "mount": {"x": 0.0, "y": 0.0, "z": 0.3},
    "fov_deg": FOV_DEG,
    "beams": BEAMS,
    "range_min": 0.05,
    "range_max": 8.0,
}


def test_people_half_an_increment_past_the_end_beams_are_in_view() -> None:
    simulator = SensorSimulator(parse_scenario(_scenario(LASER)))
    readings = simulator.frame(0)
    assert readings.in_view == tuple(PEOPLE.values())


@pytest.mark.parametrize("distance", [7.9, 8.1])
def test_the_range_limit_is_the_models(distance: float) -> None:
    people = _scenario(LASER)
    for person in people["humans"]:
        for point in person["path"]:
            scale = distance / 3.0
            point["x"], point["y"] = point["x"] * scale, point["y"] * scale
    people["map"] = {"rows": 100, "cols": 100, "resolution": 0.2, "origin": [-10.0, -10.0]}
    readings = SensorSimulator(parse_scenario(people)).frame(0)
    assert readings.in_view == tuple(seen and distance <= 8.0 for seen in PEOPLE.values())


def test_the_ground_truth_asks_the_sensor_models_rule() -> None:
    # the same answer as sees() on the LaserScan the simulator publishes
    scenario = parse_scenario(_scenario(LASER))
    simulator = SensorSimulator(scenario)
    readings = simulator.frame(1)
    sensor = mount_pose(readings.body, scenario.depth.mount)
    half = math.radians(FOV_DEG) / 2
    increment = 2 * half / (BEAMS - 1)
    angles = -half + increment * np.arange(BEAMS, dtype=np.float64)
    scan = DepthScan(sensor, angles, readings.ranges, 0.05, 8.0, -half, half)
    xs = np.array([agent.x for agent in readings.agents])
    ys = np.array([agent.y for agent in readings.agents])
    assert tuple(sees(scan, 8.0, xs, ys).tolist()) == readings.in_view
    # the detector keeps its own field of view (|bearing| <= fov / 2): it sees nobody
    assert readings.detections == ()
