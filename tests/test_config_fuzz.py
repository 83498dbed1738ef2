"""Fuzzing the configuration: damaged config files and random ``--set`` values.

Config files made from the printed defaults and a small hand-written file, changed
at random places or damaged as text or replaced by bytes
(:mod:`tests.yaml_strategies`), and ``--set KEY=VALUE`` with any key and any YAML
value. Either the configuration loads, or the error is evlog's own, on one line,
saying where the value came from. Both outcomes must occur.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from evlog.config import KEYS, Config, defaults, load_config, to_yaml
from evlog.errors import EvlogError
from tests.fuzzing import budget
from tests.trees import at
from tests.yaml_strategies import RAW_YAML, fuzz_loader, yaml_values

pytestmark = pytest.mark.fuzz

SMALL = """\
inputs:
  depth: /front/scan
  detection_classes: [person]
grid: {resolution: 0.1, size: [5, 5], origin: [-2.5, -2.5]}
filter:
  gamma: 0.2
  decay: per_second
timeline:
  cells: [[1, 2], [3, 4]]
  points: [[0.5, -1.0]]
"""
BASES = [(defaults(), to_yaml(defaults())), (yaml.safe_load(SMALL), SMALL)]


def test_config_files_load_or_raise_evlogs_errors(tmp_path: Path) -> None:
    path = tmp_path / "evlog.yaml"

    def loaded(config: Config) -> None:
        assert load_config(overrides=[]).tree.keys() == config.tree.keys()

    fuzz_loader(path, BASES, load_config, loaded, examples=50, prefix=f"{path}")


def _flow(value: object) -> str:
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def test_set_values_load_or_raise_evlogs_errors() -> None:
    outcomes: Counter[str] = Counter()
    values = st.one_of(
        st.builds(_flow, yaml_values()),
        st.sampled_from(RAW_YAML),
        st.text(max_size=10),
        st.sampled_from(["0", "1", "0.5", "true", "null", "[]", "[1, 2]", "[[1, 2]]", "zstd"]),
    )

    @budget(100)
    @given(key=st.sampled_from([key.name for key in KEYS]), value=values)
    def load(key: str, value: str) -> None:
        assignment = f"{key}={value}"
        try:
            config = load_config(overrides=[assignment])
        except EvlogError as err:
            message = str(err)
            assert message.startswith(f"--set {assignment}: "), message
            assert "\n" not in message.replace(assignment, ""), message
            outcomes["refused"] += 1
        else:
            # inputs.cloud.min_height: a group in a section
            assert at(config.tree, *key.split(".")) == yaml.safe_load(value)
            outcomes["loaded"] += 1

    load()
    assert outcomes["loaded"] > 0, outcomes
    assert outcomes["refused"] > 0, outcomes
