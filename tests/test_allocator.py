"""The allocator setting that keeps large per-frame buffers in the heap."""

from __future__ import annotations

import subprocess
import sys

import pytest

from evlog.allocator import keep_large_buffers

# A "frame" that holds six 4 MiB buffers at once, as the pipeline does, then frees
# them: with glibc's defaults the freed top of the heap goes back to the kernel and
# the next frame faults every page in again. Prints the page faults of 20 frames.
_FRAMES = """
import resource, sys
import numpy as np
from evlog.allocator import keep_large_buffers
if sys.argv[1] == "keep":
    assert keep_large_buffers()
def frame():
    buffers = [np.ones(2**19) for _ in range(6)]
    return sum(b.sum() for b in buffers)
for _ in range(3):
    frame()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    frame()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _page_faults(mode: str) -> int:
    done = subprocess.run(
        [sys.executable, "-c", _FRAMES, mode], capture_output=True, text=True, check=True
    )
    return int(done.stdout)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a glibc setting")
def test_freed_large_buffers_are_reused_instead_of_faulted_in_again() -> None:
    default, kept = _page_faults("default"), _page_faults("keep")
    assert default > 20 * 1000  # ~ 6 x 1024 pages per frame
    assert kept < default / 20


def test_keep_large_buffers_can_be_called_again() -> None:
    first = keep_large_buffers()
    assert keep_large_buffers() == first
