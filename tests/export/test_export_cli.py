"""evlog export on the command line, on the processed paper sample: every format."""

from __future__ import annotations

import csv
import hashlib
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import GifImagePlugin, Image

from evlog.cli import cli
from evlog.evidence import FILTER_SETS, theta_name
from evlog.export.cell_plot import CELL_PLOT_PIXELS
from evlog.export.label_map import FIGURE_PIXELS
from evlog.output.csv_tables import MAIN_SETS
from evlog.runs.run_reader import read_run_info, run_frames
from tests.export.conftest import TRACKED


def export(run: Path, out: Path, *args: str) -> tuple[int, str]:
    result = CliRunner().invoke(cli, ["export", str(run), "-o", str(out), *args])
    return result.exit_code, result.output


def test_help_has_examples() -> None:
    result = CliRunner().invoke(cli, ["export", "--help"])
    assert result.exit_code == 0
    assert "Examples:" in result.output
    assert "evlog export out/paper.run.mcap -o out/export --format png" in result.output


def test_png_label_map_and_cell_plot(paper_run: Path, tmp_path: Path) -> None:
    code, output = export(paper_run, tmp_path, "--format", "png", "--frames", "9",
                          "--cell", "36,25")  # fmt: skip
    assert code == 0, output
    label_map, plot = tmp_path / "label_map_0009.png", tmp_path / "cell_r36_c25.png"
    assert str(label_map) in output
    assert str(plot) in output
    for path, size in ((label_map, FIGURE_PIXELS), (plot, CELL_PLOT_PIXELS)):
        with Image.open(path) as image:
            assert image.size == size
            pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
        # not blank: many colours, and more than the background
        colours, counts = np.unique(pixels, axis=0, return_counts=True)
        assert len(colours) > 20
        assert counts.max() < 0.97 * len(pixels)


def test_png_of_every_frame_by_default(paper_run: Path, tmp_path: Path) -> None:
    code, output = export(paper_run, tmp_path, "--format", "png")
    assert code == 0, output
    maps = sorted(p.name for p in tmp_path.glob("label_map_*.png"))
    assert maps == [f"label_map_{i:04d}.png" for i in range(26)]
    # no --cell: the plot of the cell the run tracked
    assert (tmp_path / f"cell_r{TRACKED[0]}_c{TRACKED[1]}.png").exists()


def test_gif_animates_the_chosen_frames(paper_run: Path, tmp_path: Path) -> None:
    code, output = export(paper_run, tmp_path, "--format", "gif", "--frames", "5:12",
                          "--fps", "2")  # fmt: skip
    assert code == 0, output
    with Image.open(tmp_path / "label_map.gif") as gif:
        assert isinstance(gif, GifImagePlugin.GifImageFile)
        assert gif.size == FIGURE_PIXELS
        assert gif.n_frames == 7
        assert gif.info["duration"] == 500
        first = np.asarray(gif.convert("RGB"))
        gif.seek(6)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any()  # the person moved


def test_csv_is_the_timeline_table_of_process(paper_run: Path, tmp_path: Path) -> None:
    code, output = export(paper_run, tmp_path, "--format", "csv")
    assert code == 0, output
    # the tracked cell: the same bytes as process's own timeline.csv
    ours = (tmp_path / "timeline.csv").read_text()
    assert ours == (paper_run.parent / "csv" / "timeline.csv").read_text()


def test_csv_of_any_cell_and_point(paper_run: Path, tmp_path: Path) -> None:
    code, output = export(paper_run, tmp_path, "--format", "csv", "--cell", "40,25",
                          "--point", "0.0,2.2", "--frames", "8:10")  # fmt: skip
    assert code == 0, output
    with (tmp_path / "timeline.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    names = [theta_name(s) for s in FILTER_SETS]
    assert list(rows[0]) == [
        "frame", "stamp_ns", "t", "row", "col", "x", "y", *(f"m:{n}" for n in names),
        *(f"bel:{n}" for n in MAIN_SETS), *(f"pl:{n}" for n in MAIN_SETS), "label",
        "decision", "staticity_counter",
    ]  # fmt: skip
    assert [(r["frame"], r["row"], r["col"]) for r in rows] == [
        ("8", "40", "25"), ("8", "36", "25"), ("9", "40", "25"), ("9", "36", "25"),
    ]  # fmt: skip
    frames = list(run_frames(read_run_info(paper_run)))
    frame = frames[9]
    assert frame.masses is not None
    assert frame.decision is not None
    row = rows[2]
    for i, name in enumerate(names):
        assert np.float32(row[f"m:{name}"]) == frame.masses[i, 40, 25]  # exactly
    assert row["label"] == "Hs"  # the wall in the audio cone (the paper's t = 9)
    assert row["decision"] == ("unknown", "human", "object", "free")[frame.decision[40, 25]]
    # t counts from the run's first frame, not from the first frame exported
    assert int(row["stamp_ns"]) == frame.stamp_ns
    assert Decimal(row["t"]) * 10**9 == frame.stamp_ns - frames[0].stamp_ns
    assert (rows[1]["x"], rows[1]["y"]) == ("0", "2.2")  # the centre, not 7.59959224e-08
    assert row["staticity_counter"] == "nan"  # not a cell the run tracked


def test_npz_round_trip(paper_run: Path, tmp_path: Path) -> None:
    fields = ["--field", "m:Hs", "--field", "bel:Hs+Hm", "--field", "label"]
    code, output = export(paper_run, tmp_path, "--format", "npz", "--frames", "3:6", *fields)
    assert code == 0, output
    info = read_run_info(paper_run)
    frames = list(run_frames(info))[3:6]
    with np.load(tmp_path / "grids.npz") as data:
        assert list(data["fields"]) == ["m:Hs", "bel:Hs+Hm", "label"]
        assert data["m:Hs"].shape == (3, 50, 50)
        assert data["m:Hs"].dtype == np.float32
        for k, frame in enumerate(frames):
            assert frame.masses is not None
            np.testing.assert_array_equal(data["m:Hs"][k], frame.masses[0])
            np.testing.assert_allclose(
                data["bel:Hs+Hm"][k], frame.masses[:3].sum(axis=0, dtype=np.float64)
            )
            np.testing.assert_array_equal(data["label"][k], frame.label)
        np.testing.assert_array_equal(data["frames"], [3, 4, 5])
        assert list(data["stamps"]) == [f.stamp_ns for f in frames]
        assert list(data["sets"]) == [theta_name(s) for s in FILTER_SETS]
        assert list(data["set_masks"]) == list(FILTER_SETS)
        assert float(data["resolution"]) == info.geometry.resolution
        assert list(data["origin"]) == [info.geometry.origin_x, info.geometry.origin_y]
        assert str(data["frame_id"]) == "map"


def test_npz_defaults_and_same_bytes_twice(paper_run: Path, tmp_path: Path) -> None:
    digests = []
    for name in ("a", "b"):
        code, output = export(paper_run, tmp_path / name, "--format", "npz")
        assert code == 0, output
        digests.append(hashlib.sha256((tmp_path / name / "grids.npz").read_bytes()).digest())
        with np.load(tmp_path / name / "grids.npz") as data:
            names = [f"m:{theta_name(s)}" for s in FILTER_SETS]
            assert list(data["fields"]) == [*names, "label", "decision", "occupancy"]
            assert data["occupancy"].dtype == np.int8
            assert data["m:Theta"].shape == (26, 50, 50)
    assert digests[0] == digests[1]


def test_pictures_are_the_same_bytes_twice(paper_run: Path, tmp_path: Path) -> None:
    for name in ("a", "b"):
        code, output = export(paper_run, tmp_path / name, "--format", "png", "--frames", "9")
        assert code == 0, output
    for picture in ("label_map_0009.png", f"cell_r{TRACKED[0]}_c{TRACKED[1]}.png"):
        assert (tmp_path / "a" / picture).read_bytes() == (tmp_path / "b" / picture).read_bytes()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--format", "png", "--cell", "50,3"], "outside the 50 x 50 grid"),
        (["--format", "png", "--cell", "3"], "'3' is not ROW,COL"),
        (["--format", "png", "--point", "9,9"], "--point 9,9 is outside the grid"),
        (["--format", "png", "--frames", "30:40"], "selects no frame with a grid"),
        (["--format", "png", "--frames", "5:2"], "selects no frame"),
        (["--format", "png", "--frames", "a:b"], "--frames must be frame indices and ranges"),
        (["--format", "npz", "--field", "m:Os"], "'m:Os' is not a field"),
        (["--format", "npz", "--field", "bel:Hx"], "'bel:Hx' is not a field"),
        (["--format", "csv", "--field", "m:Hs"], "--field applies to --format npz only"),
        (["--format", "png", "--crop", "1,1,0,2"], "needs X0 < X1"),
        (["--format", "tiff"], "'tiff' is not one of"),
    ],
)
def test_usage_errors_exit_2(
    paper_run: Path, tmp_path: Path, args: list[str], message: str
) -> None:
    code, output = export(paper_run, tmp_path, *args)
    assert code == 2
    assert message in output
    assert "Traceback" not in output


def test_csv_needs_a_cell_when_the_run_tracked_none(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    run = tmp_path / "plain.run.mcap"
    result = CliRunner().invoke(cli, ["process", str(recordings["mcap"]), "-o", str(run), "-q"])
    assert result.exit_code == 0, result.output
    code, output = export(run, tmp_path / "out", "--format", "csv")
    assert code == 2
    assert "give --cell ROW,COL or --point X,Y" in output


def test_existing_outputs_need_force(paper_run: Path, tmp_path: Path) -> None:
    assert export(paper_run, tmp_path, "--format", "gif", "--frames", "0:2")[0] == 0
    code, output = export(paper_run, tmp_path, "--format", "gif", "--frames", "0:2")
    assert code == 1
    assert "exists already (use --force" in output
    assert export(paper_run, tmp_path, "--format", "gif", "--frames", "0:2", "--force")[0] == 0


def test_not_a_run(recordings: dict[str, Path], tmp_path: Path) -> None:
    code, output = export(recordings["mcap"], tmp_path, "--format", "npz")
    assert code == 1
    assert "not an evlog run" in output
