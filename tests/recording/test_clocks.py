"""Clocks: header stamps far from log times, TF links on another machine's clock.

Every recording is written with the real libraries (:mod:`tests.recording.recordings`)
and read back into frames. A constant offset between header stamps and log times, of
any size and either sign, must refuse no frame and keep memory bounded; a TF link
stamped on another clock makes a chosen world frame fall back below it, and a named
one an error naming the link and the offset.
"""

from __future__ import annotations

import copy
import logging
import math
from pathlib import Path
from typing import Any

import pytest

from evlog.errors import RecordingError
from evlog.measurements import Frame
from evlog.recording import ReadingStats, RecordingOptions, assign_roles, frames, open_recording
from evlog.recording.frames import FrameAssembler
from tests.recording.damage import drive
from tests.recording.recordings import SEC, Spec, detections_3d, scan, tf, transform, write

MS = SEC // 1000
HOUR = 3600 * SEC
BASE = 10 * HOUR
"""Log times start here, so that stamps hours behind them stay positive."""
SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"


def _shift_stamp(fields: dict[str, Any], offset: int) -> None:
    stamp = fields["header"]["stamp"]
    ns = int(stamp["sec"]) * SEC + int(stamp["nanosec"]) + offset
    fields["header"]["stamp"] = {"sec": ns // SEC, "nanosec": ns % SEC}


def restamped(specs: list[Spec], offset: int, *, link: tuple[str, str] | None = None) -> list[Spec]:
    """``specs`` logged from :data:`BASE` on, header stamps ``offset`` from the log times.

    ``link``: only that TF link's stamps get ``offset`` (the rest keep the log times').
    Static TF keeps its stamps (it has no clock).
    """
    out = []
    for spec in copy.deepcopy(specs):
        fields = spec.fields
        shift = 0 if link is not None else offset
        if "transforms" in fields:
            for t in fields["transforms"]:
                own = (t["header"]["frame_id"], t["child_frame_id"]) == link
                if spec.topic != "/tf_static":
                    _shift_stamp(t, BASE + (offset if own else shift))
        elif "header" in fields:
            _shift_stamp(fields, BASE + shift)
        out.append(spec._replace(log_time_ns=spec.log_time_ns + BASE))
    return out


def read(path: Path, options: RecordingOptions | None = None) -> tuple[list[Frame], ReadingStats]:
    with open_recording(path) as recording:
        stream = frames(recording, options)
        return list(stream), stream.stats


def odom_robot(count: int = 40) -> list[Spec]:
    """A robot driving at 0.5 m/s in odom, odom 1 m along x in map, a scan every 0.1 s."""
    specs = [Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0)))]
    for i in range(count + 3):
        t = i * 100 * MS
        specs.append(Spec("/tf", TF, t, tf(transform(t, "map", "odom", 1.0, 0.0, 0.0))))
        specs.append(
            Spec("/tf", TF, t + MS, tf(transform(t, "odom", "base_link", t / SEC / 2, 0, 0)))
        )
    for i in range(1, count + 1):
        t = i * 100 * MS + 5 * MS
        specs.append(Spec("/scan", SCAN, t + 2 * MS, scan(t, "laser", [1.0, 2.0], 0.0, 0.1)))
    return specs


def poses(found: list[Frame]) -> list[float]:
    return [c for f in found for c in (f.depth.pose.x, f.depth.pose.y, f.depth.pose.yaw)]


@pytest.mark.parametrize("fmt", ["mcap", "ros1"])
@pytest.mark.parametrize(
    "offset",
    [-3 * HOUR, -80 * SEC, 80 * SEC, 3 * HOUR],
    ids=["3h-behind", "80s-behind", "80s-ahead", "3h-ahead"],
)
def test_a_constant_offset_of_any_size_refuses_no_frame(
    tmp_path: Path, fmt: str, offset: int
) -> None:
    specs = drive(frames=30)
    reference, _ = read(write(tmp_path, fmt, restamped(specs, 0), name="same"))
    found, stats = read(write(tmp_path, fmt, restamped(specs, offset), name="apart"))
    assert len(reference) == 30
    assert stats.skipped == {}
    assert stats.invalid == {}
    assert [f.stamp_ns - offset for f in found] == [f.stamp_ns for f in reference]
    assert poses(found) == pytest.approx(poses(reference))
    assert [f.humans.positions.tolist() for f in found] == [
        f.humans.positions.tolist() for f in reference
    ]
    assert [f.sound is not None for f in found] == [True] * 30
    side = "ahead of" if offset > 0 else "behind"
    note = (
        f"clock: header stamps {abs(offset) / SEC:.1f} s {side} the log times on /people, "
        "/scan, /ssl, map -> base_link (frames are synchronized in header time)"
    )
    assert stats.notes[1:] == [note]


@pytest.mark.parametrize("offset", [-3 * HOUR, 3 * HOUR], ids=["behind", "ahead"])
def test_memory_stays_bounded_with_stamps_hours_from_log_times(tmp_path: Path, offset: int) -> None:
    """The synchronizer's queues never hold more than a few seconds of messages."""
    path = write(tmp_path, "mcap", restamped(drive(frames=600), offset))
    options = RecordingOptions()
    during, after, waiting, held = stream(path, options)
    assert during + after == 600
    assert after < 10  # frames come out as the recording goes, not all at its end
    assert waiting <= 7  # about reorder_window + tolerance of scans at 10 Hz
    # 0.6 s of scans, detections, sound and TF samples at 10 Hz each, and some slack
    assert held < 40


def stream(path: Path, options: RecordingOptions) -> tuple[int, int, int, int]:
    """Feed a recording to a frame assembler, as :func:`frames` does.

    Returns the frames emitted during and after the messages, and the most depth
    messages waiting and messages held at any time.
    """
    stats = ReadingStats()
    during = waiting = held = 0
    with open_recording(path) as recording:
        roles = assign_roles(recording, options)
        types = {name: info.typename for name, info in recording.topics.items()}
        assembler = FrameAssembler(options, roles, types, stats, None)
        for message in recording.messages(assembler.topics()):
            during += len(list(assembler.feed(*message)))
            waiting = max(waiting, assembler.waiting())
            held = max(held, assembler.held())
        after = len(list(assembler.finish()))
    return during, after, waiting, held


REAL = Path(__file__).resolve().parents[3] / "shared" / "real"


@pytest.mark.skipif(
    not REAL.is_dir(), reason=f"the real robot bags are not there ({REAL} is absent)"
)
def test_a_real_bag_with_stamps_80_s_ahead_keeps_few_frames_waiting() -> None:
    """Header stamps 80 s ahead of the log times, scan delays that vary by 2 s.

    Before header-time synchronization all 611 scans waited at once.
    """
    during, after, waiting, held = stream(REAL / "corridor_odom_hokuyo.bag", RecordingOptions())
    assert (during, after) == (611, 0)
    assert waiting < 30
    assert held < 150


def test_a_map_odom_link_on_another_clock_falls_back_to_odom(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    behind = restamped(odom_robot(), -HOUR, link=("map", "odom"))
    caplog.set_level(logging.DEBUG, logger="evlog")
    found, stats = read(write(tmp_path, "mcap", behind))
    # -v says the fallback, and the link's clock against the depth's
    assert f"world frame 'odom': {stats.world_why}" in caplog.messages
    assert "clock of map -> odom: -3599.998 s from /scan's: another clock" in caplog.messages
    assert len(found) == 40
    assert stats.skipped == {}
    assert stats.world_frame == "odom"
    assert stats.world_why is not None
    assert "below the TF link map -> odom, stamped on another clock" in stats.world_why
    assert "3600.0 s behind /scan's header stamps" in stats.world_why
    assert stats.notes[0].startswith("world frame 'odom': below the TF link map -> odom")
    # placed in odom: the base's own x, plus the laser's 0.2 m
    for frame in found:
        assert frame.depth.pose.x == pytest.approx((frame.stamp_ns - BASE) / SEC / 2 + 0.2)


def test_a_link_ahead_on_another_clock_falls_back_too(tmp_path: Path) -> None:
    ahead = restamped(odom_robot(), 2 * HOUR, link=("map", "odom"))
    found, stats = read(write(tmp_path, "ros1", ahead))
    assert len(found) == 40
    assert stats.world_frame == "odom"
    assert "7200.0 s ahead of /scan's header stamps" in (stats.world_why or "")


def test_a_named_world_frame_above_a_link_on_another_clock_is_an_error(tmp_path: Path) -> None:
    path = write(tmp_path, "mcap", restamped(odom_robot(), -HOUR, link=("map", "odom")))
    with pytest.raises(RecordingError) as err:
        read(path, RecordingOptions(world_frame="map"))
    message = str(err.value)
    assert "inputs.world_frame 'map'" in message
    assert "map -> odom" in message
    assert "3600.0 s behind /scan's header stamps" in message
    assert "inputs.world_frame: odom" in message
    # naming the frame below works
    found, stats = read(path, RecordingOptions(world_frame="odom"))
    assert len(found) == 40
    assert (stats.world_frame, stats.world_why) == ("odom", "named by inputs.world_frame")


def test_links_on_one_clock_keep_the_map(tmp_path: Path) -> None:
    found, stats = read(write(tmp_path, "mcap", restamped(odom_robot(), -HOUR)))
    assert len(found) == 40
    assert stats.world_frame == "map"
    assert found[0].depth.pose.x == pytest.approx(
        1.0 + (found[0].stamp_ns - BASE + HOUR) / SEC / 2 + 0.2
    )


def test_detections_on_another_clock_are_counted_and_join_no_frame(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    specs = restamped(drive(frames=10), 0)
    for i, spec in enumerate(specs):
        if spec.topic == "/people":
            stamp = spec.fields["header"]["stamp"]
            ns = int(stamp["sec"]) * SEC + int(stamp["nanosec"]) - HOUR
            specs[i] = spec._replace(fields=detections_3d(ns, "laser", [(1.0, 0.2)]))
    caplog.set_level(logging.DEBUG, logger="evlog")
    found, stats = read(write(tmp_path, "mcap", specs))
    assert len(found) == 10
    assert all(f.humans.positions.shape == (0, 2) for f in found)
    ((topic, reason), count), *_ = stats.invalid.items()
    assert (topic, count) == ("/people", 10)
    assert reason.startswith("stamps on another clock (3600.0 s behind /scan's header stamps")
    assert reason.endswith("joins no frame")
    said = [m for m in caplog.messages if m.startswith("/people: stamps on another clock")]
    assert said == [f"/people: {reason}; its messages are counted and dropped from now on"]
    assert all("humans /people: none within" in m for m in caplog.messages if " at " in m
               and m.startswith("frame "))  # fmt: skip


def test_a_pose_that_starts_later_names_both_ranges_and_no_setting(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    # odometry from 1 s on, its samples logged 0.95 s before their stamps (within the
    # depth's clock): the first scans come before the pose's first sample
    specs = [
        s._replace(log_time_ns=s.log_time_ns - 950 * MS) if s.topic == "/tf" else s
        for s in odom_robot()
        if not (s.topic == "/tf" and s.log_time_ns < 1 * SEC)
    ]
    caplog.set_level(logging.DEBUG, logger="evlog")
    found, stats = read(write(tmp_path, "mcap", specs))
    assert len(found) == 31
    refused = [m for m in caplog.messages if "not placed" in m]
    assert len(refused) == 9
    assert refused[0].startswith("/scan: depth message at 0.105000000 s not placed: pose of ")
    assert "before the pose's time range (link odom -> base_link sampled at 1.000.." in refused[0]
    ((reason, count),) = stats.skipped.items()
    assert count == 9
    assert reason.startswith(
        "sensor pose: before the pose's time range: frames at 0.105..0.905 s, pose "
    )
    assert "sampled at 1.000.." in reason
    assert reason.endswith("(no setting: the recording's pose starts after these frames)")
    assert math.isfinite(found[0].depth.pose.x)


def test_a_gap_in_the_pose_names_sync_pose_timeout_which_bridges_it(tmp_path: Path) -> None:
    # odometry pauses from 1.05 s to 4.05 s: the scans just after the pause wait out the
    # pose timeout; a longer timeout waits for the samples after the pause
    specs = [
        s
        for s in odom_robot(count=50)
        if not (s.topic == "/tf" and 1_050 * MS < s.log_time_ns < 4_050 * MS)
    ]
    path = write(tmp_path, "mcap", specs)
    found, stats = read(path)
    assert stats.skipped == {
        "sensor pose: after the pose's time range: frames at 1.005..1.505 s, pose odom -> "
        "base_link sampled at 0.000..1.000 s (sync.pose_timeout: how long a frame waits for "
        "a later pose sample, 2 s)": 6
    }
    assert len(found) == 44
    found, stats = read(path, RecordingOptions(pose_timeout_s=4.0))
    assert len(found) == 50
    assert stats.skipped == {}
