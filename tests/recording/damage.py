"""Damaged recordings for the robustness tests: a small drive, and ways to break files.

:func:`drive` is a robot recording with every role (depth, people, sound, TF, a
map) over ``frames`` scans 0.1 s apart; written with small chunks, an MCAP file of
it has many chunks to damage one of. The damage helpers work on bytes, as a power
cut or a bad disk would; :func:`bag_records` says where each record of an intact
ROS 1 bag lies, so that a test knows what a damage costs.
"""

from __future__ import annotations

import bz2
import math
import struct
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import lz4.frame
import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Header, Message, Schema
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from tests.recording.recordings import (
    SEC,
    Spec,
    detections_3d,
    occupancy_grid,
    scan,
    ssl,
    tf,
    transform,
)

MS = SEC // 1000
SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"
PEOPLE = "vision_msgs/msg/Detection3DArray"
SSL = "odas_ros_msgs/msg/OdasSslArrayStamped"
MAP = "nav_msgs/msg/OccupancyGrid"


def drive(frames: int = 20, beams: int = 60, *, noise: float = 0.0) -> list[Spec]:
    """A robot driving along x at 0.5 m/s in a 4 x 4 m room, a scan every 0.1 s.

    ``noise``: the ranges' uniform noise in metres (seeded), so that scans differ and
    compress as real ones do, a chunk's blocks each holding some of them.
    """
    rng = np.random.default_rng(7)
    specs = [
        Spec("/tf_static", TF, 0, tf(transform(0, "base_link", "laser", 0.2, 0.0, 0.0))),
        Spec("/map", MAP, 0, occupancy_grid(0, "map", np.zeros((20, 20)), 0.2, (-2.0, -2.0))),
    ]
    for i in range(frames + 2):
        t = i * 100 * MS
        specs.append(
            Spec("/tf", TF, t, tf(transform(t, "map", "base_link", -1.0 + t / SEC / 2, 0, 0)))
        )
    angles = np.linspace(-math.pi / 2, math.pi / 2, beams)
    for i in range(1, frames + 1):
        t = i * 100 * MS + 5 * MS
        ranges = (1.5 + 0.2 * np.cos(angles * 3) + rng.uniform(0, noise, beams)).tolist()
        specs.append(
            Spec(
                "/scan",
                SCAN,
                t + MS,
                scan(t, "laser", ranges, -math.pi / 2, math.pi / (beams - 1), 0.1, 5.0),
            )
        )
        specs.append(Spec("/people", PEOPLE, t + 2 * MS, detections_3d(t, "laser", [(1.0, 0.2)])))
        specs.append(Spec("/ssl", SSL, t + 3 * MS, ssl(t, "laser", [(1.0, 0.1, 0.0, 0.5)])))
    return specs


def chunks(path: Path) -> list[tuple[int, int]]:
    """``(offset, length)`` of every chunk record of an MCAP file, in file order."""
    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    return sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)


def summary_start(path: Path) -> int:
    """Where an MCAP file's summary section starts (its footer says)."""
    data = path.read_bytes()
    # footer: opcode, length, summary_start, summary_offset_start, summary_crc; magic
    start = int(struct.unpack_from("<Q", data, len(data) - 8 - 20)[0])
    assert 0 < start < len(data)
    return start


def flip(data: bytes, offset: int) -> bytes:
    """``data`` with the byte at ``offset`` inverted."""
    damaged = bytearray(data)
    damaged[offset] ^= 0xFF
    return bytes(damaged)


def zero(data: bytes, offset: int, length: int) -> bytes:
    """``data`` with ``length`` bytes from ``offset`` zeroed (a bad disk block)."""
    damaged = bytearray(data)
    damaged[offset : offset + length] = bytes(min(length, len(data) - offset))
    return bytes(damaged)


def rewrite(
    source: Path,
    target: Path,
    change: Callable[[str, int, bytes], bytes] = lambda topic, index, data: data,
    *,
    summary: bool = True,
    crcs: bool = True,
    compression: str = "zstd",
) -> Path:
    """Copy an MCAP file message by message, ``change(topic, index on topic, data)``.

    ``summary=False`` writes no summary section (a valid file, only less handy);
    ``crcs=False`` writes no CRC (0 in the footer and the chunks: valid, as some
    writers do); ``compression``: the chunks' (``zstd``, ``lz4``, ``none``).
    """
    counts: dict[str, int] = {}
    with source.open("rb") as inp, target.open("wb") as out:
        reader = make_reader(inp)
        options = (
            {}
            if summary
            else {
                "index_types": IndexType.NONE,
                "repeat_channels": False,
                "repeat_schemas": False,
                "use_statistics": False,
                "use_summary_offsets": False,
            }
        )
        writer = McapWriter(
            out,
            chunk_size=2048,
            compression=CompressionType[compression.upper()],
            enable_crcs=crcs,
            **options,  # type: ignore[arg-type]
        )
        writer.start(profile=reader.get_header().profile)
        ids: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages():
            if channel.id not in ids:
                assert schema is not None
                schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_id
                )
            index = counts.get(channel.topic, 0)
            counts[channel.topic] = index + 1
            data = change(channel.topic, index, message.data)
            writer.add_message(ids[channel.id], message.log_time, data, message.log_time)
        writer.finish()  # type: ignore[no-untyped-call]  # mcap's Writer.finish is unannotated
    return target


class BagRecord(NamedTuple):
    """One record of an intact ROS 1 bag, as :func:`bag_records` lists it."""

    offset: int
    """Where the record starts in the file; for a record inside a compressed chunk,
    where the chunk starts."""
    end: int
    """Where it ends (for a record inside a compressed chunk, where the chunk ends)."""
    op: int
    topic: str
    """A message's or connection's topic, else ``""``."""
    log_time_ns: int
    """A message's log time, else 0."""
    chunk: int
    """The offset of the chunk holding the record, or -1 at the top level."""


def _fields(data: bytes) -> dict[str, bytes]:
    fields = {}
    at = 0
    while at < len(data):
        (length,) = struct.unpack_from("<I", data, at)
        name, _, value = data[at + 4 : at + 4 + length].partition(b"=")
        fields[name.decode()] = value
        at += 4 + length
    return fields


def _walk(data: bytes, start: int, end: int) -> list[tuple[int, int, dict[str, bytes], bytes]]:
    """``(offset, end, header fields, data)`` of the records in ``data[start:end]``."""
    out = []
    at = start
    while at < end:
        (length,) = struct.unpack_from("<I", data, at)
        fields = _fields(data[at + 4 : at + 4 + length])
        (size,) = struct.unpack_from("<I", data, at + 4 + length)
        begin = at + 8 + length
        out.append((at, begin + size, fields, data[begin : begin + size]))
        at = begin + size
    return out


def bag_records(path: Path) -> list[BagRecord]:
    """Every record of an intact ROS 1 bag (format 2.0), chunks opened, in file order.

    Written for the tests from the format's description, apart from evlog's reader,
    so that the tests can say which bytes each message depends on.
    """
    data = path.read_bytes()
    assert data.startswith(b"#ROSBAG V2.0\n")
    topics: dict[bytes, str] = {}
    out: list[BagRecord] = []

    def add(offset: int, end: int, fields: dict[str, bytes], chunk: int) -> None:
        op = fields["op"][0]
        if op == 7:
            topics[fields["conn"]] = fields["topic"].decode()
        topic = topics.get(fields.get("conn", b""), "") if op in {2, 7} else ""
        time = 0
        if op == 2:
            sec, nsec = struct.unpack("<II", fields["time"])
            time = sec * SEC + nsec
        out.append(BagRecord(offset, end, op, topic, time, chunk))

    for offset, end, fields, content in _walk(data, 13, len(data)):
        add(offset, end, fields, -1)
        if fields["op"][0] != 5:
            continue
        compression = fields["compression"]
        if compression == b"none":
            begin = end - len(content)
            for inner, inner_end, inner_fields, _ in _walk(data, begin, end):
                add(inner, inner_end, inner_fields, offset)
            continue
        plain = bz2.decompress(content) if compression == b"bz2" else lz4.frame.decompress(content)
        for _, _, inner_fields, _ in _walk(plain, 0, len(plain)):
            add(offset, end, inner_fields, offset)
    return out


def bag_index_pos(path: Path) -> int:
    """Where a ROS 1 bag's index section starts (its bag header record says)."""
    data = path.read_bytes()
    ((_, _, fields, _),) = _walk(data, 13, 13 + 4 + struct.unpack_from("<I", data, 13)[0] + 4)[:1]
    return int(struct.unpack("<Q", fields["index_pos"])[0])


def inflating_mcap(
    path: Path, size: int, *, declared: int, framed: bool, compression: str = "zstd"
) -> Path:
    """An MCAP file of one chunk whose records inflate to ``size`` bytes (a zip bomb).

    The chunk holds a schema, a channel and a message, then zeros to ``size``; it
    declares ``declared`` bytes uncompressed, and its compression frame gives ``size``
    when ``framed``. The file has no summary (so nothing but the chunk tells its size).
    Compressed a piece at a time: writing it costs no memory.
    """
    records = RecordBuilder()
    Schema(id=1, name="std_msgs/msg/String", encoding="ros2msg", data=b"string data").write(records)
    Channel(id=1, schema_id=1, topic="/chatter", message_encoding="cdr", metadata={}).write(records)
    Message(channel_id=1, sequence=0, log_time=1, publish_time=1, data=bytes(12)).write(records)
    head = records.end()  # type: ignore[no-untyped-call]  # mcap's RecordBuilder.end
    piece = bytes(1 << 20)
    if compression == "zstd":
        compressor = zstandard.ZstdCompressor().compressobj(size=size if framed else -1)
        out = [compressor.compress(head)]
        out += [
            compressor.compress(piece[: min(len(piece), size - at)])
            for at in range(len(head), size, len(piece))
        ]
        out.append(compressor.flush())
    else:
        lz4_compressor = lz4.frame.LZ4FrameCompressor()
        out = [lz4_compressor.begin(size if framed else 0), lz4_compressor.compress(head)]
        out += [
            lz4_compressor.compress(piece[: min(len(piece), size - at)])
            for at in range(len(head), size, len(piece))
        ]
        out.append(lz4_compressor.flush())
    data = b"".join(out)
    builder = RecordBuilder()
    Header(profile="ros2", library="evlog tests").write(builder)
    Chunk(
        compression=compression,
        data=data,
        message_end_time=1,
        message_start_time=1,
        uncompressed_crc=0,
        uncompressed_size=declared,
    ).write(builder)
    DataEnd(data_section_crc=0).write(builder)
    content = builder.end()  # type: ignore[no-untyped-call]  # mcap's RecordBuilder.end
    path.write_bytes(b"\x89MCAP0\r\n" + content + b"\x89MCAP0\r\n")
    return path
