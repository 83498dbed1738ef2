"""The output's parameters check themselves when built, naming the config key."""

from __future__ import annotations

import math
from typing import Any

import pytest

from evlog.config import load_config
from evlog.errors import ConfigError
from evlog.output.output_params import OutputParams, TimelineParams


def test_the_defaults_are_the_configs() -> None:
    config = load_config()
    assert config.output == OutputParams()
    assert config.timeline == TimelineParams()


@pytest.mark.parametrize(
    ("record", "values", "message"),
    [
        (OutputParams, {"every": 0}, "output.every must be an integer >= 1, got 0"),
        (OutputParams, {"zstd_level": 23},
         "output.zstd_level must be an integer in [1, 22], got 23"),
        (OutputParams, {"chunk_size": 10},
         "output.chunk_size must be in [1024, 1073741824] bytes, got 10"),
        (OutputParams, {"compression": "gzip"},
         "output.compression must be one of 'zstd', 'lz4', 'none', got 'gzip'"),
        (TimelineParams, {"cells": ((-1, 2),)},
         "timeline.cells[0][0] must be a cell index >= 0, got -1"),
        (TimelineParams, {"points": ((1.0, math.inf),)},
         "timeline.points[0][1] must be a finite number, got inf"),
    ],
)  # fmt: skip
def test_a_value_out_of_range_names_its_key(
    record: type[OutputParams | TimelineParams], values: dict[str, Any], message: str
) -> None:
    with pytest.raises(ConfigError) as caught:
        record(**values)
    assert str(caught.value) == message


def test_values_in_range_are_kept() -> None:
    params = OutputParams(every=3, compression="lz4", zstd_level=22, chunk_size=1024, crc=False)
    assert (params.every, params.compression, params.zstd_level) == (3, "lz4", 22)
    cells = TimelineParams(cells=((0, 0), (5, 7)), points=((-1.5, 2.0),))
    assert cells.cells == ((0, 0), (5, 7))
