"""How the C allocator treats evlog's large per-frame buffers.

Each frame allocates and frees many buffers of a few MiB: sensor-grid temporaries
(``(rows, cols)`` float64), the packed grid records and their serialized CDR copies in
the writer. glibc serves allocations above its mmap threshold (128 KiB at first)
with a fresh ``mmap`` and unmaps them on free, and it trims freed memory at the top
of the heap back to the kernel. The next frame then page-faults every page of those
buffers in again, zero-filled by the kernel: on a 400 x 400 run that is two million
page faults, a third of the run's time (``bench/process.py``).

:func:`keep_large_buffers` raises both thresholds once per process, so freed
buffers stay in the heap and the next frame reuses them. Peak memory does not grow:
a frame needs the same buffers as the last one (``bench/scale.py`` measures it).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys
from typing import Final

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "keep_large_buffers"]

MMAP_THRESHOLD: Final = 32 * 2**20
"""Bytes: allocations up to this come from the heap (glibc's largest allowed value,
enough for one float64 plane of 2000 x 2000 cells)."""
TRIM_THRESHOLD: Final = 1 << 30
"""Bytes of free memory at the top of the heap kept before any is returned."""

_M_TRIM_THRESHOLD: Final = -1  # mallopt parameters, <malloc.h>
_M_MMAP_THRESHOLD: Final = -3

_done = False


def keep_large_buffers() -> bool:
    """Make glibc keep freed large buffers for reuse; ``True`` if it now does.

    Safe to call many times and from any thread before heavy work starts; does
    nothing (``False``) where the C library is not glibc.
    """
    global _done  # noqa: PLW0603  (a process-wide setting, made once)
    if _done:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    )
    return _done
