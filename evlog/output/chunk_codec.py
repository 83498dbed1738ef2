"""How the run MCAP's chunks are compressed and checksummed: zstd at a chosen level, fast CRC-32.

:func:`install` replaces two module globals of ``mcap.writer``, ``zlib`` (by ISA-L's
CRC-32, the same values) and ``zstandard`` (by ``compress`` at the level
:func:`zstd_level` sets on the writer thread, zstd's default elsewhere), for the mcap
releases it was tested with (:data:`TESTED_MCAP`), and refuses otherwise. Why, and
what it costs: docs/architecture.md#the-run-mcaps-chunks; measurements in
bench/README.md.
"""

from __future__ import annotations

import contextlib
import threading
import time
import types
import zlib
from collections.abc import Iterator
from typing import Final

import mcap
import mcap.writer
import zstandard
from isal import isal_zlib

from evlog.errors import OutputError

__all__ = [
    "DEFAULT_ZSTD_LEVEL",
    "TESTED_MCAP",
    "crc32",
    "install",
    "thread_seconds",
    "zstd_level",
]

TESTED_MCAP: Final = ((1, 6), (1, 7))
"""The mcap releases the stand-ins were tested with: from the first, below the second."""
DEFAULT_ZSTD_LEVEL: Final = 3
"""zstd's default level, which mcap's writer uses: the level of threads that set none."""

crc32: Final = isal_zlib.crc32
"""CRC-32 (zlib's polynomial and values) by ISA-L."""

_thread = threading.local()


def _tally(step: str, started: float) -> None:
    """Add the calling thread's CPU time since ``started`` to its ``step`` tally."""
    seconds: dict[str, float] = _thread.__dict__.setdefault("seconds", {})
    seconds[step] = seconds.get(step, 0.0) + time.thread_time() - started


def thread_seconds() -> dict[str, float]:
    """CPU seconds the calling thread spent in the stand-ins: ``zstd`` and ``crc32``.

    Two clock reads per chunk (a chunk is at least ``output.chunk_size`` bytes), so that
    a run can tell what its writer thread's time went to (``bench/process.py``).
    """
    seconds: dict[str, float] = _thread.__dict__.get("seconds", {})
    return {"zstd": seconds.get("zstd", 0.0), "crc32": seconds.get("crc32", 0.0)}


def _compressor(level: int) -> zstandard.ZstdCompressor:
    """The calling thread's compressor at ``level`` (a ZstdCompressor serves one thread)."""
    cache: dict[int, zstandard.ZstdCompressor] = _thread.__dict__.setdefault("compressors", {})
    if level not in cache:
        cache[level] = zstandard.ZstdCompressor(level=level)
    return cache[level]


class _Zstandard(types.ModuleType):
    """``zstandard`` as ``mcap.writer`` sees it: ``compress`` at the calling thread's level."""

    def __init__(self) -> None:
        super().__init__("zstandard", "zstandard with the level of evlog.output.chunk_codec")

    @staticmethod
    def compress(data: bytes, level: int | None = None) -> bytes:
        """``zstandard.compress``: at ``level``, or the thread's :func:`zstd_level`."""
        if level is None:
            level = getattr(_thread, "level", DEFAULT_ZSTD_LEVEL)
        started = time.thread_time()
        compressed = _compressor(level).compress(data)
        _tally("zstd", started)
        return compressed

    def __getattr__(self, name: str) -> object:
        return getattr(zstandard, name)


class _Zlib(types.ModuleType):
    """``zlib`` as ``mcap.writer`` sees it: ``crc32`` by ISA-L, the rest zlib's."""

    def __init__(self) -> None:
        super().__init__("zlib", "zlib with the CRC-32 of ISA-L (evlog.output.chunk_codec)")

    @staticmethod
    def crc32(data: bytes, value: int = 0) -> int:
        """``zlib.crc32`` by ISA-L (the same values)."""
        started = time.thread_time()
        result: int = crc32(data, value)
        _tally("crc32", started)
        return result

    def __getattr__(self, name: str) -> object:
        return getattr(zlib, name)


_lock = threading.Lock()
_WRITER_GLOBALS: Final[dict[str, object]] = vars(mcap.writer)
"""``mcap.writer``'s module globals, where its Writer looks up ``zlib`` and ``zstandard``
(they are not among its exports, hence a dict rather than attributes)."""


def _mcap_version() -> tuple[int, int]:
    text = getattr(mcap.writer, "__version__", None) or getattr(mcap, "__version__", "0.0")
    try:
        major, minor = (int(part) for part in str(text).split(".")[:2])
    except ValueError as err:
        raise OutputError(f"mcap's version {text!r} is not major.minor[.patch]") from err
    return major, minor


def _check_writer() -> None:
    """Raise unless ``mcap.writer`` is a release, and a code, that the stand-ins fit."""
    low, high = TESTED_MCAP
    found = _mcap_version()
    if not low <= found < high:
        raise OutputError(
            f"mcap {'.'.join(map(str, found))} is installed, but evlog's chunk writer was "
            f"tested with mcap >= {'.'.join(map(str, low))}, < {'.'.join(map(str, high))}; "
            "install a tested release (pip install -c constraints.txt) or test this one"
        )
    finalize = getattr(mcap.writer.Writer, "_Writer__finalize_chunk", None)
    names = set(getattr(getattr(finalize, "__code__", None), "co_names", ()))
    if not {"zstandard", "compress", "zlib", "crc32"} <= names:
        raise OutputError(
            "mcap's Writer no longer compresses chunks with zstandard.compress and "
            "zlib.crc32: evlog's chunk writer cannot set their level and CRC"
        )


def install() -> None:
    """Give ``mcap.writer`` the stand-ins (once per process; idempotent).

    Raises:
        OutputError: mcap is a release, or its Writer a code, that they were not tested
            with.

    """
    with _lock:
        names = _WRITER_GLOBALS
        if isinstance(names.get("zlib"), _Zlib) and isinstance(names.get("zstandard"), _Zstandard):
            return
        _check_writer()
        if names.get("zlib") is not zlib or names.get("zstandard") is not zstandard:
            raise OutputError(
                "mcap.writer's zlib or zstandard is not the module evlog expects: "
                "something else replaced it"
            )
        names["zlib"] = _Zlib()
        names["zstandard"] = _Zstandard()


@contextlib.contextmanager
def zstd_level(level: int) -> Iterator[None]:
    """Within the block, this thread's mcap writers compress chunks at zstd ``level``."""
    before = getattr(_thread, "level", None)
    _thread.level = level
    try:
        yield
    finally:
        if before is None:
            del _thread.level
        else:
            _thread.level = before
