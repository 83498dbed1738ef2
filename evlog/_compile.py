"""One decorator for evlog's compiled kernels (numba), typed for mypy.

Kernels are compiled on first use and the machine code is cached beside the module;
they release the GIL (so the writer thread runs meanwhile) and divide like numpy
(no Python exceptions from inside a loop). A kernel's first call, which compiles it
or loads it from the cache, runs with Ctrl-C and SIGTERM deferred
(:func:`evlog.interrupts.deferred`): numba and llvmlite would swallow the
KeyboardInterrupt raised inside them ("Exception ignored ..."), and the run would go
on as if nothing had happened.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar, cast

import numba

from evlog.interrupts import deferred

__all__ = ["compiled"]

_F = TypeVar("_F", bound=Callable[..., object])


def compiled(function: _F) -> _F:
    """``function`` compiled by numba in nopython mode, nogil, cached."""
    kernel = numba.njit(cache=True, nogil=True, error_model="numpy")(function)
    ready = False

    @functools.wraps(function)
    def call(*args: object) -> object:
        nonlocal ready
        if ready:
            return kernel(*args)
        with deferred():  # compiling or loading: an interrupt waits until it is done
            result = kernel(*args)
        ready = True
        return result

    return cast(_F, call)
