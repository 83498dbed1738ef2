"""How the C allocator treats evlog's large per-frame buffers: kept for the next frame."""

from __future__ import annotations

import ctypes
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

    Each frame frees buffers of a few MiB that glibc would unmap (above its mmap
    threshold) or trim, to page-fault them in again on the next frame; raising both
    thresholds keeps them in the heap, and peak memory does not grow, since a frame
    needs the buffers of the last one (bench/README.md measures both).

    Safe to call many times and from any thread before heavy work starts; does
    nothing (``False``) where the C library is not glibc.
    """
    global _done  # noqa: PLW0603  (a process-wide setting, made once)
    if _done:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the C library the interpreter runs on
    except (OSError, AttributeError):  # not glibc (musl has no mallopt)
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    _done = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD)
    )
    return _done
