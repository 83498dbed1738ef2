"""``evlog process`` end to end on the ``corridor`` sample (600 frames, 400 x 400 cells).

Figures: frames per second, times real time (the recording spans 60 s), and the
share of each stage of the main thread (read, sensor grids, fusion, filter, write:
handing over to the writer thread and waiting for it). The reference, measured in
the same run, is reading the same recording into frames and nothing else.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from evlog.config import load_config
from evlog.pipeline import process_recording
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording

CORRIDOR = Path(__file__).resolve().parents[1] / "sample_data" / "corridor.mcap"


def read_only(path: Path) -> tuple[int, float]:
    """Frames and seconds of reading ``path`` into frames, nothing more."""
    config = load_config()
    start = time.perf_counter()
    with open_recording(path) as recording:
        count = sum(1 for _ in frames(recording, config.recording))
    return count, time.perf_counter() - start


def main(path: Path = CORRIDOR) -> dict[str, float]:
    """Measure and print; return the figures."""
    count, read_seconds = read_only(path)
    with tempfile.TemporaryDirectory() as scratch:
        summary = process_recording(path, Path(scratch) / "run.mcap", load_config())
    fps = summary.frames / summary.seconds
    real = summary.recording_seconds / summary.seconds
    print(f"process {path.name}: {summary.frames} frames, every grid written")
    print(f"  evlog process                 {summary.seconds:8.2f} s  {fps:7.1f} frames/s")
    print(f"  times real time               {real:8.1f} x   (goal >= 10, then 20)")
    read_fps = count / read_seconds
    print(f"  reading frames only (ref.)    {read_seconds:8.2f} s  {read_fps:7.1f} frames/s")
    print(f"  process / reading only        {summary.seconds / read_seconds:8.1f} x")
    print(f"  output                        {summary.output_bytes / 2**20:8.1f} MiB")
    total = sum(summary.stages.values())
    for stage, seconds in summary.stages.items():
        share = 100 * seconds / total
        print(f"    {stage:<14} {1e3 * seconds / summary.frames:7.2f} ms/frame  {share:5.1f} %")
    return {"frames_per_second": fps, "real_time": real, **summary.stages}


if __name__ == "__main__":
    main()
