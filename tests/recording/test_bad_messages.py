"""Bad messages: each kind is counted by topic and reason, and on its frame.

Every test writes the small drive of :mod:`tests.recording.damage` with one kind
of bad message in it (with the real libraries), reads it into frames, and checks
what the reading statistics and the frames' :class:`FrameIssues` say. Nothing is
dropped without being counted.
"""

from __future__ import annotations

import copy
import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from evlog.measurements import Frame, FrameIssues
from evlog.recording import ReadingStats, RecordingOptions, frames, open_recording
from tests.recording.damage import MS, drive
from tests.recording.recordings import SEC, Spec, detections_3d, ssl, tf, transform, write


def read(
    tmp_path: Path, specs: list[Spec], fmt: str = "mcap", options: RecordingOptions | None = None
) -> tuple[list[Frame], ReadingStats]:
    with open_recording(
        write(tmp_path, fmt, specs, name=f"rec{len(list(tmp_path.iterdir()))}")
    ) as rec:
        stream = frames(rec, options)
        return list(stream), stream.stats


def nth(specs: list[Spec], topic: str, index: int) -> int:
    """The position in ``specs`` of the ``index``-th message on ``topic``."""
    return [i for i, spec in enumerate(specs) if spec.topic == topic][index]


def changed(specs: list[Spec], topic: str, index: int, **fields: Any) -> list[Spec]:
    """``specs`` with fields of the ``index``-th message on ``topic`` replaced."""
    out = copy.deepcopy(specs)
    at = nth(out, topic, index)
    out[at] = out[at]._replace(fields={**out[at].fields, **fields})
    return out


def scan_stamp(specs: list[Spec], index: int) -> int:
    at = nth(specs, "/scan", index)
    stamp = specs[at].fields["header"]["stamp"]
    return int(stamp["sec"]) * SEC + int(stamp["nanosec"])


def nth_of(spec: Spec) -> int:
    """The index of a drive scan, from its stamp (scans at 0.105 s, 0.205 s, ...)."""
    stamp = spec.fields["header"]["stamp"]
    return round((int(stamp["sec"]) * SEC + int(stamp["nanosec"]) - 5 * MS) / (100 * MS)) - 1


@pytest.mark.parametrize("fmt", ["mcap", "ros1"])
def test_bad_ranges_are_counted_and_kept_raw(tmp_path: Path, fmt: str) -> None:
    specs = drive(frames=5, beams=8)
    ranges = [math.nan, math.inf, -math.inf, -1.0, 0.05, 7.0, 1.0, 2.0]  # min 0.1, max 5
    found, stats = read(tmp_path, changed(specs, "/scan", 2, ranges=ranges), fmt)
    assert len(found) == 5
    assert stats.invalid == {
        ("/scan", "NaN range"): 1,
        ("/scan", "negative range"): 2,  # -inf and -1
        ("/scan", "range below range_min"): 1,
    }
    # +inf and beyond range_max are no return (free up to the range): not invalid
    raw = found[2].depth.ranges
    assert math.isnan(raw[0])
    assert raw[1:].tolist() == pytest.approx(ranges[1:])  # float32 on the wire


@pytest.mark.parametrize(
    ("fields", "reason"),
    [
        ({"angle_increment": 0.0}, "bad angle_increment"),
        ({"angle_increment": math.nan}, "bad angle_increment"),
        ({"angle_increment": 1.0}, "bad angle_increment"),  # 60 beams 1 rad apart
        ({"ranges": []}, "empty scan"),
        ({"angle_min": math.inf}, "bad angle_min"),
        ({"range_min": 6.0}, "bad range limits"),  # above range_max
        ({"range_max": math.nan}, "bad range limits"),
        ({"range_min": -1.0}, "bad range limits"),
    ],
)
def test_unusable_scans_are_skipped_with_their_reason(
    tmp_path: Path, fields: dict[str, Any], reason: str
) -> None:
    specs = drive(frames=6)
    found, stats = read(tmp_path, changed(specs, "/scan", 3, **fields))
    assert len(found) == 5
    assert stats.invalid == {("/scan", reason): 1}
    assert stats.skipped == {f"unusable depth message ({reason})": 1}
    assert found[3].issues == FrameIssues(skipped_before=1)


def test_detections_with_nan_positions(tmp_path: Path) -> None:
    specs = drive(frames=4)
    at = nth(specs, "/people", 1)
    stamp = scan_stamp(specs, 1)
    points = [(math.nan, 1.0), (1.0, 0.5), (0.5, math.inf)]
    specs[at] = specs[at]._replace(fields=detections_3d(stamp, "laser", points))
    found, stats = read(tmp_path, specs)
    assert stats.invalid == {("/people", "non-finite detection position"): 2}
    assert found[1].humans.positions.shape == (1, 2)
    assert found[1].issues == FrameIssues(detections_dropped=2)
    assert [f.issues.detections_dropped for f in found] == [0, 2, 0, 0]


def test_sound_directions_of_zero_length_and_nan_energy(tmp_path: Path) -> None:
    specs = drive(frames=4)
    at = nth(specs, "/ssl", 2)
    sources = [(0.0, 0.0, 1.0, 0.8), (1.0, 0.0, 0.0, math.nan), (0.0, 1.0, 0.0, 0.7)]
    specs[at] = specs[at]._replace(fields=ssl(scan_stamp(specs, 2), "laser", sources))
    found, stats = read(tmp_path, specs)
    assert stats.invalid == {
        ("/ssl", "sound direction of zero length"): 1,  # straight up: no bearing
        ("/ssl", "non-finite sound direction or energy"): 1,
    }
    sound = found[2].sound
    assert sound is not None
    assert sound.bearings.tolist() == pytest.approx([math.pi / 2])
    assert found[2].issues == FrameIssues(sound_sources_dropped=2)


def test_stamps_that_go_backwards_are_counted_and_still_used(tmp_path: Path) -> None:
    specs = drive(frames=6)
    # scan 3 logged after scan 4 (a driver's queue): its stamp goes backwards
    a, b = nth(specs, "/scan", 3), nth(specs, "/scan", 4)
    specs[a] = specs[a]._replace(log_time_ns=specs[b].log_time_ns + 1)
    found, stats = read(tmp_path, specs)
    assert len(found) == 6  # within the reorder window: reordered, not lost
    assert [f.stamp_ns for f in found] == sorted(f.stamp_ns for f in found)
    assert stats.invalid == {("/scan", "stamp went backwards"): 1}
    assert stats.skipped == {}


def test_a_stamp_beyond_the_reorder_window_is_skipped(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    specs = drive(frames=12)
    a = nth(specs, "/scan", 2)
    specs[a] = specs[a]._replace(log_time_ns=specs[a].log_time_ns + 800 * MS)  # 0.8 s late
    caplog.set_level(logging.DEBUG, logger="evlog")
    found, stats = read(tmp_path, specs)
    assert (
        "/scan: depth message at 0.305000000 s dropped: the frame at 0.505000000 s is already "
        "out (logged at 1.106000000 s, after sync.reorder_window 0.5 s)"
    ) in caplog.messages
    assert len(found) == 11
    assert stats.invalid == {("/scan", "stamp went backwards"): 1}
    assert stats.skipped == {
        "stamp older than an emitted frame (beyond the reorder window): frames at 0.305 s, "
        "frames already emitted at 0.105..0.505 s (sync.reorder_window: how much later than "
        "its topic's usual delay a message may arrive)": 1
    }
    assert sum(f.issues.skipped_before for f in found) == 1


def test_duplicated_messages_are_counted_and_used_once(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    specs = drive(frames=5)
    for topic in ("/scan", "/people", "/ssl", "/tf"):
        again = specs[nth(specs, topic, 2)]
        specs.append(again._replace(log_time_ns=again.log_time_ns + 1))
    caplog.set_level(logging.DEBUG, logger="evlog")
    found, stats = read(tmp_path, specs)
    dropped = [m for m in caplog.messages if "dropped" in m]
    assert dropped == ["/scan: depth message at 0.305000000 s dropped: duplicate stamp"]
    assert len(found) == 5
    assert stats.invalid == {
        ("/scan", "duplicate stamp"): 1,
        ("/people", "duplicate stamp"): 1,
        ("/ssl", "duplicate stamp"): 1,
    }  # a repeated TF sample replaces itself: harmless, not counted
    assert stats.skipped == {"duplicate depth stamp": 1}


def test_a_huge_time_gap_is_counted_on_the_frame_after_it(tmp_path: Path) -> None:
    specs = [s for s in drive(frames=8) if not (s.topic == "/scan" and 3 <= nth_of(s) <= 6)]
    found, stats = read(tmp_path, specs, options=RecordingOptions(max_gap_s=0.3))
    assert len(found) == 4
    assert stats.invalid == {("/scan", "time gap before the frame"): 1}
    assert [f.issues.time_gap for f in found] == [False, False, False, True]


def test_a_pose_jump_is_counted(tmp_path: Path) -> None:
    specs = drive(frames=6)
    # the robot's pose jumps 3 m sideways between 0.3 s and 0.4 s (a localization reset)
    for i, spec in enumerate(specs):
        if spec.topic == "/tf" and spec.log_time_ns >= 400 * MS:
            t = spec.log_time_ns
            specs[i] = spec._replace(
                fields=tf(transform(t, "map", "base_link", -1.0 + t / SEC / 2, 3.0, 0))
            )
    found, stats = read(tmp_path, specs)
    assert stats.invalid == {("/scan", "pose jump"): 1}
    assert [f.issues.pose_jump for f in found] == [False, False, False, True, False, False]
    _, calm = read(tmp_path, drive(frames=6))
    assert calm.invalid == {}


def test_frames_tf_cannot_connect_are_named(tmp_path: Path) -> None:
    specs = changed(
        drive(frames=5),
        "/scan",
        1,
        header={"stamp": {"sec": 0, "nanosec": 205 * MS}, "frame_id": "laser2"},
    )
    at = nth(specs, "/people", 3)
    specs[at] = specs[at]._replace(
        fields=detections_3d(scan_stamp(specs, 3), "camera", [(1.0, 0.0), (2.0, 0.0)])
    )
    found, stats = read(tmp_path, specs)
    assert len(found) == 4
    assert stats.skipped == {"sensor pose: frames not connected by TF ('laser2' to 'map')": 1}
    reason = "detections dropped, pose: frames not connected by TF ('camera' to 'map')"
    assert stats.invalid == {("/people", reason): 1}
    assert found[1].issues == FrameIssues(skipped_before=1)
    assert found[2].issues == FrameIssues(detections_dropped=2)


def test_bad_transforms_and_zero_stamps(tmp_path: Path) -> None:
    specs = drive(frames=5)
    at = nth(specs, "/tf", 3)
    broken = transform(specs[at].log_time_ns, "map", "base_link", 0.0, 0.0, 0.0)
    broken["transform"]["rotation"] = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 0.0}
    specs[at] = specs[at]._replace(fields=tf(broken))
    specs = changed(
        specs, "/scan", 4, header={"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "laser"}
    )
    found, stats = read(tmp_path, specs)
    assert stats.invalid == {
        ("/tf", "bad transform"): 1,
        ("/scan", "zero header stamp, log time used"): 1,
    }
    assert len(found) == 5


def test_a_clean_drive_has_no_issues(tmp_path: Path) -> None:
    found, stats = read(tmp_path, drive(frames=8))
    assert stats.problems == 0
    assert all(f.issues == FrameIssues() for f in found)
    assert all(np.isfinite(f.depth.ranges).all() for f in found)
