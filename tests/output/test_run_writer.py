"""The run writer: the channels it declares, by the output settings and tracked cells.

A channel is declared only when it gets messages: no ``/evlog/timeline`` without a
tracked cell, no ``/evlog/map`` without a static map, none for a layer
``output.perception`` or ``output.occupancy`` turns off; runs made before, with
empty channels, are still read, replayed and exported. Every channel offers its QoS
profile, ``/evlog/map`` latched. (Its messages against rosbags' serializer:
``test_grid_cdr.py``.)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability

from evlog.cli import cli
from evlog.output.output_params import OutputParams
from evlog.output.run_messages import TIMELINE_TYPE
from evlog.output.run_outputs import run_outputs
from evlog.output.run_writer import TOPICS
from evlog.ros.qos import QOS_KEY
from evlog.ros.typestore import ros2_msgdef, ros2_typestore
from evlog.run_replay import replay
from evlog.runs.run_reader import read_run_info, run_frames
from tests.output.records import CELLS, GEOMETRY, records
from tests.output.runs import copy_run

TIMELINE = TOPICS["timeline"]


def _topics(path: Path) -> set[str]:
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return {channel.topic for channel in summary.channels.values()}


def _with_an_empty_timeline_channel(run: Path, target: Path) -> None:
    """``run`` copied record for record, plus the empty channel older evlogs declared."""

    def declare_timeline(writer: Any) -> None:
        definition = ros2_msgdef(TIMELINE_TYPE).encode()
        writer.register_channel(
            TIMELINE, "cdr", writer.register_schema(TIMELINE_TYPE, "ros2msg", definition)
        )

    copy_run(run, target, also=declare_timeline)


@pytest.fixture(scope="module")
def runs(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("timeline_channel")
    runner = CliRunner()
    for name, extra in (("plain", []), ("tracked", ["--cell", "36,28"])):
        args = ["process", str(recordings["mcap"]), "-o", str(out / f"{name}.mcap"), *extra]
        result = runner.invoke(cli, args)
        assert result.exit_code == 0, result.output
    return out


def test_no_tracked_cell_no_timeline_channel(runs: Path) -> None:
    assert TIMELINE not in _topics(runs / "plain.mcap")
    assert TIMELINE in _topics(runs / "tracked.mcap")
    info = read_run_info(runs / "plain.mcap")
    assert TIMELINE not in info.messages
    assert all(frame.timeline is None for frame in run_frames(info))
    assert read_run_info(runs / "tracked.mcap").messages[TIMELINE] == info.frames


def test_a_replay_tracking_a_cell_adds_the_channel(runs: Path, tmp_path: Path) -> None:
    replay(runs / "plain.mcap", tmp_path / "again.mcap")
    assert TIMELINE not in _topics(tmp_path / "again.mcap")
    replay(runs / "plain.mcap", tmp_path / "cell.mcap", overrides=["timeline.cells=[[36, 28]]"])
    assert read_run_info(tmp_path / "cell.mcap").messages[TIMELINE] == 26


def test_an_old_run_with_an_empty_channel_still_works(runs: Path, tmp_path: Path) -> None:
    old = tmp_path / "old.mcap"
    _with_an_empty_timeline_channel(runs / "plain.mcap", old)
    assert TIMELINE in _topics(old)
    info = read_run_info(old)
    assert info.messages.get(TIMELINE, 0) == 0
    assert all(frame.timeline is None for frame in run_frames(info))
    result = replay(old, tmp_path / "new.mcap", overrides=["filter.delta_t=3"])
    assert len(result.frames) == 26
    assert TIMELINE not in _topics(tmp_path / "new.mcap")
    code = CliRunner().invoke(
        cli, ["export", str(old), "-o", str(tmp_path / "csv"), "--format", "csv", "--cell", "1,1"]
    )
    assert code.exit_code == 0, code.output
    assert (tmp_path / "csv" / "timeline.csv").read_text().count("\n") == 27


@pytest.mark.parametrize(
    ("params", "missing"),
    [
        (OutputParams(perception=False), {"perception"}),
        (OutputParams(occupancy=False), {"occupancy"}),
        (OutputParams(perception=False, occupancy=False), {"perception", "occupancy"}),
    ],
)
def test_layers_turned_off_are_not_declared(
    tmp_path: Path, params: OutputParams, missing: set[str]
) -> None:
    target = tmp_path / "run.mcap"
    metadata = {"version": "test", "config": "{}", "inputs": "[]"}
    with run_outputs(target, None, force=False, geometry=GEOMETRY, cells=CELLS) as outputs:
        outputs.start_run("map", params, metadata)
        for record in records(3):
            for sink in outputs.sinks:
                sink.write(record)
    declared = _topics(target)
    assert declared.isdisjoint(TOPICS[layer] for layer in missing)
    assert TOPICS["map"] not in declared  # no static map given: no empty channel
    kept = {"grid", "perception", "occupancy", "timeline", "frame_stats", "robot"} - missing
    assert {TOPICS[layer] for layer in kept} <= declared


def test_every_channel_offers_its_qos_the_map_latched(runs: Path) -> None:
    run = runs / "tracked.mcap"
    with run.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = {c.topic: c for c in summary.channels.values()}
    assert set(channels) == {TOPICS[layer] for layer in TOPICS}  # the paper sample has a map
    assert all(QOS_KEY in c.metadata for c in channels.values())
    with AnyReader([run], default_typestore=ros2_typestore()) as reader:
        offered = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}  # type: ignore[union-attr]
        assert (
            sum(
                1
                for _ in reader.messages(
                    [c for c in reader.connections if c.topic == TOPICS["map"]]
                )
            )
            == 1
        )
    assert all(len(profiles) == 1 for profiles in offered.values())
    latched = {t for t, p in offered.items() if p[0].durability == QosDurability.TRANSIENT_LOCAL}
    assert latched == {TOPICS["map"]}
    assert all(
        p[0].durability == QosDurability.VOLATILE for t, p in offered.items() if t not in latched
    )
