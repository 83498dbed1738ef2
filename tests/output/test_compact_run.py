"""``output.grid_masses: uint16`` end to end: written, read by every reader, replayed.

Two runs of the paper sample, float32 (the default) and uint16; everything the
compact one loses is measured against the other.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import ConfigError
from evlog.evidence import estimate_difference
from evlog.output.grid_layout import METADATA_KEY, QUANTIZATION_TOLERANCE
from evlog.pipeline import process_recording
from evlog.run_replay import compare_runs, replay
from evlog.runs.run_reader import RunFrame, read_run_info, run_frames
from tests.foreign_grid import grid_window, pasted, whole_grid
from tests.output.runs import copy_run

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "sample_data" / "paper.mcap"
COMPACT = "output.grid_masses=uint16"


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``{"float32": ..., "uint16": ...}``: the paper sample processed both ways."""
    out = tmp_path_factory.mktemp("compact")
    made = {}
    for masses in ("float32", "uint16"):
        made[masses] = out / f"paper.{masses}.mcap"
        config = load_config(overrides=[f"output.grid_masses={masses}"])
        process_recording(PAPER, made[masses], config)
    return made


def messages(path: Path, topic: str) -> list[tuple[int, bytes]]:
    with path.open("rb") as stream:
        return [
            (m.log_time, bytes(m.data))
            for _, _, m in make_reader(stream).iter_messages(topics=[topic])
        ]


def grid_frames(path: Path) -> list[RunFrame]:
    return [f for f in run_frames(read_run_info(path)) if f.masses is not None]


def test_the_setting_is_declared_once_and_checked() -> None:
    assert load_config().output.grid_masses == "float32"
    assert load_config(overrides=[COMPACT]).output.grid_masses == "uint16"
    with pytest.raises(ConfigError, match=r"output.grid_masses must be 'float32' or 'uint16'"):
        load_config(overrides=["output.grid_masses=float16"])
    printed = CliRunner().invoke(cli, ["process", str(PAPER), "--print-config"])
    assert "  grid_masses: float32  # /evlog/grid's masses" in printed.output


def test_the_compact_grid_declares_uint16_fields_and_says_so(runs: dict[str, Path]) -> None:
    with runs["uint16"].open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}["evlog"]
        grid = next(g for _, _, _, g in reader.iter_decoded_messages(topics=["/evlog/grid"]))
    assert grid.cell_stride == 20
    fields = [(f.name, f.offset, f.type) for f in grid.fields]
    assert fields[:3] == [("occupancy", 18, 2), ("decision", 17, 1), ("label", 16, 1)]
    assert fields[3:5] == [("m:Hs", 0, 3), ("m:Hm", 2, 3)]  # UINT16
    assert "mass = q / 65535" in metadata[METADATA_KEY]
    assert "grid_masses: uint16" in metadata["config"]
    with runs["float32"].open("rb") as stream:
        plain = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}["evlog"]
    assert METADATA_KEY not in plain  # the default run's metadata is as before
    assert [sorted(plain)] == [["config", "every", "grid", "inputs", "roles", "version"]]


def test_the_compact_run_is_smaller(runs: dict[str, Path]) -> None:
    grid32 = sum(len(d) for _, d in messages(runs["float32"], "/evlog/grid"))
    grid16 = sum(len(d) for _, d in messages(runs["uint16"], "/evlog/grid"))
    assert grid16 < 0.6 * grid32  # 20-byte cells instead of 36


def test_perception_and_layers_are_exact(runs: dict[str, Path]) -> None:
    """/evlog/perception is the same bytes; the layers are the exact state's."""
    for topic in ("/evlog/perception", "/evlog/occupancy", "/evlog/frame_stats"):
        assert messages(runs["float32"], topic) == messages(runs["uint16"], topic), topic
    exact, compact = grid_frames(runs["float32"]), grid_frames(runs["uint16"])
    assert len(exact) == len(compact) == 26
    for a, b in zip(exact, compact, strict=True):
        for layer in ("label", "decision", "occupancy"):
            np.testing.assert_array_equal(getattr(a, layer), getattr(b, layer))


def test_what_the_compact_masses_lose(runs: dict[str, Path]) -> None:
    largest = 0.0
    for a, b in zip(grid_frames(runs["float32"]), grid_frames(runs["uint16"]), strict=True):
        assert a.masses is not None
        assert b.masses is not None
        gap = float(np.abs(a.masses - b.masses).max())
        largest = max(largest, gap)
        assert gap <= QUANTIZATION_TOLERANCE
        assert (b.masses >= 0).all()
        sums = b.masses.sum(axis=0, dtype=np.float64)
        assert np.abs(sums - 1).max() <= 8 * np.finfo(np.float32).eps
    assert largest > 0  # lossy: the float32 masses are not all multiples of 1/65535


def test_independent_readers_decode_the_compact_grid(runs: dict[str, Path]) -> None:
    """rosbags and mcap_ros2, from the file's schemas and the Grid's own fields."""
    ours = grid_frames(runs["uint16"])
    with AnyReader([runs["uint16"]]) as reader:
        connections = [c for c in reader.connections if c.topic == "/evlog/grid"]
        decoded: list[Any] = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections)
        ]
    with runs["uint16"].open("rb") as stream:
        reader2 = make_reader(stream, decoder_factories=[DecoderFactory()])
        others = [g for _, _, _, g in reader2.iter_decoded_messages(topics=["/evlog/grid"])]
    assert len(decoded) == len(others) == len(ours)
    whole = whole_grid(runs["uint16"])
    for grid, other, frame in zip(decoded, others, ours, strict=True):
        assert bytes(grid.data) == bytes(other.data)
        fields = {f.name: (f.offset, f.type) for f in grid.fields}
        dtype: np.dtype[np.void] = np.dtype(
            {
                "names": list(fields),
                "formats": [{3: "<u2", 1: "u1", 2: "i1"}[t] for _, t in fields.values()],
                "offsets": [o for o, _ in fields.values()],
                "itemsize": grid.cell_stride,
            }
        )
        cells = np.frombuffer(bytes(grid.data), dtype)
        names = [n for n in fields if n.startswith("m:")]
        words = np.stack([cells[n].astype(np.int64) for n in names])
        assert (words.sum(axis=0) == 65535).all()
        # a window of the run's grid; every cell outside it vacuous (m(Theta) = 1)
        window = grid_window(grid, whole, grid.cell_stride)
        masses = np.stack(
            [
                pasted((w / 65535).astype(np.float32), window, whole, name == "m:Theta")
                for w, name in zip(words, names, strict=True)
            ]
        )
        np.testing.assert_array_equal(masses, frame.masses)
        np.testing.assert_array_equal(pasted(cells["label"], window, whole, 31), frame.label)


def test_replay_of_a_compact_run_writes_the_exact_grids(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    """Perception is float32: replayed as float32, the grids are the float32 run's bytes."""
    target = tmp_path / "again.mcap"
    result = replay(runs["uint16"], target, overrides=["output.grid_masses=float32"])
    assert result.mode == "filter"
    assert result.changes == {"output.grid_masses": ("uint16", "float32")}
    assert messages(target, "/evlog/grid") == messages(runs["float32"], "/evlog/grid")
    assert messages(target, "/evlog/perception") == messages(runs["float32"], "/evlog/perception")
    # and replayed as it was, the compact grids come out the same bytes
    same = tmp_path / "same.mcap"
    replay(runs["uint16"], same)
    assert messages(same, "/evlog/grid") == messages(runs["uint16"], "/evlog/grid")


def test_a_compact_run_is_recognised_as_reproduced(runs: dict[str, Path]) -> None:
    """Its stored grids are the recomputed ones, rounded: the cheap comparison applies."""
    result = replay(runs["uint16"], None)
    assert result.compared_with.startswith("the run's estimate (the same filter parameters")
    changed = replay(runs["uint16"], None, overrides=["filter.gamma=0.2"])
    assert changed.compared_with.startswith("the run's estimate, recomputed")
    assert changed.frames[0].max_mass_difference == 0.0
    assert max(c.max_mass_difference for c in changed.frames) > 0.1


def test_compare_only_against_stored_compact_grids_uses_the_tolerance(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    """A run of another evlog version is compared with its stored (rounded) masses."""
    other = copy_run(runs["uint16"], tmp_path / "other.mcap", version="0.0.0-other")
    result = replay(other, None)
    assert "stored grids (uint16 masses: differences up to 1.63e-05" in result.compared_with
    assert all(c.labels_changed == 0 and c.max_mass_difference == 0 for c in result.frames)
    # the raw differences are there, within the tolerance
    a, b = grid_frames(runs["float32"]), grid_frames(runs["uint16"])
    assert a[5].masses is not None
    assert b[5].masses is not None
    assert a[5].label is not None
    assert b[5].label is not None
    _, raw = estimate_difference(
        a[5].masses.reshape(8, -1),
        b[5].masses.reshape(8, -1),
        a[5].label.ravel(),
        b[5].label.ravel(),
    )
    assert 0 < raw <= QUANTIZATION_TOLERANCE
    # a real change still shows
    changed = replay(other, None, overrides=["filter.gamma=0.2"])
    assert "stored grids (uint16" in changed.compared_with
    assert max(c.max_mass_difference for c in changed.frames) > 0.1
    report = CliRunner().invoke(cli, ["replay", str(other)])
    assert report.exit_code == 0, report.output
    assert "count as none, the rounding's bound" in report.output


def test_comparing_a_compact_run_with_an_exact_one(runs: dict[str, Path]) -> None:
    old, new = read_run_info(runs["float32"]), read_run_info(runs["uint16"])
    assert (old.grid.masses, new.grid.masses) == ("float32", "uint16")
    changes = list(compare_runs(old, new))
    assert len(changes) == 26
    assert all(c.labels_changed == 0 and c.max_mass_difference == 0 for c in changes)
    assert list(compare_runs(old, old)) == changes  # the same as comparing exactly


def _cli(*args: str) -> Any:
    return CliRunner().invoke(cli, list(args))


def test_export_check_and_info_read_a_compact_run(runs: dict[str, Path], tmp_path: Path) -> None:
    compact = str(runs["uint16"])
    result = _cli("check", compact, "--expect", str(ROOT / "sample_data" / "paper.expect.yaml"))
    assert result.exit_code == 0, result.output
    info = _cli("info", compact)
    assert "masses uint16 (lossy: mass = q / 65535)" in info.output
    assert "uint16" not in _cli("info", str(runs["float32"])).output
    out = tmp_path / "export"
    result = _cli("export", compact, "-o", str(out), "--format", "csv", "--cell", "40,25")
    assert result.exit_code == 0, result.output
    with (out / "timeline.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    frame = grid_frames(runs["uint16"])[9]
    assert frame.masses is not None
    row = next(r for r in rows if r["frame"] == "9")
    masses = [np.float32(row[k]) for k in row if k.startswith("m:")]
    np.testing.assert_array_equal(masses, frame.masses[:, 40, 25])
    assert sum(round(float(m) * 65535) for m in masses) == 65535
    result = _cli("export", compact, "-o", str(out / "png"), "--format", "png", "--frames", "9")
    assert result.exit_code == 0, result.output
    assert (out / "png" / "label_map_0009.png").is_file()
