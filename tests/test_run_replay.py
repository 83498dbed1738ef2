"""evlog replay: filter-only re-runs from the stored perception, sensor re-runs, diffs."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader

from evlog.cli import cli
from evlog.config import load_config
from evlog.errors import ConfigError, RecordingError
from evlog.pipeline import process_recording
from evlog.run_replay import replay
from evlog.runs.run_reader import read_run_info, run_frames, run_static_map
from tests.output.runs import copy_run


@pytest.fixture(scope="module")
def run_dir(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with the paper recording and its run beside it."""
    folder = tmp_path_factory.mktemp("replay")
    shutil.copy(recordings["mcap"], folder / recordings["mcap"].name)
    process_recording(folder / recordings["mcap"].name, folder / "run.mcap", load_config())
    return folder


def estimates(path: Path) -> list[np.ndarray]:
    return [f.masses for f in run_frames(read_run_info(path)) if f.masses is not None]


def messages(path: Path) -> list[tuple[str, int, bytes]]:
    """Every message of an MCAP: topic, log time and bytes."""
    with path.open("rb") as stream:
        return [
            (channel.topic, message.log_time, bytes(message.data))
            for _, channel, message in make_reader(stream).iter_messages()
        ]


def test_unchanged_parameters_reproduce_the_run(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "again.mcap")
    assert (result.mode, result.changes) == ("filter", {})
    old, new = read_run_info(run_dir / "run.mcap"), read_run_info(tmp_path / "again.mcap")
    assert new.messages == old.messages  # the scene (robot, field of view, map) is copied too
    assert run_static_map(new) is not None
    for before, after in zip(
        estimates(run_dir / "run.mcap"), estimates(tmp_path / "again.mcap"), strict=True
    ):
        np.testing.assert_array_equal(before, after)
    assert all(c.labels_changed == 0 and c.max_mass_difference == 0 for c in result.frames)


def test_filter_change_reuses_the_perception(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "g02.mcap", overrides=["filter.gamma=0.2"])
    assert result.mode == "filter"
    assert result.changes == {"filter.gamma": (0.4, 0.2)}
    assert len(result.frames) == 26
    assert result.frames[0].max_mass_difference == 0.0  # the first frame is the perception
    assert max(c.max_mass_difference for c in result.frames) > 0.1
    assert read_run_info(tmp_path / "g02.mcap").config["filter"]["gamma"] == 0.2


def test_sensor_change_reads_the_recording_again(run_dir: Path, tmp_path: Path) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "cone.mcap", overrides=["audio.cone=40"])
    assert result.mode == "recording"
    assert any(c.labels_changed for c in result.frames)


def test_a_different_recording_is_refused(
    run_dir: Path, recordings: dict[str, Path], tmp_path: Path
) -> None:
    with pytest.raises(RecordingError, match=r"is not that of the run's input 'paper\.mcap'"):
        replay(
            run_dir / "run.mcap",
            tmp_path / "x.mcap",
            overrides=["audio.cone=40"],
            recording=recordings["ros1"],
        )


def test_a_missing_recording_is_named(recordings: dict[str, Path], tmp_path: Path) -> None:
    shutil.copy(recordings["mcap"], tmp_path / "paper.mcap")
    process_recording(tmp_path / "paper.mcap", tmp_path / "lonely.mcap", load_config())
    (tmp_path / "paper.mcap").unlink()  # neither where it was nor beside the run
    with pytest.raises(
        RecordingError,
        match=r"sensor-model changes need the run's recording 'paper\.mcap' .* with --input",
    ):
        replay(tmp_path / "lonely.mcap", tmp_path / "x.mcap", overrides=["audio.cone=40"])


def test_replay_cannot_overwrite_its_run(run_dir: Path) -> None:
    with pytest.raises(
        ConfigError, match="is an input of this command: no output replaces an input"
    ):
        replay(run_dir / "run.mcap", run_dir / "run.mcap", force=True)


def test_cli_prints_the_changes_and_writes_the_comparison(run_dir: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli,
        ["replay", str(run_dir / "run.mcap"), "-o", str(tmp_path / "new.mcap"),
         "--set", "filter.delta_t=3", "--csv", str(tmp_path / "csv")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "filter.delta_t: 6 -> 3" in result.output
    assert "from the stored perception grids" in result.output
    lines = (tmp_path / "csv" / "comparison.csv").read_text().splitlines()
    assert lines[0] == "frame,stamp_ns,t,labels_changed,max_mass_difference"
    assert len(lines) == 27
    assert (tmp_path / "csv" / "frames.csv").exists()


def test_without_output_only_the_comparison_is_made(run_dir: Path, tmp_path: Path) -> None:
    """No -o: the same comparison and CSV tables as a replay that writes its run."""
    written = replay(run_dir / "run.mcap", tmp_path / "new.mcap", overrides=["filter.gamma=0.2"],
                     csv_dir=tmp_path / "a")  # fmt: skip
    result = CliRunner().invoke(
        cli, ["replay", str(run_dir / "run.mcap"), "--set", "filter.gamma=0.2",
              "--csv", str(tmp_path / "b")],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "(no -o: no run written)" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "new.mcap"]
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["comparison.csv", "frames.csv"]
    assert (tmp_path / "a" / "frames.csv").read_bytes() == (
        tmp_path / "b" / "frames.csv"
    ).read_bytes()
    compared = replay(run_dir / "run.mcap", None, overrides=["filter.gamma=0.2"])
    assert compared.frames == written.frames
    assert compared.summary.frames == written.summary.frames == 26


def test_without_output_a_sensor_change_leaves_nothing_behind(
    run_dir: Path, tmp_path: Path
) -> None:
    before = sorted(run_dir.iterdir())
    result = replay(run_dir / "run.mcap", None, overrides=["audio.cone=40"])
    assert result.mode == "recording"
    assert any(c.labels_changed for c in result.frames)
    assert sorted(run_dir.iterdir()) == before


def test_cli_reports_a_bad_key_with_exit_2(run_dir: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli, ["replay", str(run_dir / "run.mcap"), "-o", str(tmp_path / "n.mcap"),
              "--set", "filter.gama=1"],
    )  # fmt: skip
    assert result.exit_code == 2
    assert "did you mean 'filter.gamma'" in result.output


def test_the_recomputed_estimate_compares_as_the_stored_grids_do(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A filter-only replay recomputes the run's estimate instead of reading its grids.

    With another evlog version in the run's metadata it must read the stored grids:
    both ways give the same comparison and the same output bytes.
    """
    recomputed = replay(run_dir / "run.mcap", tmp_path / "a.mcap", overrides=["filter.gamma=0.2"])
    assert recomputed.compared_with == "the run's estimate, recomputed from its perception grids"
    monkeypatch.setattr("evlog.run_replay.__version__", "0.0.0+another")
    stored = replay(run_dir / "run.mcap", tmp_path / "b.mcap", overrides=["filter.gamma=0.2"])
    assert stored.compared_with == "the run's stored grids"
    assert recomputed.frames == stored.frames
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()


def test_the_perception_is_copied_as_stored_or_packed_again_to_the_same_bytes(
    run_dir: Path, tmp_path: Path
) -> None:
    """A run of this evlog's layouts has its perception messages copied unchanged.

    A run whose definitions are not this evlog's texts (another writer's) has them
    decoded and packed again: the new runs' messages are the same bytes.
    """
    assert read_run_info(run_dir / "run.mcap").same_layouts
    replay(run_dir / "run.mcap", tmp_path / "copied.mcap", overrides=["filter.gamma=0.2"])
    other = copy_run(run_dir / "run.mcap", tmp_path / "other.mcap", schema_tail=b"\n# copied\n")
    assert not read_run_info(other).same_layouts
    replay(other, tmp_path / "packed.mcap", overrides=["filter.gamma=0.2"])
    copied = messages(tmp_path / "copied.mcap")
    assert copied == messages(tmp_path / "packed.mcap")
    assert "/evlog/perception" in {topic for topic, _, _ in copied}


def test_unchanged_filter_parameters_compare_without_recomputing(
    run_dir: Path, tmp_path: Path
) -> None:
    result = replay(run_dir / "run.mcap", tmp_path / "c.mcap", overrides=["output.crc=false"])
    assert result.compared_with.startswith("the run's estimate (the same filter parameters")
    assert len(result.frames) == 26
    assert all(c.labels_changed == 0 and c.max_mass_difference == 0 for c in result.frames)


def test_a_run_written_every_other_frame_is_compared_where_it_has_grids(
    run_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    config = load_config(overrides=["output.every=2"])
    process_recording(run_dir / "paper.mcap", tmp_path / "every2.mcap", config)
    recomputed = replay(
        tmp_path / "every2.mcap", tmp_path / "a.mcap", overrides=["filter.gamma=0.2"]
    )
    monkeypatch.setattr("evlog.run_replay.__version__", "0.0.0+another")
    stored = replay(tmp_path / "every2.mcap", tmp_path / "b.mcap", overrides=["filter.gamma=0.2"])
    assert [c.frame for c in recomputed.frames] == [*range(0, 26, 2), 25]  # and the last
    assert recomputed.frames == stored.frames


def test_a_run_this_evlog_does_not_reproduce_is_not_recomputed(
    run_dir: Path, tmp_path: Path
) -> None:
    """The check on the run's first grids: a run made with other filter parameters.

    Its metadata says gamma 0.3, its grids were made with 0.4: this evlog does not
    reproduce them, so the replay compares with the grids stored, not recomputed.
    """
    made = tmp_path / "made.mcap"
    process_recording(run_dir / "paper.mcap", made, load_config())
    same = copy_run(made, tmp_path / "same.mcap")
    tampered = copy_run(
        made,
        tmp_path / "tampered.mcap",
        config=lambda tree: dict(tree, filter=dict(tree["filter"], gamma=0.3)),
    )
    assert read_run_info(tampered).config["filter"]["gamma"] == 0.3
    recomputed = replay(same, None, overrides=["filter.gamma=0.2"])
    assert recomputed.compared_with == "the run's estimate, recomputed from its perception grids"
    stored = replay(tampered, None, overrides=["filter.gamma=0.2"])
    assert stored.compared_with == "the run's stored grids"
    assert stored.changes == {"filter.gamma": (0.3, 0.2)}
    assert stored.frames == recomputed.frames


def test_a_per_frame_run_replays_per_frame(run_dir: Path, tmp_path: Path) -> None:
    """Runs made when per_frame was the default name it in their metadata (spec 1.1).

    Such a run replays with its own decay, unchanged, whatever today's default is;
    the default (per_second) would have given another estimate.
    """
    old_run = tmp_path / "per_frame.mcap"
    config = load_config(overrides=["filter.decay=per_frame"])
    process_recording(run_dir / "paper.mcap", old_run, config)
    assert load_config().filter.decay == "per_second"  # today's default
    assert read_run_info(old_run).config["filter"]["decay"] == "per_frame"

    again = replay(old_run, tmp_path / "again.mcap")
    assert (again.mode, again.changes) == ("filter", {})
    assert read_run_info(tmp_path / "again.mcap").config["filter"]["decay"] == "per_frame"
    for old, new in zip(estimates(old_run), estimates(tmp_path / "again.mcap"), strict=True):
        np.testing.assert_array_equal(old, new)

    # the stamps jitter about 1 s apart: per second, the discount differs a little
    per_second = replay(old_run, tmp_path / "s.mcap", overrides=["filter.decay=per_second"])
    assert per_second.changes == {"filter.decay": ("per_frame", "per_second")}
    assert max(c.max_mass_difference for c in per_second.frames) > 0.0
