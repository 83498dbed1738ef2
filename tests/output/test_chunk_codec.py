"""The run MCAP's chunk codec: ISA-L's CRC-32 and zstd's level in mcap's own Writer."""

from __future__ import annotations

import io
import subprocess
import sys
import threading
import zlib
from pathlib import Path

import mcap.writer
import numpy as np
import pytest
import zstandard
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from evlog.config import load_config
from evlog.errors import ConfigError, OutputError
from evlog.output import chunk_codec
from evlog.pipeline import process_recording

# a grid-like payload: float32 masses, many of them 0, some structure
_RNG = np.random.default_rng(7)
_PAYLOAD = np.where(_RNG.random(60_000) < 0.4, 0, _RNG.random(60_000)).astype(np.float32)
MESSAGES = [(_PAYLOAD * (i + 1)).tobytes() for i in range(6)]

_PLAIN_WRITER = """
import io
import sys
from mcap.writer import Writer
import numpy as np
rng = np.random.default_rng(7)
payload = np.where(rng.random(60_000) < 0.4, 0, rng.random(60_000)).astype(np.float32)
out = io.BytesIO()
w = Writer(out, chunk_size=64 * 1024)
w.start(profile="", library="test")
channel = w.register_channel("/t", "raw", 0)
for i in range(6):
    w.add_message(channel, log_time=i, data=(payload * (i + 1)).tobytes(), publish_time=i)
w.finish()
sys.stdout.buffer.write(out.getvalue())
"""


def _write(level: int | None = None) -> bytes:
    chunk_codec.install()
    stream = io.BytesIO()
    writer = Writer(stream, chunk_size=64 * 1024, compression=CompressionType.ZSTD)
    writer.start(profile="", library="test")
    channel = writer.register_channel("/t", "raw", 0)
    for i, data in enumerate(MESSAGES):
        if level is None:
            writer.add_message(channel, log_time=i, data=data, publish_time=i)
        else:
            with chunk_codec.zstd_level(level):
                writer.add_message(channel, log_time=i, data=data, publish_time=i)
    if level is None:
        writer.finish()  # type: ignore[no-untyped-call]
    else:
        with chunk_codec.zstd_level(level):
            writer.finish()  # type: ignore[no-untyped-call]
    return stream.getvalue()


def _chunks(data: bytes) -> list[Chunk]:
    records = StreamReader(io.BytesIO(data), emit_chunks=True).records
    return [record for record in records if isinstance(record, Chunk)]


@pytest.mark.parametrize("size", [0, 1, 7, 4096, 1 << 20])
def test_crc32_gives_zlibs_values(size: int) -> None:
    data = _RNG.integers(0, 256, size, dtype=np.uint8).tobytes()
    assert chunk_codec.crc32(data) == zlib.crc32(data)
    assert chunk_codec.crc32(data, 12345) == zlib.crc32(data, 12345)


def test_chunks_carry_zlibs_crc_and_read_back_with_crc_checks() -> None:
    data = _write(level=1)
    chunks = _chunks(data)
    assert len(chunks) >= 3
    for chunk in chunks:
        raw = zstandard.ZstdDecompressor().decompress(chunk.data)
        assert chunk.uncompressed_crc == zlib.crc32(raw)  # plain zlib, not evlog's
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    assert [message.data for _, _, message in reader.iter_messages()] == MESSAGES


def test_the_level_applies_on_the_thread_that_set_it_only() -> None:
    level1, level19 = _write(level=1), _write(level=19)
    sizes1 = sum(len(c.data) for c in _chunks(level1))
    sizes19 = sum(len(c.data) for c in _chunks(level19))
    assert sizes19 < sizes1
    # another thread, inside no zstd_level, writes zstd's default level as before
    other: list[bytes] = []
    with chunk_codec.zstd_level(1):
        thread = threading.Thread(target=lambda: other.append(_write()))
        thread.start()
        thread.join()
    assert other[0] == _write()


def test_without_a_level_the_bytes_are_those_of_plain_mcap() -> None:
    plain = subprocess.run(
        [sys.executable, "-c", _PLAIN_WRITER], check=True, capture_output=True
    ).stdout
    assert _write() == plain


def test_an_untested_mcap_release_fails_loudly(monkeypatch: pytest.MonkeyPatch) -> None:
    chunk_codec.install()
    monkeypatch.setitem(vars(mcap.writer), "zlib", zlib)
    monkeypatch.setitem(vars(mcap.writer), "zstandard", zstandard)
    monkeypatch.setitem(vars(mcap.writer), "__version__", "1.7.0")
    with pytest.raises(OutputError, match=r"mcap 1\.7 is installed.*tested with mcap >= 1\.6"):
        chunk_codec.install()
    assert vars(mcap.writer)["zlib"] is zlib  # nothing replaced


def test_a_writer_that_no_longer_calls_the_replaced_names_fails_loudly(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    chunk_codec.install()
    monkeypatch.setitem(vars(mcap.writer), "zlib", zlib)
    monkeypatch.setitem(vars(mcap.writer), "zstandard", zstandard)

    def finalize(self: Writer) -> None:
        del self

    monkeypatch.setattr(Writer, "_Writer__finalize_chunk", finalize)
    with pytest.raises(OutputError, match=r"no longer compresses chunks"):
        chunk_codec.install()


def test_install_is_idempotent() -> None:
    chunk_codec.install()
    first = vars(mcap.writer)["zlib"]
    chunk_codec.install()
    assert vars(mcap.writer)["zlib"] is first
    assert first.crc32(b"evlog", 7) == zlib.crc32(b"evlog", 7)  # ISA-L's, zlib's values
    assert first.adler32 is zlib.adler32  # the rest is zlib's


@pytest.mark.parametrize("level", [1, 3])
def test_a_runs_chunks_have_zlibs_crc_and_the_configured_level(
    recordings: dict[str, Path], tmp_path: Path, level: int
) -> None:
    target = tmp_path / "run.mcap"
    config = load_config(overrides=[f"output.zstd_level={level}"])
    process_recording(recordings["mcap"], target, config)
    chunks = _chunks(target.read_bytes())
    assert chunks
    for chunk in chunks:
        assert chunk.compression == "zstd"
        raw = zstandard.ZstdDecompressor().decompress(chunk.data)
        assert chunk.uncompressed_crc == zlib.crc32(raw)
        assert chunk.data == zstandard.ZstdCompressor(level=level).compress(raw)
    with target.open("rb") as stream:
        assert sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages()) > 0


def test_the_writer_thread_tallies_its_codec_time(
    recordings: dict[str, Path], tmp_path: Path
) -> None:
    summary = process_recording(recordings["mcap"], tmp_path / "run.mcap", load_config())
    cpu = summary.writer_cpu
    assert set(cpu) == {"total", "zstd", "crc32"}
    assert cpu["zstd"] > 0.0
    assert cpu["crc32"] > 0.0
    assert cpu["zstd"] + cpu["crc32"] <= cpu["total"]
    fresh: list[dict[str, float]] = []  # each thread has its own tally
    thread = threading.Thread(target=lambda: fresh.append(chunk_codec.thread_seconds()))
    thread.start()
    thread.join()
    assert fresh == [{"zstd": 0.0, "crc32": 0.0}]


def test_output_zstd_level_is_checked() -> None:
    with pytest.raises(
        ConfigError, match=r"output\.zstd_level must be an integer in \[1, 22\], got 0"
    ):
        load_config(overrides=["output.zstd_level=0"])
