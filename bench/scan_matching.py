"""Scan matching's cost against the rest of the frame, on the real Hokuyo log without poses.

``corridor_odom_hokuyo.bag`` (``../shared/real``) is copied without its ``/tf`` and
``/odom`` (rosbags), so that evlog estimates the laser's poses from its scans, and
processed with every default. Figures, CPU time per frame (the mean over the run's
frames):

- scan matching: :class:`~evlog.odometry.ScanMatcher` on every scan (the issue asks
  for at most a third of the frame's time);
- the frame's other stages, timed in the same run: the main thread's (reading,
  sensor grids, fusion, filter, packing) and the writer thread's;
- the passes over the depth topic before the frames (the stillness test and the
  trajectory's reading and decoding, matching excluded).

Skipped, saying so, when the bag is absent.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from rosbags.rosbag1 import Reader, Writer

from evlog.config import load_config
from evlog.pipeline import process_recording
from evlog.recording import RecordingOptions, assign_roles, open_recording
from evlog.recording.scan_poses import forget, scan_trajectory

HOKUYO = Path(__file__).resolve().parents[2] / "shared" / "real" / "corridor_odom_hokuyo.bag"
LIMIT = 1 / 3
"""Scan matching's share of the frame's time, at most."""


def copy_without_poses(source: Path, target: Path) -> Path:
    """``source`` without its ``/tf`` and ``/odom`` topics."""
    with Reader(source) as reader, Writer(target) as writer:
        out = {
            c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
            for c in reader.connections
            if c.topic not in {"/tf", "/odom"}
        }
        for connection, log_time, raw in reader.messages():
            if connection.id in out:
                writer.write(out[connection.id], log_time, raw)
    return target


def main(source: Path = HOKUYO) -> dict[str, float]:
    """Measure and print; return the figures (milliseconds per frame)."""
    if not source.is_file():
        print(f"scan matching: skipped, {source} is absent (the real recordings)")
        return {}
    with tempfile.TemporaryDirectory() as folder:
        poseless = copy_without_poses(source, Path(folder) / "poseless.bag")
        forget()
        started = time.thread_time()
        with open_recording(poseless) as recording:
            roles = assign_roles(recording, RecordingOptions())
            assert roles.depth is not None
            trajectory = scan_trajectory(recording, roles.depth, RecordingOptions())
        passes = time.thread_time() - started - trajectory.cpu_seconds
        summary = process_recording(poseless, Path(folder) / "run.mcap", load_config())
    frames = summary.frames
    main_cpu = sum(summary.stages_cpu.values())
    writer_cpu = summary.writer_cpu.get("total", 0.0)
    figures = {
        "matching_ms": 1e3 * trajectory.cpu_seconds / frames,
        "frame_main_ms": 1e3 * main_cpu / frames,
        "frame_writer_ms": 1e3 * writer_cpu / frames,
        "passes_ms": 1e3 * passes / frames,
    }
    frame = figures["frame_main_ms"] + figures["frame_writer_ms"]
    print(f"scan matching, {source.name} without /tf and /odom ({frames} frames), CPU per frame:")
    for key, label in [
        ("matching_ms", "scan matching (point-to-line ICP, local map)"),
        ("frame_main_ms", "the frame's other stages, main thread (reference)"),
        ("frame_writer_ms", "the frame's writer thread (reference)"),
        ("passes_ms", "the passes over /scan before the frames, less matching"),
    ]:
        print(f"  {label:<56} {figures[key]:7.2f} ms")
    share = figures["matching_ms"] / max(frame, 1e-9)
    main_share = figures["matching_ms"] / max(figures["frame_main_ms"], 1e-9)
    verdict = "within" if share <= LIMIT else "OVER"
    print(f"  {'ratio matching / the frame (both threads)':<56} {share:7.2f}")
    print(f"  {'ratio matching / the frame (main thread alone)':<56} {main_share:7.2f}")
    print(f"  {verdict} the third of the frame's time asked for")
    figures["ratio"] = share
    return figures


if __name__ == "__main__":
    main()
