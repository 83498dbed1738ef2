"""Simulated recordings with ground truth: ``evlog simulate``.

A scenario file (YAML, :func:`load_scenario`) describes a static map, a robot and
its sensors, people who walk and talk and moving objects; :func:`simulate` turns it
into a recording in the formats evlog reads (MCAP, ROS 2 bag, ROS 1 bag) with real
message types, realistic noise and timing, and a ground-truth topic
(``evlog_msgs/msg/GroundTruth``) with every cell's true class per frame. The same
scenario and seed always give the same bytes.
"""

from evlog.simulate.scenario import Scenario
from evlog.simulate.scenario_file import load_scenario, parse_scenario
from evlog.simulate.simulation import SimulationSummary, simulate
from evlog.simulate.writers import RecordingFormat

__all__ = [
    "RecordingFormat",
    "Scenario",
    "SimulationSummary",
    "load_scenario",
    "parse_scenario",
    "simulate",
]
