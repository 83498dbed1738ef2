"""Export's speed and framing: frames found through the MCAP index,
``--frames`` lists and ranges, pictures cropped to what the run observed, and a
chosen cell's marker readable on a big grid."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from evlog.cli import cli
from evlog.errors import ConfigError
from evlog.export.exporter import observed_extent
from evlog.export.label_map import DPI, LabelMapFigure
from evlog.measurements import GridGeometry
from evlog.output import grid_layout
from evlog.output.run_writer import TOPICS
from evlog.runs.frame_index import frame_stamps
from evlog.runs.grid_frames import chosen_frames
from evlog.runs.run_reader import read_run_info, run_frames
from evlog.runs.selection import FrameRange, parse_frames


def test_frames_take_lists_and_ranges() -> None:
    chosen = parse_frames("0,10,20:40:5")
    assert chosen.indices(100) == [0, 10, 20, 25, 30, 35]
    assert str(chosen) == "0,10,20:40:5"
    assert parse_frames("9").indices(26) == [9]
    assert parse_frames("20:").indices(26) == [20, 21, 22, 23, 24, 25]
    assert parse_frames(":3,24:").indices(26) == [0, 1, 2, 24, 25]
    assert parse_frames(None).everything
    for bad in ("a", "5:3", "-1", "1:9:0", "1,,2", "1:2:3:4"):
        with pytest.raises(ConfigError, match="--frames"):
            parse_frames(bad)


def test_last_is_the_runs_last_frame_once_the_count_is_known() -> None:
    chosen = parse_frames("0,LAST")
    assert chosen.last
    assert str(chosen) == "0,last"
    assert chosen.stop is None
    assert chosen.resolved(26).indices(26) == [0, 25]
    assert not chosen.resolved(26).last
    assert parse_frames("last").resolved(869).indices(869) == [868]
    assert parse_frames("3").resolved(26) == parse_frames("3")


def test_an_export_of_the_last_frame_of_a_run_that_wrote_few_grids(
    paper_run: Path, tmp_path: Path
) -> None:
    """Every 5th grid and no perception: the frame count comes from the statistics."""
    run = tmp_path / "sparse.mcap"
    source = read_run_info(paper_run).inputs[0]["absolute"]
    made = CliRunner().invoke(
        cli, ["process", source, "-o", str(run), "-q", "--set", "output.every=5",
              "--set", "output.perception=false"],
    )  # fmt: skip
    assert made.exit_code == 0, made.output
    out = tmp_path / "pictures"
    result = CliRunner().invoke(
        cli, ["export", str(run), "-o", str(out), "--format", "png", "--frames", "last"]
    )
    assert result.exit_code == 0, result.output
    assert [p.name for p in out.glob("label_map_*.png")] == ["label_map_0025.png"]


def test_the_index_gives_every_frames_stamp(paper_run: Path) -> None:
    info = read_run_info(paper_run)
    topics = [t for layer, t in TOPICS.items() if layer not in {"perception", "map", "occupancy"}]
    read_through = [frame.stamp_ns for frame in run_frames(info, skip=("perception",))]
    assert frame_stamps(paper_run, topics) == read_through
    assert len(read_through) == 26


@pytest.mark.parametrize("selection", ["9", "0,10,20:26:2", "24:", "3:6"])
def test_seeking_gives_the_frames_reading_through_gives(paper_run: Path, selection: str) -> None:
    info = read_run_info(paper_run)
    chosen = parse_frames(selection)
    everything = {f.index: f for f in chosen_frames(info, FrameRange())}
    sought = list(chosen_frames(info, chosen))
    assert [f.index for f in sought] == chosen.indices(26)
    for frame in sought:
        same = everything[frame.index]
        assert (frame.stamp_ns, frame.time_s) == (same.stamp_ns, same.time_s)
        np.testing.assert_array_equal(frame.masses, same.masses)
        np.testing.assert_array_equal(frame.label, same.label)


def test_one_frame_decodes_one_grid(paper_run: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Frame 20 of 26: the grids before it are neither decoded nor unpacked."""
    unpacked = []
    # the name run_reader's decoding (grid_layout) unpacks each float32 grid with
    real = vars(grid_layout)["unpack_grid"]

    def counting(*args: Any) -> None:
        unpacked.append(1)
        real(*args)

    monkeypatch.setattr(grid_layout, "unpack_grid", counting)
    frames = list(chosen_frames(read_run_info(paper_run), parse_frames("20")))
    assert [f.index for f in frames] == [20]
    assert len(unpacked) == 1


def test_an_export_of_a_list_of_frames(paper_run: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli, ["export", str(paper_run), "-o", str(tmp_path), "--format", "png",
              "--frames", "0,10,20:26:5"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    maps = sorted(p.name for p in tmp_path.glob("label_map_*.png"))
    assert maps == ["label_map_0000.png", "label_map_0010.png", "label_map_0020.png",
                    "label_map_0025.png"]  # fmt: skip


def test_pictures_show_what_the_run_observed(paper_run: Path, tmp_path: Path) -> None:
    info = read_run_info(paper_run)
    box = observed_extent(info)
    assert box is not None
    g = info.geometry
    grid = (g.origin_x, g.origin_y, g.origin_x + g.cols * g.resolution,
            g.origin_y + g.rows * g.resolution)  # fmt: skip
    assert grid[0] <= box[0] < box[2] <= grid[2]
    assert grid[1] <= box[1] < box[3] <= grid[3]
    assert (box[2] - box[0]) * (box[3] - box[1]) < 0.8 * (grid[2] - grid[0]) * (grid[3] - grid[1])
    for frame in run_frames(info):  # everything the sensor saw in the grid is inside
        assert frame.field_of_view is not None
        xs = np.clip(frame.field_of_view[:, 0], grid[0], grid[2])
        ys = np.clip(frame.field_of_view[:, 1], grid[1], grid[3])
        assert (xs >= box[0]).all()
        assert (xs <= box[2]).all()
        assert (ys >= box[1]).all()
        assert (ys <= box[3]).all()
    runner = CliRunner()
    args = ["export", str(paper_run), "--format", "png", "--frames", "9"]
    cropped = runner.invoke(cli, [*args, "-o", str(tmp_path / "a")])
    assert cropped.exit_code == 0
    assert "what the run observed, with a margin (--full: the whole grid)" in cropped.output
    full = runner.invoke(cli, [*args, "-o", str(tmp_path / "b"), "--full"])
    assert full.exit_code == 0
    assert "observed" not in full.output
    one, other = (tmp_path / d / "label_map_0009.png" for d in ("a", "b"))
    assert one.read_bytes() != other.read_bytes()
    both = runner.invoke(cli, [*args, "-o", str(tmp_path / "c"), "--full", "--crop", "0,0,1,1"])
    assert both.exit_code == 2
    assert "--full and --crop exclude each other" in both.output


def _dark_pixels_near(figure: LabelMapFigure, x: float, y: float, radius: int) -> int:
    buffer = io.BytesIO()
    figure.figure.savefig(buffer, format="png", dpi=DPI)
    pixels = np.asarray(Image.open(buffer).convert("L"))
    px, py = figure.axes.transData.transform((x, y))
    row, col = pixels.shape[0] - round(float(py)), round(float(px))
    near = pixels[row - radius : row + radius, col - radius : col + radius]
    return int((near < 60).sum())


def test_a_chosen_cell_is_readable_on_a_400_by_400_grid() -> None:
    """A cell of 5 cm on a 20 m grid is about a pixel: its marker is not."""
    geometry = GridGeometry(400, 400, 0.05, 0.0, 0.0)
    cell = (200, 200)
    figure = LabelMapFigure(geometry, "big", None, [cell])
    x, y = geometry.centre_of(*cell)
    label = np.full(geometry.shape, 16, np.uint8)  # all free: white
    figure.show(0, 0.0, 0, label, None, None)
    assert _dark_pixels_near(figure, x, y, 14) >= 40  # a ring of about 17 px, 1.6 pt thick
    texts = [t for t in figure.axes.texts if t.get_text() == "(200, 200)"]
    assert len(texts) == 1
    assert float(texts[0].get_fontsize()) >= 9
