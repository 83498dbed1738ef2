"""``evlog process`` end to end: the corridor sample, then a real Hokuyo log, with defaults.

For each recording: frames per second and times real time; the CPU time of each
thread; each stage of the main thread in wall and CPU time (read, sensor grids,
fusion, filter, write: packing the grids, handing them over to the writer thread
and waiting for it); the writer thread's CPU time, of it zstd and CRC-32. Then
each figure against references timed in the same run, on the same messages, as
ratios:

- reading the same recording into frames and nothing else;
- serializing and writing the run's output messages with rosbags and mcap alone
  (one thread, mcap's stock writer: zlib's CRC-32 and zstd at its default level 3,
  with :mod:`evlog.output.chunk_codec`'s stand-ins taken out of ``mcap.writer`` while
  it runs);
- compressing the run's chunks at the run's zstd level and taking their CRC-32,
  nothing else: the floor of the writer thread;
- a memcpy of the output's uncompressed payload: the floor of any step that
  touches every byte once.

All references cover every frame of the run and are compared per frame. On corridor
(600 frames of 400 x 400 cells) the replay is timed too, against processing it again.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Final, cast

import mcap.writer
import numpy as np
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from evlog.allocator import keep_large_buffers
from evlog.config import load_config
from evlog.output import chunk_codec
from evlog.output.output_params import OutputParams
from evlog.pipeline import RunSummary, process_recording
from evlog.recording.frames import frames
from evlog.recording.reader import open_recording
from evlog.ros.typestore import ros2_msgdef, ros2_typestore
from evlog.run_replay import replay

CORRIDOR = Path(__file__).resolve().parents[1] / "sample_data" / "corridor.mcap"
HOKUYO = Path(__file__).resolve().parents[2] / "shared" / "real" / "corridor_odom_hokuyo.bag"
"""A real ROS 1 log: 726 beams over 255 degrees at 40 Hz, 30 m (``../shared/real``),
processed with every default (its grid chosen by evlog from the trajectory)."""
LEG_BENCHMARK = HOKUYO.parent / "leg_benchmark_moving.bag"
"""A real robot among people, 116 s, whose grid (1076 x 1165 cells from its trajectory)
is over ``output.every: auto``'s budget: timed only with ``EVLOG_BENCH_LEG=1`` (minutes)."""
LEG_VARIANTS: Final = {
    "defaults (windows, output.every auto)": [],
    "windows, output.every=1": ["output.every=1"],
    "whole grids, output.every auto": ["output.windows=false"],
    "whole grids, output.every=1 (as before both)": ["output.windows=false", "output.every=1"],
}
"""The leg benchmark's runs: with and without each part of what made its output follow
the observed area (docs/outputs.md, "Windows" and "output.every")."""
BATCH_FRAMES = 50
"""Frames whose messages the writing reference decodes at a time (a corridor frame is
8.5 MB): memory stays bounded, and every frame of the run is written."""


def read_only(path: Path) -> tuple[int, float]:
    """Frames and CPU seconds of reading ``path`` into frames, nothing more."""
    config = load_config()
    start = time.thread_time()
    with open_recording(path) as recording:
        count = sum(1 for _ in frames(recording, config.recording))
    return count, time.thread_time() - start


def _batches(run: Path, frames_per_batch: int) -> Iterator[list[tuple[str, str, bytes, int]]]:
    """``(topic, schema, data, log_time)`` of the run's messages, ``frames_per_batch`` frames
    at a time (the messages of one frame share its stamp)."""
    batch: list[tuple[str, str, bytes, int]] = []
    stamps: set[int] = set()
    with run.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            assert schema is not None
            if message.log_time not in stamps and len(stamps) == frames_per_batch:
                yield batch
                batch, stamps = [], set()
            stamps.add(message.log_time)
            batch.append((channel.topic, schema.name, message.data, message.log_time))
    if batch:
        yield batch


def write_only(run: Path, scratch: Path) -> tuple[float, float]:
    """CPU seconds to serialize and write ``run``'s messages with rosbags and mcap alone.

    The same topics, schemas, chunk size and compression as evlog uses (at mcap's default
    level), on one thread, from messages decoded beforehand (:data:`BATCH_FRAMES` frames
    at a time, untimed): what the output costs with no evlog computation at all. Also
    returns the CPU seconds of a memcpy of the same messages' serialized payload. (CPU
    time of this one thread: the host's other load stretches wall times, not these.)
    """
    with _stock_mcap_writer():
        return _write_only(run, scratch)


@contextlib.contextmanager
def _stock_mcap_writer() -> Iterator[None]:
    """``mcap.writer`` as released, for the reference: zlib's CRC-32 and zstandard's own.

    evlog's chunk codec installs its stand-ins in ``mcap.writer``'s globals for the whole
    process (:func:`evlog.output.chunk_codec.install`); the reference must not use them.
    """
    names = vars(mcap.writer)
    kept = {name: names[name] for name in ("zlib", "zstandard")}
    names.update(zlib=zlib, zstandard=zstandard)
    try:
        yield
    finally:
        names.update(kept)


def _write_only(run: Path, scratch: Path) -> tuple[float, float]:
    typestore = ros2_typestore()
    params = OutputParams()
    schemas: dict[str, int] = {}
    channels: dict[str, int] = {}
    write_seconds = memcpy_seconds = 0.0
    target = np.empty(0, np.uint8)
    with (scratch / "rewritten.mcap").open("wb") as out:
        writer = Writer(out, chunk_size=params.chunk_size, compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="bench")
        for batch in _batches(run, BATCH_FRAMES):
            decoded = [
                (topic, typename, typestore.deserialize_cdr(data, typename), stamp)
                for topic, typename, data, stamp in batch
            ]
            start = time.thread_time()
            for topic, typename, message, stamp in decoded:
                if typename not in schemas:
                    schemas[typename] = writer.register_schema(
                        typename, "ros2msg", ros2_msgdef(typename).encode()
                    )
                if topic not in channels:
                    channels[topic] = writer.register_channel(topic, "cdr", schemas[typename])
                # mcap takes any buffer (its annotation says bytes)
                data = cast(bytes, typestore.serialize_cdr(message, typename))
                writer.add_message(channels[topic], log_time=stamp, data=data, publish_time=stamp)
            write_seconds += time.thread_time() - start
            payload = [np.frombuffer(data, np.uint8) for _, _, data, _ in batch]
            if len(target) < max(len(part) for part in payload):
                target = np.empty(max(len(part) for part in payload), np.uint8)
            start = time.thread_time()
            for part in payload:
                target[: len(part)] = part
            memcpy_seconds += time.thread_time() - start
        start = time.thread_time()
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated
        write_seconds += time.thread_time() - start
    return write_seconds, memcpy_seconds


def codec_only(run: Path, level: int) -> tuple[float, float]:
    """CPU seconds of compressing the run's chunks at zstd ``level``, and of their CRC-32."""
    compressor = zstandard.ZstdCompressor(level=level)
    decompressor = zstandard.ZstdDecompressor()
    zstd_seconds = crc_seconds = 0.0
    with run.open("rb") as stream:
        for record in StreamReader(stream, emit_chunks=True).records:
            if not isinstance(record, Chunk):
                continue
            raw = decompressor.decompress(record.data)
            start = time.thread_time()
            compressor.compress(raw)
            middle = time.thread_time()
            chunk_codec.crc32(raw)
            zstd_seconds += middle - start
            crc_seconds += time.thread_time() - middle
    return zstd_seconds, crc_seconds


def _ms(seconds: float, frames_done: int) -> float:
    return 1e3 * seconds / frames_done


def report(path: Path, summary: RunSummary, read_seconds: float, scratch: Path) -> dict[str, float]:
    """Print one run's figures against the references; return the figures."""
    n = summary.frames
    level = OutputParams().zstd_level
    write_seconds, memcpy_seconds = write_only(summary.output, scratch)
    write_ref, memcpy_ref = write_seconds / n, memcpy_seconds / n
    zstd_ref, crc_ref = codec_only(summary.output, level)
    wall = summary.seconds / n
    main_cpu = sum(summary.stages_cpu.values())
    writer = summary.writer_cpu
    real = summary.recording_seconds / summary.seconds
    print(f"process {path.name}: {n} frames, defaults")
    print(f"  {'; '.join(summary.grid_notes)}")
    print(
        f"  evlog process       {summary.seconds:7.2f} s  {n / summary.seconds:6.1f} frames/s"
        f"  {real:5.1f}x real time  output {summary.output_bytes / 2**20:.1f} MiB"
    )
    cores = (main_cpu + writer["total"]) / summary.seconds
    print(
        f"  CPU time            main {main_cpu:6.2f} s  writer {writer['total']:6.2f} s"
        f"  = {cores:.2f} of the 2 cores busy; writer busy {summary.writer_busy:6.2f} s wall"
    )
    both = (main_cpu + writer["total"]) / n
    # neither thread runs faster than its own CPU time, nor both faster than 2 cores
    floor = max(both / 2, main_cpu / n, writer["total"] / n)
    print(
        f"  per frame: wall {1e3 * wall:.2f} ms; CPU main {_ms(main_cpu, n):.2f} ms + writer "
        f"{_ms(writer['total'], n):.2f} ms = {1e3 * both:.2f} ms; with 2 cores of its own the "
        f"wall is at least {1e3 * floor:.2f} ms ({summary.recording_seconds / (floor * n):.1f}x "
        "real time)"
    )
    print("  references, this run, one thread's CPU   ms/frame   both threads / ref, thread / ref")
    references = {
        "reading frames only": (read_seconds / n, main_cpu / n, "main"),
        "rosbags + mcap writing only": (write_ref, writer["total"] / n, "writer"),
        f"zstd {level} + CRC-32 of its chunks only": (
            (zstd_ref + crc_ref) / n,
            writer["total"] / n,
            "writer",
        ),
        "memcpy of its payload": (memcpy_ref, writer["total"] / n, "writer"),
    }
    for name, (seconds, thread, which) in references.items():
        print(
            f"    {name:<38} {1e3 * seconds:8.2f}   {both / seconds:8.1f}x"
            f"   {which} {thread / seconds:5.1f}x"
        )
    print("  main thread, ms/frame      wall     CPU   (wall - CPU: waiting for the writer,")
    print("                                             the GIL or a core)")
    for stage, seconds in summary.stages.items():
        cpu = summary.stages_cpu[stage]
        print(f"    {stage:<20} {_ms(seconds, n):8.2f} {_ms(cpu, n):7.2f}")
    print(f"    {'total':<20} {_ms(sum(summary.stages.values()), n):8.2f} {_ms(main_cpu, n):7.2f}")
    rest = writer["total"] - writer["zstd"] - writer["crc32"]
    print("  writer thread, CPU ms/frame")
    zstd, crc = _ms(writer["zstd"], n), _ms(writer["crc32"], n)
    print(f"    zstd level {level:<9} {zstd:8.2f}   (alone: {_ms(zstd_ref, n):.2f})")
    print(f"    CRC-32 (ISA-L)       {crc:8.2f}   (alone: {_ms(crc_ref, n):.2f})")
    print(f"    the rest             {_ms(rest, n):8.2f}   (mcap's Python and its copy of each")
    print("                                    message, small messages' CDR, file writes)")
    print(f"    total                {_ms(writer['total'], n):8.2f}")
    return {
        "real_time": real,
        "floor_real_time": summary.recording_seconds / (floor * n),
        "wall_ms": 1e3 * wall,
        "main_cpu_ms": _ms(main_cpu, n),
        "writer_cpu_ms": _ms(writer["total"], n),
        "write_ref_ms": 1e3 * write_ref,
        "codec_ref_ms": _ms(zstd_ref + crc_ref, n),
        "memcpy_ref_ms": 1e3 * memcpy_ref,
    }


def one(path: Path, scratch: Path) -> dict[str, float]:
    """Process ``path`` with defaults and report it against the references."""
    _, read_seconds = read_only(path)
    summary = process_recording(path, scratch / f"{path.stem}.run.mcap", load_config())
    return report(path, summary, read_seconds, scratch)


def replays(path: Path, scratch: Path) -> dict[str, float]:
    """Replay of ``path``'s run, with and without writing, against processing it again."""
    run = scratch / f"{path.stem}.run.mcap"
    again = process_recording(
        path, scratch / "p02.mcap", load_config(overrides=["filter.gamma=0.2"])
    )
    start = time.perf_counter()
    replay(run, scratch / "g02.mcap", overrides=["filter.gamma=0.2"])
    replay_seconds = time.perf_counter() - start
    start = time.perf_counter()
    replay(run, None, overrides=["filter.gamma=0.2"])
    compare_seconds = time.perf_counter() - start
    print(f"  process, filter.gamma=0.2     {again.seconds:8.2f} s   (the reference for replay)")
    print(
        f"  replay -o, filter.gamma=0.2   {replay_seconds:8.2f} s  "
        f"{again.seconds / replay_seconds:5.2f}x faster (it writes the same grids)"
    )
    print(
        f"  replay, no -o (compare only)  {compare_seconds:8.2f} s  "
        f"{again.seconds / compare_seconds:5.2f}x faster"
    )
    return {"replay_s": replay_seconds, "compare_s": compare_seconds}


def leg_benchmark(scratch: Path, variants: dict[str, list[str]] = LEG_VARIANTS) -> dict[str, float]:
    """The leg benchmark with no option and without each part: wall, x real time, MiB."""
    print(f"process {LEG_BENCHMARK.name}, one run each, in turn")
    figures: dict[str, float] = {}
    for index, (name, settings) in enumerate(variants.items()):
        target = scratch / f"leg{index}.mcap"
        summary = process_recording(LEG_BENCHMARK, target, load_config(overrides=settings))
        real = summary.recording_seconds / summary.seconds
        mib = summary.output_bytes / 2**20
        busy = 100 * summary.writer_busy / summary.seconds
        print(
            f"  {name:<46} {summary.seconds:7.1f} s {real:5.1f}x real time {mib:7.1f} MiB"
            f"  writer busy {busy:3.0f} %  grids {summary.written}"
        )
        figures |= {f"leg{index}_s": summary.seconds, f"leg{index}_mib": mib}
        target.unlink()
    return figures


def main(path: Path = CORRIDOR) -> dict[str, float]:
    """Measure and print; return the figures."""
    keep_large_buffers()  # as the evlog command does, for the references too
    print(f"host load (1, 5, 15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    figures: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as name:
        scratch = Path(name)
        figures |= one(path, scratch)
        figures |= replays(path, scratch)
        (scratch / f"{path.stem}.run.mcap").unlink()
        print()
        if HOKUYO.exists():
            hokuyo = one(HOKUYO, scratch)
            figures |= {f"hokuyo_{key}": value for key, value in hokuyo.items()}
        else:
            print(f"process {HOKUYO.name}: skipped, {HOKUYO.parent} is absent")
        if LEG_BENCHMARK.exists() and os.environ.get("EVLOG_BENCH_LEG") == "1":
            print()
            figures |= leg_benchmark(scratch)
        else:
            print(f"process {LEG_BENCHMARK.name}: skipped (EVLOG_BENCH_LEG=1 times it)")
    print(f"host load (1, 5, 15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return figures


if __name__ == "__main__":
    main()
