"""The Foxglove layout of a run: fields and ranges that fit what the run holds.

The run is decoded with mcap's reader and mcap-ros2-support (as Foxglove decodes it),
independently of evlog's own reader: each panel colours ``/evlog/grid`` by a field
the grids declare, over a range that holds every value of that field in the run, in
the run's frame; every topic the layout names is in the run.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from evlog.cli import cli
from evlog.export.foxglove_layout import FIELD_RANGES, LAYOUT_FILE

NUMPY_OF = {1: np.uint8, 2: np.int8, 3: np.uint16, 7: np.float32}


def _grids(run: Path) -> tuple[list[object], set[str]]:
    with run.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        topics = {c.topic for c in summary.channels.values()}
        grids = [g for _, _, _, g in reader.iter_decoded_messages(topics=["/evlog/grid"])]
    return grids, topics


def _values(grid: object, name: str) -> np.ndarray:
    field = next(f for f in grid.fields if f.name == name)  # type: ignore[attr-defined]
    data = np.frombuffer(bytes(grid.data), np.uint8)  # type: ignore[attr-defined]
    cells = data.reshape(-1, grid.cell_stride)  # type: ignore[attr-defined]
    kind = np.dtype(NUMPY_OF[field.type])
    raw = np.ascontiguousarray(cells[:, field.offset : field.offset + kind.itemsize])
    return raw.view(kind).reshape(-1)


@pytest.mark.parametrize("masses", ["float32", "uint16"])
def test_the_layout_colours_the_grids_by_fields_they_hold_within_range(
    paper_run: Path, tmp_path: Path, masses: str
) -> None:
    run = paper_run
    if masses == "uint16":
        run = tmp_path / "compact.mcap"
        args = ["replay", str(paper_run), "-o", str(run), "--set", "output.grid_masses=uint16"]
        assert CliRunner().invoke(cli, args).exit_code == 0
    result = CliRunner().invoke(
        cli, ["export", str(run), "-o", str(tmp_path / "fx"), "--format", "foxglove-layout"]
    )
    assert result.exit_code == 0, result.output
    assert result.stdout == f"{tmp_path / 'fx' / LAYOUT_FILE}\n"
    layout = json.loads((tmp_path / "fx" / LAYOUT_FILE).read_text())
    grids, topics = _grids(run)
    panels = layout["configById"]
    assert {layout["layout"]["first"], layout["layout"]["second"]} == set(panels)
    coloured = []
    for panel in panels.values():
        assert panel["followTf"] == grids[0].frame_id  # type: ignore[attr-defined]
        assert set(panel["topics"]) <= topics
        settings = panel["topics"]["/evlog/grid"]
        field, low, high = settings["colorField"], settings["minValue"], settings["maxValue"]
        assert (low, high) == FIELD_RANGES[field]
        values = np.concatenate([_values(g, field) for g in grids])
        assert low <= values.min(), field
        assert values.max() <= high, field
        assert values.min() < values.max()  # the run shows more than one colour
        coloured.append(field)
    assert coloured == ["decision", "label"]


def test_the_first_field_of_a_grid_is_the_scene(paper_run: Path) -> None:
    """Without a layout a viewer colours a Grid by its first field: not a mass that is 0."""
    grids, _ = _grids(paper_run)
    assert grids[0].fields[0].name == "occupancy"  # type: ignore[attr-defined]
    values = np.concatenate([_values(g, "occupancy") for g in grids])
    assert values.min() == -1  # unknown
    assert values.max() >= 90  # occupied
    assert np.count_nonzero((values >= 0) & (values <= 10)) > 100  # free


@pytest.mark.parametrize("extra", [["--cell", "1,1"], ["--frames", "3"], ["--full"]])
def test_the_layout_takes_no_cells_or_frames(
    paper_run: Path, tmp_path: Path, extra: list[str]
) -> None:
    args = ["export", str(paper_run), "-o", str(tmp_path), "--format", "foxglove-layout"]
    result = CliRunner().invoke(cli, [*args, *extra])
    assert result.exit_code == 2
    assert "--format foxglove-layout takes no" in result.output
    assert not (tmp_path / LAYOUT_FILE).exists()
