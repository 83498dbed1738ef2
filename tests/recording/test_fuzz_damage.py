"""Fuzzing the readers with random byte damage to real recordings.

The sample recordings (``sample_data/``), many-chunk drives, an MCAP without CRCs,
a one-chunk MCAP (cuts in its zstd frame) and a ROS 2 bag folder (its storage or
its ``metadata.yaml``) are truncated, have bytes flipped, runs of bytes zeroed or
overwritten, a copy of a message definition changed, at random; the
damaged copy is opened, summarized (``evlog info``) and read into frames. Either
that works, or it raises evlog's own error (:class:`EvlogError`): never anything
else, never a hang. Both outcomes are counted, and each must happen: a run in which
every example failed to open, or none did, would show nothing about the other.
"""

from __future__ import annotations

import itertools
import re
import shutil
import tempfile
from collections import Counter
from functools import cache
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from evlog.errors import EvlogError
from evlog.recording import frames, open_recording, summarize
from tests.fuzzing import LONG, budget
from tests.recording.damage import drive, rewrite
from tests.recording.recordings import write

pytestmark = [pytest.mark.fuzz, pytest.mark.filterwarnings("error::RuntimeWarning")]

SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


@cache
def _drives() -> dict[str, bytes]:
    """The drive as many-chunk files: MCAP (ros2, ros1 profiles; zstd, lz4, none) and
    ROS 1 bags (bz2, lz4, none)."""
    folder = Path(tempfile.mkdtemp(prefix="evlog-fuzz-"))
    try:
        out = {}
        drives = (
            ("mcap", "zstd"),
            ("mcap-ros1", "lz4"),
            ("mcap", "none"),
            ("ros1", "bz2"),
            ("ros1", "lz4"),
            ("ros1", "none"),
        )
        for fmt, compression in drives:
            path = write(folder, fmt, drive(frames=8, beams=20), chunk_size=1024,
                         compression=compression, name=compression)  # fmt: skip
            out[f"drive-{fmt}-{compression}{path.suffix}"] = path.read_bytes()
        # written without CRCs, uncompressed: the summary's copies of schemas and
        # channels are checked against the data section's, both in plain bytes
        path = write(folder, "mcap", drive(frames=8, beams=20), name="crc")
        plain = rewrite(path, folder / "no-crc.mcap", crcs=False, compression="none")
        out["drive-mcap-no-crc-none.mcap"] = plain.read_bytes()
        # one chunk of many zstd blocks: a cut inside it is inflated as a stream
        path = write(folder, "mcap", drive(frames=30, beams=400, noise=0.01), name="one")
        out["drive-mcap-one-chunk.mcap"] = path.read_bytes()
        return out
    finally:
        shutil.rmtree(folder)


@cache
def _bag_folder() -> dict[str, bytes]:
    """The drive as a ROS 2 bag folder: its files' names and bytes."""
    folder = Path(tempfile.mkdtemp(prefix="evlog-fuzz-"))
    try:
        path = write(folder, "ros2-db3", drive(frames=8, beams=20), name="bag")
        return {p.name: p.read_bytes() for p in path.iterdir()}
    finally:
        shutil.rmtree(folder)


def _folder_files(name: str) -> dict[str, bytes]:
    if name == "drive-ros2-db3":
        return _bag_folder()
    return {p.name: p.read_bytes() for p in (SAMPLES / name).iterdir()}


FOLDERS = ("drive-ros2-db3", "paper_ros2")


def sources() -> list[str]:
    """The recordings to damage: the drives, and with ``make fuzz`` the samples too."""
    names = [*sorted(_drives()), "drive-ros2-db3"]
    if LONG:
        names += ["paper.mcap", "paper.bag", "paper_ros2", "depth_camera.mcap"]
    return names


def _original(name: str, target: str) -> bytes:
    if name in FOLDERS:
        files = _folder_files(name)
        return (
            files[next(n for n in files if n.endswith(".db3"))]
            if target == "storage"
            else (files["metadata.yaml"])
        )
    if name in _drives():
        return _drives()[name]
    return (SAMPLES / name).read_bytes()


@st.composite
def damage(draw: st.DrawFn, size: int) -> list[tuple[str, int, int]]:
    """1 to 3 operations ``(kind, offset, length)`` on a file of ``size`` bytes."""
    ops = []
    for _ in range(draw(st.integers(1, 3))):
        kinds = ["truncate", "flip", "case", "definition", "zero", "garbage", "duplicate"]
        kind = draw(st.sampled_from(kinds))
        offset = draw(st.integers(0, max(size - 1, 0)))
        length = draw(st.one_of(st.integers(1, 8), st.integers(1, 4096)))
        ops.append((kind, offset, length))
    return ops


def damaged(data: bytes, ops: list[tuple[str, int, int]], seed: int) -> bytes:
    out = bytearray(data)
    for kind, where, length in ops:
        offset = min(where, max(len(out) - 1, 0))
        if kind == "truncate":
            del out[offset:]
        elif kind == "flip":
            for i in range(offset, min(offset + length, len(out)), max(1, length // 8)):
                out[i] ^= 0xFF
        elif kind == "case":  # a letter's case: text stays text (a name, a YAML key)
            out[offset] ^= 0x20
        elif kind == "definition":
            # a letter's case in one copy of a message definition (an MCAP summary's or
            # data section's, a ROS 1 bag's chunk's or index's): it may no longer parse
            copies = [m.start() for m in re.finditer(rb"float32(\[\])? \w", out)]
            if copies:
                out[copies[where % len(copies)] + length % 9] ^= 0x20
        elif kind == "zero":
            out[offset : offset + length] = bytes(len(out[offset : offset + length]))
        elif kind == "garbage":
            out[offset : offset + length] = bytes((seed + 31 * i) % 256 for i in range(length))
        else:  # a block written twice (a bad copy)
            out[offset:offset] = out[offset : offset + length]
    return bytes(out)


def read_everything(path: Path) -> int:
    """What evlog does with a recording: open, summarize, read all frames; how many."""
    summarize(path)
    with open_recording(path) as recording:
        stream = frames(recording)
        found = list(stream)
        stats = stream.stats
    # frames come in stamp order, damage or not, and the statistics count them all
    assert all(a.stamp_ns <= b.stamp_ns for a, b in itertools.pairwise(found))
    assert stats.frames == len(found)
    return len(found)


def test_damaged_files_read_or_raise_evlogs_errors() -> None:
    outcomes: Counter[str] = Counter()

    @budget(quick=20)
    @given(
        data=st.data(),
        name=st.sampled_from(sources()),
        seed=st.integers(0, 255),
        target=st.sampled_from(["storage", "metadata.yaml"]),
    )
    def damaged_file(data: st.DataObject, name: str, seed: int, target: str) -> None:
        original = _original(name, target)
        ops = data.draw(damage(len(original)))
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / name
            if name in FOLDERS:
                # the storage damaged, or the metadata.yaml beside it
                path.mkdir()
                for file, content in _folder_files(name).items():
                    hit = file == "metadata.yaml" if target != "storage" else file.endswith(".db3")
                    (path / file).write_bytes(damaged(content, ops, seed) if hit else content)
            else:
                path.write_bytes(damaged(original, ops, seed))
            try:
                found = read_everything(path)
            except EvlogError:
                outcomes["evlog's error"] += 1
                return
            outcomes["frames" if found else "no frame"] += 1

    damaged_file()
    assert outcomes["frames"] > 0, outcomes
    assert outcomes["evlog's error"] > 0, outcomes
