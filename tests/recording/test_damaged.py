"""Damaged recordings: what can still be read is read, the rest is reported.

Each test breaks a small hand-made recording (written with the real libraries) the
way power cuts and bad disks do, then reads it into frames: the frames that the
intact part holds come out, and the reading statistics say what was lost and why.
Files that hold nothing readable are a :class:`RecordingError` naming the file.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from mcap.stream_reader import StreamReader

from evlog.errors import RecordingError
from evlog.measurements import Frame
from evlog.recording import ReadingStats, frames, open_recording
from tests.recording.damage import (
    BagRecord,
    bag_index_pos,
    bag_records,
    chunks,
    drive,
    flip,
    inflating_mcap,
    rewrite,
    summary_start,
    zero,
)
from tests.recording.recordings import write

MCAP_FORMATS = ("mcap", "mcap-ros1")
SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def read(path: Path) -> tuple[list[Frame], ReadingStats]:
    with open_recording(path) as recording:
        stream = frames(recording)
        return list(stream), stream.stats


def stamps(found: list[Frame]) -> list[int]:
    return [frame.stamp_ns for frame in found]


@pytest.fixture(params=MCAP_FORMATS)
def chunked(request: pytest.FixtureRequest, tmp_path: Path) -> Path:
    """The drive as an MCAP file (ros2 or ros1 profile) of many small chunks."""
    return write(tmp_path, request.param, drive(), chunk_size=2048)


def damaged(path: Path, data: bytes) -> Path:
    target = path.with_name(f"damaged-{path.name}")
    target.write_bytes(data)
    return target


def test_an_intact_recording_reports_nothing(chunked: Path) -> None:
    found, stats = read(chunked)
    assert len(found) == 20
    assert (stats.damage, stats.lost, stats.skipped, stats.invalid) == (None, {}, {}, {})
    assert stats.problems == 0


@pytest.mark.parametrize("where", ["crc field", "payload"])
def test_a_chunk_with_a_bad_crc_is_skipped_and_the_next_ones_read(
    chunked: Path, where: str
) -> None:
    whole, _ = read(chunked)
    spans = chunks(chunked)
    assert len(spans) >= 5
    offset, length = spans[len(spans) // 2]
    # chunk record: opcode, length, start, end, uncompressed size (8 bytes each), crc
    at = offset + 1 + 8 + 3 * 8 if where == "crc field" else offset + length // 2
    found, stats = read(damaged(chunked, flip(chunked.read_bytes(), at)))
    assert stats.damage is not None
    assert f"chunk at byte {offset} unreadable" in stats.damage
    assert "skipped" in stats.damage
    assert 0 < len(found) < len(whole)
    assert set(stamps(found)) < set(stamps(whole))
    assert stamps(found)[-1] == stamps(whole)[-1]  # read on after the damaged chunk
    read_scans, listed = stats.lost["/scan"]
    assert (listed, read_scans) == (20, len(found))
    assert stats.problems > 0


def test_a_bad_crc_in_an_uncompressed_chunk_is_caught(tmp_path: Path) -> None:
    path = write(tmp_path, "mcap", drive(), chunk_size=2048, compression="none")
    offset, length = chunks(path)[3]
    found, stats = read(damaged(path, flip(path.read_bytes(), offset + length // 2)))
    assert stats.damage is not None
    assert "CRCValidationError" in stats.damage
    assert 0 < len(found) < 20


def test_an_mcap_truncated_in_the_middle_of_a_chunk(chunked: Path) -> None:
    whole, _ = read(chunked)
    spans = chunks(chunked)
    offset, length = spans[len(spans) // 2]
    cut = offset + length // 2
    found, stats = read(damaged(chunked, chunked.read_bytes()[:cut]))
    assert stats.damage is not None
    assert "no usable summary section or footer" in stats.damage
    assert f"chunk at byte {offset} cut at byte {cut} (" in stats.damage
    assert 0 < len(found) < len(whole)
    assert stamps(found) == stamps(whole)[: len(found)]  # everything before the cut
    assert stats.lost == {}  # without the index, nobody knows how many were lost


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_a_cut_inside_the_only_chunk_keeps_the_messages_before_it(
    tmp_path: Path, compression: str
) -> None:
    # one chunk holds every schema, channel and message: its compressed frame is read
    # as a stream up to the cut (zstd and lz4 give out each block once it is whole)
    path = write(
        tmp_path, "mcap", drive(frames=60, beams=1000, noise=0.01), compression=compression
    )
    ((offset, length),) = chunks(path)
    whole, _ = read(path)
    cut = offset + length * 6 // 10
    found, stats = read(damaged(path, path.read_bytes()[:cut]))
    assert stats.damage is not None
    assert f"chunk at byte {offset} cut at byte {cut} (its first " in stats.damage
    assert 0 < len(found) < len(whole)
    assert stamps(found) == stamps(whole)[: len(found)]
    assert len(found) > len(whole) // 3


def test_a_cut_chunk_followed_by_zeros_keeps_what_precedes_the_zeros(tmp_path: Path) -> None:
    # a power cut with the file's size already grown: the last blocks read as zeros
    path = write(tmp_path, "mcap", drive(frames=60, beams=1000, noise=0.01))
    ((offset, length),) = chunks(path)
    whole, _ = read(path)
    cut = offset + length * 6 // 10
    found, stats = read(damaged(path, path.read_bytes()[:cut] + bytes(1 << 20)))
    assert stats.damage is not None
    assert f"chunk at byte {offset} ends in " in stats.damage
    assert "zero bytes (its first " in stats.damage
    assert 0 < len(found) < len(whole)
    assert stamps(found) == stamps(whole)[: len(found)]


def test_zeros_after_a_cut_are_skipped_at_memory_speed(tmp_path: Path) -> None:
    # 50 MB of zeros: read a record at a time, they cost minutes; found by scanning
    # for the next record that fits, they cost what reading them does. Counted, not
    # timed: the reader reads the zeros in windows, not one record per 9 bytes.
    source = SAMPLES / "corridor.mcap"
    cut = source.stat().st_size // 2
    path = tmp_path / "zeros.mcap"
    path.write_bytes(source.read_bytes()[:cut] + bytes(50_000_000))
    calls = 0
    original = StreamReader.__init__

    def counting(self: StreamReader, *args: Any, **kwargs: Any) -> None:
        nonlocal calls
        calls += 1
        original(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(StreamReader, "__init__", counting)
        with open_recording(path) as recording:
            count = sum(1 for _ in recording.raw_messages())
            damage = recording.damage
    assert count > 0
    assert damage is not None
    assert "that hold no record" in damage
    assert "to the end of the file" in damage
    skipped = int(damage.split("skipped ")[1].split(" ")[0])
    assert skipped < 50_000_000 + cut  # each region counted once, read twice or not
    assert calls < 1000


def test_a_sparse_10_gb_mcap_is_read_in_seconds(tmp_path: Path) -> None:
    # holes read as zeros, and are jumped over (SEEK_DATA): no disk, no 10 GB read
    source = SAMPLES / "corridor.mcap"
    path = tmp_path / "sparse.mcap"
    path.write_bytes(source.read_bytes()[: source.stat().st_size // 2])
    subprocess.run(["truncate", "-s", "10G", str(path)], check=True)
    assert path.stat().st_blocks * 512 < 10 << 20  # sparse
    with open_recording(path) as recording:
        count = sum(1 for _ in recording.raw_messages())
        assert recording.damage is not None
        assert "that hold no record" in recording.damage
    assert count > 0


_READ_ALL = """
import sys
from evlog.errors import RecordingError
from evlog.recording import open_recording
try:
    with open_recording(sys.argv[1]) as recording:
        count = sum(1 for _ in recording.raw_messages())
    print("read", count, recording.damage)
except RecordingError as err:
    print("refused", err)
"""

_PEAK_OF_CHILD = """
import resource, subprocess, sys
done = subprocess.run(sys.argv[1:], capture_output=True, text=True, check=True)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, done.stdout.strip())
"""


def peak_rss_reading(path: Path) -> tuple[int, str]:
    """The peak RSS (bytes) of a fresh process reading every message of ``path``, and
    what it said: measured by the one process that waits for it (getrusage of its
    children), so that no other child of the test's process counts."""
    command = [sys.executable, "-c", _PEAK_OF_CHILD, sys.executable, "-c", _READ_ALL, str(path)]
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    peak, said = done.stdout.split(" ", 1)
    return int(peak) * 1024, said


@pytest.mark.parametrize(
    ("compression", "size", "declared", "framed", "said"),
    [
        ("zstd", 1_500_000_000, 1000, True, "its zstd frame says 1500000000 bytes, the chunk 1000"),
        ("zstd", 1_500_000_000, 1000, False, "it inflates to more than the 1000 bytes it declares"),
        ("zstd", 1_500_000_000, 1_500_000_000, True, "more than a chunk may hold"),
        ("lz4", 300_000_000, 1000, False, "it inflates to more than the 1000 bytes it declares"),
    ],
)  # fmt: skip
def test_a_chunk_that_inflates_without_bound_costs_no_memory(
    tmp_path: Path, compression: str, size: int, declared: int, framed: bool, said: str
) -> None:
    # a 46 KB file whose one zstd chunk inflates to 1.5 GB: sizes are checked before
    # inflating, and inflating is streamed, never past the declared size
    bomb = inflating_mcap(
        tmp_path / "bomb.mcap", size, declared=declared, framed=framed, compression=compression
    )
    baseline, _ = peak_rss_reading(SAMPLES / "paper.mcap")
    peak, what = peak_rss_reading(bomb)
    assert said in what
    assert "bomb.mcap" in what
    assert peak < baseline + (64 << 20), (peak, baseline)


_OPEN_THEN_READ = """
import sys
from evlog.errors import RecordingError
from evlog.recording import open_recording
with open_recording(sys.argv[1]) as recording:
    print("open", flush=True)
    sys.stdin.readline()
    try:
        print("read", sum(1 for _ in recording.raw_messages()))
    except RecordingError as err:
        print("refused", err)
"""


@pytest.mark.parametrize(("fmt", "indexed"), [("ros1", False), ("mcap", False), ("ros1", True)])
def test_a_file_cut_while_it_is_read_is_a_clear_error(
    tmp_path: Path, fmt: str, indexed: bool
) -> None:
    # another process cuts the file between its opening and its reading: the ROS 1
    # salvage read it mapped into memory, and died of SIGBUS; rosbags, reading an
    # indexed bag, took the cut for damage
    source = write(tmp_path, fmt, drive(frames=200, noise=0.01), compression="lz4")
    path = tmp_path / f"cut{source.suffix}"
    size = source.stat().st_size
    path.write_bytes(source.read_bytes()[: size if indexed else size * 9 // 10])
    child = subprocess.Popen(
        [sys.executable, "-c", _OPEN_THEN_READ, str(path)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert child.stdout is not None
    assert child.stdout.readline() == "open\n", child.communicate()
    subprocess.run(["truncate", "-s", "1000", str(path)], check=True)
    out, err = child.communicate("go\n", timeout=120)
    assert child.returncode == 0, (child.returncode, err)
    assert out.startswith(f"refused {path}: the file changed while it was read"), out


@pytest.mark.parametrize("where", ["definition", "name"])
def test_one_damaged_byte_in_the_summarys_copy_of_a_schema_reads_the_data_section(
    chunked: Path, where: str
) -> None:
    # the summary repeats every schema of the data section: its copy is damaged, the
    # data section's is whole (the footer's CRC of the summary says which)
    whole, _ = read(chunked)
    data = chunked.read_bytes()
    name = data.find(b"sensor_msgs/", summary_start(chunked))  # a schema's name, or a type
    assert name > 0
    at = name + 5 if where == "name" else data.find(b"\n", name + 40) + 3
    changed = bytearray(data)
    changed[at] ^= 0x20  # a letter's case: the text stays UTF-8, mcap reads it
    found, stats = read(damaged(chunked, bytes(changed)))
    assert stats.damage is not None
    assert "the summary section is damaged (its CRC does not match)" in stats.damage
    assert stamps(found) == stamps(whole)


@pytest.mark.parametrize(
    ("where", "letter", "what"),
    [
        (b"LaserScan", 5, "schema"),  # its name
        (b"float32[] ranges", 7, "schema"),  # its definition, which then does not parse
        (b"float32 range_max", 14, "schema"),  # its definition: a field of another name
        (b"/scan", 2, "channel"),  # a channel's topic
    ],
)
def test_a_damaged_summary_without_a_crc_is_found_by_the_data_sections_copies(
    chunked: Path, where: bytes, letter: int, what: str
) -> None:
    # written without CRCs (the footer's is 0), the summary's copy of a schema or a
    # channel differs from the data section's, which the messages were written after
    plain = rewrite(chunked, chunked.with_name("plain.mcap"), crcs=False)
    data = plain.read_bytes()
    assert struct.unpack_from("<I", data, len(data) - 8 - 4)[0] == 0  # no summary CRC
    whole, _ = read(plain)
    at = data.find(where, summary_start(plain))
    assert at > 0
    changed = bytearray(data)
    changed[at + letter] ^= 0x20  # a letter's case ('[' to '{'): the text stays UTF-8
    found, stats = read(damaged(plain, bytes(changed)))
    assert stats.damage is not None
    assert stats.damage.startswith(f"the summary section is damaged (its copy of {what} ")
    assert "differs from the data section's; the summary has no CRC), read from the data" in (
        stats.damage
    )
    assert stamps(found) == stamps(whole)
    assert len(found) == 20


def test_a_damaged_data_section_copy_leaves_the_summarys_without_a_crc_standing(
    chunked: Path,
) -> None:
    # the other way round: the data section's copy of the scan's schema no longer
    # parses (in an uncompressed chunk, no CRC), the summary's does, and it is used
    plain = rewrite(chunked, chunked.with_name("plain.mcap"), crcs=False, compression="none")
    whole, _ = read(plain)
    data = plain.read_bytes()
    at = data.find(b"float32[] ranges")
    assert 0 < at < summary_start(plain)
    changed = bytearray(data)
    changed[at + 7] ^= 0x20
    found, stats = read(damaged(plain, bytes(changed)))
    assert stats.damage is None
    assert stamps(found) == stamps(whole)


def test_an_intact_summary_without_a_crc_is_trusted(chunked: Path) -> None:
    plain = rewrite(chunked, chunked.with_name("plain.mcap"), crcs=False)
    found, stats = read(plain)
    assert stats.damage is None
    assert stamps(found) == stamps(read(chunked)[0])


@pytest.mark.parametrize("compression", ["none", "lz4"])
def test_a_ros1_bag_whose_index_copy_of_a_connection_record_is_damaged(
    tmp_path: Path, compression: str
) -> None:
    # each connection record is in its chunk and again in the index at the end; one
    # damaged byte of the index's copy (its conn field) made rosbags give no message
    # of the topic: the chunk infos still count them, and the chunks' copies are read
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression=compression)
    whole, _ = read(path)
    data = path.read_bytes()
    index = bag_index_pos(path)
    copy = data.index(b"topic=/scan", index)
    conn = data.rindex(b"conn=", index, copy) + len(b"conn=")
    found, stats = read(damaged(path, flip(data, conn)))
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert stats.damage.startswith("no usable index (its chunk infos count messages of connection")
    assert "read from the start" in stats.damage


@pytest.mark.parametrize("compression", ["none", "lz4", "bz2"])
def test_a_ros1_bag_whose_index_copy_of_a_definition_does_not_parse_reads_the_chunks(
    tmp_path: Path, compression: str
) -> None:
    # rosbags refuses a bag whose index holds a definition that does not parse; the
    # chunks hold the connection's other copy, whole
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression=compression)
    whole, _ = read(path)
    data = path.read_bytes()
    at = data.index(b"float32[] ranges", bag_index_pos(path))
    changed = bytearray(data)
    changed[at + 7] ^= 0x20  # '[' to '{': the text stays UTF-8, and does not parse
    found, stats = read(damaged(path, bytes(changed)))
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert stats.damage.startswith(
        "no usable index (a message definition of its connection records does not parse), "
        "read from the start; connection "
    )
    assert "('/scan'): 1 of its 2 copies hold a definition that does not parse" in stats.damage
    assert "\n" not in stats.damage


def test_a_ros1_bag_whose_index_copy_of_a_definition_differs_reads_the_chunks(
    tmp_path: Path,
) -> None:
    # a field's name changed in the index's copy: it parses, but its md5sum no longer
    # matches (rosbags checks it), so the chunks' copies are read
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression="lz4")
    whole, _ = read(path)
    data = bytearray(path.read_bytes())
    data[data.index(b"float32 range_max", bag_index_pos(path)) + 14] ^= 0x20
    found, stats = read(damaged(path, bytes(data)))
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert "no usable index (Message type 'sensor_msgs/msg/LaserScan' hash mismatch" in (
        stats.damage
    )


def test_a_ros1_bag_whose_chunk_copy_of_a_definition_does_not_parse_reads_the_index_copy(
    tmp_path: Path,
) -> None:
    # read from the start (its header's index_pos never written: 0), the chunk's copy
    # of the scan's connection comes first and no longer parses; the index's is whole
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression="none")
    whole, _ = read(path)
    data = path.read_bytes()
    index = bag_index_pos(path)
    changed = bytearray(data)
    changed[data.index(b"float32[] ranges") + 7] ^= 0x20
    position = data.index(struct.pack("<Q", index), 13)
    changed[position : position + 8] = bytes(8)
    found, stats = read(damaged(path, bytes(changed)))
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert "no usable index" in stats.damage
    assert "('/scan'): 1 of its 2 copies hold a definition that does not parse" in stats.damage


def test_an_mcap_without_its_summary_section_is_read_whole(chunked: Path) -> None:
    whole, _ = read(chunked)
    found, stats = read(damaged(chunked, chunked.read_bytes()[: summary_start(chunked)]))
    assert stats.damage is not None
    assert "no usable summary section or footer" in stats.damage
    assert stamps(found) == stamps(whole)


def test_an_mcap_written_without_a_summary_is_not_damaged(tmp_path: Path) -> None:
    source = write(tmp_path, "mcap", drive(), chunk_size=2048)
    found, stats = read(rewrite(source, tmp_path / "plain.mcap", summary=False))
    assert stats.damage is None
    assert stamps(found) == stamps(read(source)[0])


def test_a_zeroed_block_in_the_data_section(chunked: Path) -> None:
    offset, length = chunks(chunked)[2]
    found, stats = read(damaged(chunked, zero(chunked.read_bytes(), offset, length)))
    assert stats.damage is not None
    assert f"chunk at byte {offset} unreadable" in stats.damage
    assert 0 < len(found) < 20


@pytest.mark.parametrize("fmt", ["ros2-db3", "ros2-mcap"])
def test_a_bag_folder_without_metadata_yaml(tmp_path: Path, fmt: str) -> None:
    path = write(tmp_path, fmt, drive())
    whole, _ = read(path)
    (path / "metadata.yaml").unlink()
    found, stats = read(path)
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert "no metadata.yaml: read rec." in stats.damage


@pytest.mark.parametrize("fmt", ["ros2-db3", "ros2-mcap"])
@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda text: text[:40] + "\0" + text[41:], "unacceptable character #x0000"),
        (lambda text: text.replace("version: 9", "version: 9999"), "version 9999 not supported"),
        (lambda text: "rosbag2_bagfile_information: [1, 2\n", "Could not load YAML"),
    ],
    ids=["nul-byte", "nonsense-version", "bad-yaml"],
)
def test_a_bag_folder_with_a_damaged_metadata_yaml_reads_its_storage(
    tmp_path: Path, fmt: str, damage: Callable[[str], str], reason: str
) -> None:
    path = write(tmp_path, fmt, drive())
    whole, _ = read(path)
    metadata = path / "metadata.yaml"
    metadata.write_text(damage(metadata.read_text()))
    found, stats = read(path)
    assert stamps(found) == stamps(whole)
    assert stats.damage is not None
    assert stats.damage.startswith("rosbags refused the folder (")
    assert reason in stats.damage
    assert f"): read rec.{fmt}." in stats.damage
    assert "on its own" in stats.damage


def test_a_bag_folder_of_several_storage_files_without_metadata(tmp_path: Path) -> None:
    path = write(tmp_path, "ros2-db3", drive())
    (path / "metadata.yaml").unlink()
    db3 = next(path.glob("*.db3"))
    shutil.copy(db3, path / "second.db3")
    with pytest.raises(RecordingError, match=r"no metadata\.yaml.*rec\.ros2-db3\.db3, second\.db3"):
        open_recording(path)


def test_a_damaged_db3_is_a_clear_error(tmp_path: Path) -> None:
    path = write(tmp_path, "ros2-db3", drive())
    db3 = next(path.glob("*.db3"))
    db3.write_bytes(db3.read_bytes()[: db3.stat().st_size // 2])
    with pytest.raises(RecordingError, match=r"not a readable ROS 2 bag folder.*malformed"):
        open_recording(path)


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_a_truncated_ros1_bag_is_read_up_to_the_cut(tmp_path: Path, compression: str) -> None:
    # its index (at the end) is lost: read from the start, chunk by chunk
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression=compression)
    whole, _ = read(path)
    found, stats = read(damaged(path, path.read_bytes()[: path.stat().st_size * 6 // 10]))
    assert stats.damage is not None
    assert stats.damage.startswith("no usable index (Bag index looks damaged")
    assert "read from the start" in stats.damage
    assert 0 < len(found) < len(whole)
    assert stamps(found) == stamps(whole)[: len(found)]


def test_a_ros1_bag_cut_inside_its_only_chunk_is_a_clear_error(tmp_path: Path) -> None:
    # one compressed chunk holds every connection: nothing is left to read
    path = write(tmp_path, "ros1", drive(), compression="lz4")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(RecordingError, match=r"rec\.bag: not a readable ROS 1 bag"):
        open_recording(path)


def raw(path: Path) -> Counter[tuple[str, int]]:
    """``(topic, log time)`` of every message that can be read from ``path``."""
    with open_recording(path) as recording:
        return Counter((topic, time) for topic, _, time, _ in recording.raw_messages())


def messages_in(records: list[BagRecord], start: int, stop: int) -> Counter[tuple[str, int]]:
    """``(topic, log time)`` of the messages whose bytes meet ``[start, stop)``."""
    return Counter(
        (r.topic, r.log_time_ns)
        for r in records
        if r.op == 2 and r.offset < stop and r.end > start  # op 2: message data
    )


def middle_chunk(records: list[BagRecord]) -> BagRecord:
    chunk_records = [r for r in records if r.op == 5]  # op 5: chunk
    assert len(chunk_records) >= 5
    return chunk_records[len(chunk_records) // 2]


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_a_damaged_chunk_of_an_indexed_ros1_bag_is_read_around(
    tmp_path: Path, compression: str
) -> None:
    # the index is intact, rosbags stops in the damaged chunk: the salvage reads on
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression=compression)
    records = bag_records(path)
    chunk = middle_chunk(records)
    if compression == "none":
        # the header of the chunk's second message: the records after it are whole
        hit = [r for r in records if r.op == 2 and r.chunk == chunk.offset][1]
        at, length = hit.offset, 16
    else:
        at, length = (chunk.offset + chunk.end) // 2, 16  # its compressed data
    whole, _ = read(path)
    bad = damaged(path, zero(path.read_bytes(), at, length))
    lost = messages_in(records, at, at + length)
    assert lost
    assert raw(bad) == raw(path) - lost  # every intact message, once
    found, stats = read(bad)
    assert stats.damage is not None
    assert stats.damage.startswith("damaged after ")
    assert "read on from the records after the damage" in stats.damage
    if compression == "none":
        assert f"skipped {hit.end - at} damaged bytes at byte {at}," in stats.damage
    else:
        assert f"chunk at byte {chunk.offset} damaged (" in stats.damage
    lost_scans = {time for topic, time in lost if topic == "/scan"}
    assert len(found) == len(whole) - len(lost_scans)
    assert stamps(found)[-1] == stamps(whole)[-1]  # read on after the damage


@pytest.mark.parametrize("compression", ["none", "bz2", "lz4"])
def test_a_ros1_bag_without_index_reads_every_whole_record_after_a_zeroed_block(
    tmp_path: Path, compression: str
) -> None:
    # a power cut lost the index, a bad disk block the header of a chunk
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression=compression)
    records = bag_records(path)
    chunk = middle_chunk(records)
    at, length = chunk.offset, 64
    bad = damaged(path, zero(path.read_bytes()[: bag_index_pos(path)], at, length))
    # the next whole record: the first one after the zeroed block (for an uncompressed
    # chunk, one of its own records; else what follows the chunk)
    after = min(r.offset for r in records if r.offset >= at + length)
    lost = messages_in(records, at, at + length)
    assert raw(bad) == raw(path) - lost
    found, stats = read(bad)
    assert stats.damage is not None
    assert stats.damage.startswith("no usable index (Bag index looks damaged")
    skipped = f"skipped {after - at} damaged bytes at byte {at}, read on from the next whole record"
    assert skipped in stats.damage
    whole, _ = read(path)
    assert stamps(found)[-1] == stamps(whole)[-1]


def test_a_ros1_bag_whose_index_lost_a_chunks_message_list_is_read_from_the_start(
    tmp_path: Path,
) -> None:
    # zeroed, the index records after a chunk read as empty lists: rosbags would
    # silently give none of that chunk's messages; the chunk infos still count them
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression="lz4")
    records = bag_records(path)
    chunk = middle_chunk(records)
    following = min(r.offset for r in records if r.op == 5 and r.offset > chunk.offset)
    bad = damaged(path, zero(path.read_bytes(), chunk.end, following - chunk.end))
    assert raw(bad) == raw(path)  # nothing lost: the messages are all there
    with open_recording(bad) as recording:
        assert recording.damage is not None
        assert recording.damage.startswith("no usable index (its index lists ")
        assert "its chunk infos count " in recording.damage
        assert f"damaged bytes at byte {chunk.end}," in recording.damage


def test_a_ros1_bag_index_refused_without_a_reason_gets_one(tmp_path: Path) -> None:
    # rosbags checks an index record's header length with a bare assert
    path = write(tmp_path, "ros1", drive(), chunk_size=2048, compression="lz4")
    first_index = next(r for r in bag_records(path) if r.op == 4)  # op 4: index data
    data = bytearray(path.read_bytes())
    data[first_index.offset] += 1  # its header_len, 47
    found, stats = read(damaged(path, bytes(data)))
    assert stats.damage is not None
    assert stats.damage.startswith(
        "no usable index (rosbags' index check failed: AssertionError), read from the start"
    )
    assert len(found) == 20


@pytest.mark.parametrize("version", [b"1.1", b"1.2"])
def test_a_ros1_bag_of_format_1_is_refused_by_its_version(tmp_path: Path, version: bytes) -> None:
    path = tmp_path / "old.bag"
    path.write_bytes(b"#ROSRECORD V" + version + b"\n" + bytes(range(256)) * 4)
    with pytest.raises(
        RecordingError,
        match=rf"old\.bag: ROS 1 bag format {version.decode()} is not supported \(only 2\.0\)",
    ):
        open_recording(path)


def _png() -> bytes:
    return b"\x89PNG\r\n\x1a\n" + bytes(64)


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("empty.mcap", b"", r"the file is empty \(0 bytes\)"),
        ("empty.bag", b"", "not a readable ROS 1 bag"),
        ("picture.mcap", _png(), "not an MCAP file"),
        ("notes.bag", b"just some notes\n", r"not a ROS 1 bag: it starts with b'just some not"),
        ("bad-magic.bag", b"#RO\xffBAG V2.0\n" + bytes(64), r"starts with b'#RO\\xffBAG V2\.0"),
        ("magic-only.mcap", b"\x89MCAP0\r\n", "not a readable MCAP file"),
        ("cut-header.mcap", b"\x89MCAP0\r\n\x01\x05", "ends at byte 10, inside its header record"),
        ("magic-and-garbage.mcap", b"\x89MCAP0\r\n" + bytes(range(256)) * 4, "MCAP"),
        ("notes.yaml", b"a: 1\n", "unknown recording format '.yaml'"),
    ],
)
def test_files_that_are_no_recording(tmp_path: Path, name: str, content: bytes, match: str) -> None:
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(RecordingError, match=match) as caught:
        open_recording(path)
    assert name in str(caught.value)


@pytest.mark.parametrize(
    ("files", "match"),
    [
        ({}, r"no metadata\.yaml, and no \.db3 or \.mcap file"),
        ({"metadata.yaml": b""}, "not a readable ROS 2 bag folder"),
        ({"metadata.yaml": b"rosbag2_bagfile_information: 3\n"}, "not a readable ROS 2 bag"),
        ({"rec.db3": b""}, "not a readable ROS 2 bag folder"),
        ({"rec.mcap": b""}, r"the file is empty \(0 bytes\)"),
    ],
)
def test_folders_that_are_no_bag(tmp_path: Path, files: dict[str, bytes], match: str) -> None:
    folder = tmp_path / "bag"
    folder.mkdir()
    for name, content in files.items():
        (folder / name).write_bytes(content)
    with pytest.raises(RecordingError, match=match):
        open_recording(folder)


@pytest.mark.parametrize("fmt", MCAP_FORMATS)
def test_an_undecodable_message_is_counted_and_skipped(tmp_path: Path, fmt: str) -> None:
    source = write(tmp_path, fmt, drive())
    cut = rewrite(
        source,
        tmp_path / "cut.mcap",
        lambda topic, index, data: data[:30] if topic == "/scan" and index in {4, 9} else data,
    )
    found, stats = read(cut)
    assert stats.invalid == {("/scan", "message does not decode"): 2}
    assert len(found) == 18
    assert stats.messages["/scan"] == 20
    assert stats.damage is None  # the file itself is intact


@pytest.mark.parametrize(
    "name", ["paper.mcap", "paper.bag", "paper_ros2", "corridor.mcap", "occlusion.mcap",
             "depth_camera.mcap"],
)  # fmt: skip
def test_the_intact_samples_report_no_damage(name: str) -> None:
    # guards against false alarms: every chunk of an intact file is read (depth images
    # and grids compress a thousandfold; such a chunk is no damage)
    with open_recording(SAMPLES / name) as recording:
        for _ in recording.raw_messages():
            pass
        assert recording.damage is None
        assert all(info.count > 0 for info in recording.topics.values())
