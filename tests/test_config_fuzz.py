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

from evlog import yaml_file
from evlog.config import KEYS, Config, defaults, load_config, to_yaml
from evlog.errors import ConfigError, EvlogError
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


def test_lists_over_their_limit_are_refused_exactly_as_they_are_read(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The early count (for long config files) refuses a list just when it is too long,
    whatever the values around it and the style it is written in."""
    monkeypatch.setattr(yaml_file, "_LONG_TEXT", 0)  # count every text, however short
    most = 4
    outcomes: Counter[str] = Counter()

    @budget(100)
    @given(
        cells=st.lists(yaml_values(), max_size=2 * most),
        around=st.dictionaries(st.text(max_size=6), yaml_values(), max_size=3),
        flow=st.booleans(),
    )
    def count(cells: list[object], around: dict[str, object], flow: bool) -> None:
        timeline = {**{k: v for k, v in around.items() if k != "cells"}, "cells": cells}
        document = {**{k: v for k, v in around.items() if k != "timeline"}, "timeline": timeline}
        text = yaml.safe_dump(document, default_flow_style=flow)
        if len(cells) > most:
            with pytest.raises(ConfigError) as refused:
                yaml_file._count_items(text, "cfg.yaml", {"timeline.cells": most})
            assert str(refused.value) == (
                "cfg.yaml: timeline.cells holds more than the 4 items it may hold"
            )
            outcomes["refused"] += 1
        else:
            yaml_file._count_items(text, "cfg.yaml", {"timeline.cells": most})
            outcomes["read"] += 1

    count()
    assert outcomes["refused"], outcomes
    assert outcomes["read"], outcomes
