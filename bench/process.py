"""``evlog process`` end to end on the ``corridor`` sample (600 frames, 400 x 400 cells).

Figures: frames per second, times real time (the recording spans 60 s), how busy
the writer thread was, and the share of each stage of the main thread (read,
sensor grids, fusion, filter, write: handing over to the writer thread and waiting
for it); then replay with and without writing its run. Two references,
measured in the same run: reading the same recording into frames and nothing else,
and serializing and writing the run's output messages with rosbags and mcap alone.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import cast

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from evlog.allocator import keep_large_buffers
from evlog.config import load_config
from evlog.output.params import OutputParams
from evlog.pipeline import process_recording
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording
from evlog.replay import replay
from evlog.ros.typestore import ros2_msgdef, ros2_typestore

CORRIDOR = Path(__file__).resolve().parents[1] / "sample_data" / "corridor.mcap"
HOKUYO = Path(__file__).resolve().parents[2] / "shared" / "real" / "corridor_odom_hokuyo.bag"
"""A real ROS 1 log: 726 beams over 255 degrees at 40 Hz, 30 m (``../shared/real``)."""
HOKUYO_GRID = ("grid.resolution=0.05", "grid.size=[40,40]", "grid.origin=[-20,-20]")
"""The bag has no map: a 40 m square of 5 cm cells around its start (800 x 800)."""


def read_only(path: Path) -> tuple[int, float]:
    """Frames and seconds of reading ``path`` into frames, nothing more."""
    config = load_config()
    start = time.perf_counter()
    with open_recording(path) as recording:
        count = sum(1 for _ in frames(recording, config.recording))
    return count, time.perf_counter() - start


def write_only(run: Path, scratch: Path) -> float:
    """Seconds to serialize and write ``run``'s messages again with rosbags and mcap alone.

    The same topics, schemas, chunk size and compression as evlog uses, on one
    thread, from messages decoded beforehand: what the output costs with no evlog
    computation at all.
    """
    typestore = ros2_typestore()
    params = OutputParams()
    messages = []
    with run.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            assert schema is not None
            decoded = typestore.deserialize_cdr(message.data, schema.name)
            messages.append((channel.topic, schema.name, decoded, message.log_time))
    schemas: dict[str, int] = {}
    channels: dict[str, int] = {}
    start = time.perf_counter()
    with (scratch / "rewritten.mcap").open("wb") as out:
        writer = Writer(out, chunk_size=params.chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="bench")
        for topic, typename, decoded, stamp in messages:
            if typename not in schemas:
                schemas[typename] = writer.register_schema(
                    typename, "ros2msg", ros2_msgdef(typename).encode()
                )
            if topic not in channels:
                channels[topic] = writer.register_channel(topic, "cdr", schemas[typename])
            data = typestore.serialize_cdr(decoded, typename)
            # a memoryview, as evlog's run writer passes it: mcap's writer takes any
            # buffer (its annotation says bytes), and a copy would cost time
            writer.add_message(
                channels[topic], log_time=stamp, data=cast(bytes, data), publish_time=stamp
            )
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated
    return time.perf_counter() - start


def real_bag() -> dict[str, float]:
    """``evlog process`` on the real Hokuyo bag against writing its output alone."""
    if not HOKUYO.exists():
        print(f"process {HOKUYO.name}: skipped, {HOKUYO.parent} is absent")
        return {}
    config = load_config(overrides=list(HOKUYO_GRID))
    with tempfile.TemporaryDirectory() as scratch:
        run = Path(scratch) / "run.mcap"
        cpu = time.process_time()
        summary = process_recording(HOKUYO, run, config)
        cpu = time.process_time() - cpu
        write_seconds = write_only(run, Path(scratch))
    real = summary.recording_seconds / summary.seconds
    print(f"process {HOKUYO.name}: {summary.frames} frames on 800 x 800 cells, every grid written")
    print(f"  evlog process                 {summary.seconds:8.2f} s   CPU {cpu:6.2f} s")
    print(f"  times real time               {real:8.1f} x   (goal >= 10)")
    busy = summary.writer_busy / summary.seconds
    print(f"  writer thread busy            {100 * busy:8.0f} %   of the run's wall time")
    print(f"  writing its output only (ref.) {write_seconds:7.2f} s")
    print(f"  process / writing only        {summary.seconds / write_seconds:8.2f} x")
    print(f"  output                        {summary.output_bytes / 2**20:8.1f} MiB")
    total = sum(summary.stages.values())
    print("  main thread:")
    for stage, seconds in summary.stages.items():
        share = 100 * seconds / total
        print(f"    {stage:<14} {1e3 * seconds / summary.frames:7.2f} ms/frame  {share:5.1f} %")
    return {"hokuyo_real_time": real, "hokuyo_write_only_s": write_seconds}


def main(path: Path = CORRIDOR) -> dict[str, float]:
    """Measure and print; return the figures."""
    keep_large_buffers()  # as the evlog command does, for the references too
    count, read_seconds = read_only(path)
    with tempfile.TemporaryDirectory() as scratch:
        run = Path(scratch) / "run.mcap"
        cpu = time.process_time()
        summary = process_recording(path, run, load_config())
        cpu = time.process_time() - cpu
        write_seconds = write_only(run, Path(scratch))
        # the reference for a replay: processing the recording again with its change
        again = process_recording(
            path, Path(scratch) / "p02.mcap", load_config(overrides=["filter.gamma=0.2"])
        )
        start = time.perf_counter()
        replay(run, Path(scratch) / "g02.mcap", overrides=["filter.gamma=0.2"])
        replay_seconds = time.perf_counter() - start
        start = time.perf_counter()
        replay(run, None, overrides=["filter.gamma=0.2"])
        compare_seconds = time.perf_counter() - start
    fps = summary.frames / summary.seconds
    real = summary.recording_seconds / summary.seconds
    print(f"process {path.name}: {summary.frames} frames, every grid written")
    print(f"  evlog process                 {summary.seconds:8.2f} s  {fps:7.1f} frames/s")
    print(f"  CPU time of both threads      {cpu:8.2f} s")
    print(f"  times real time               {real:8.1f} x   (goal >= 20)")
    busy = summary.writer_busy / summary.seconds
    print(f"  writer thread busy            {100 * busy:8.0f} %   of the run's wall time")
    read_fps = count / read_seconds
    print(f"  reading frames only (ref.)    {read_seconds:8.2f} s  {read_fps:7.1f} frames/s")
    print(f"  process / reading only        {summary.seconds / read_seconds:8.1f} x")
    write_fps = summary.frames / write_seconds
    print(f"  writing its output only (ref.) {write_seconds:7.2f} s  {write_fps:7.1f} frames/s")
    print(f"  process / writing only        {summary.seconds / write_seconds:8.2f} x")
    print(f"  output                        {summary.output_bytes / 2**20:8.1f} MiB")
    print(f"  process, filter.gamma=0.2     {again.seconds:8.2f} s   (the reference for replay)")
    print(
        f"  replay -o, filter.gamma=0.2   {replay_seconds:8.2f} s  "
        f"{again.seconds / replay_seconds:5.2f}x faster (it writes the same grids)"
    )
    print(
        f"  replay, no -o (compare only)  {compare_seconds:8.2f} s  "
        f"{again.seconds / compare_seconds:5.2f}x faster"
    )
    total = sum(summary.stages.values())
    print("  main thread:")
    for stage, seconds in summary.stages.items():
        share = 100 * seconds / total
        print(f"    {stage:<14} {1e3 * seconds / summary.frames:7.2f} ms/frame  {share:5.1f} %")
    print()
    hokuyo = real_bag()
    return {
        **hokuyo,
        "frames_per_second": fps,
        "real_time": real,
        "writer_busy": busy,
        "write_only_s": write_seconds,
        "process_gamma_s": again.seconds,
        "replay_s": replay_seconds,
        "compare_s": compare_seconds,
        **summary.stages,
    }


if __name__ == "__main__":
    main()
