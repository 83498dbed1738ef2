"""Simulated recordings with ground truth (``evlog simulate``): one scenario, one set of bytes.

The scenario file: sample_data/README.md; the command: docs/commands.md#evlog-simulate.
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
