"""One decorator for evlog's compiled kernels (numba), typed for mypy.

Compiled on first use and cached beside the module; they release the GIL.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import TypeVar, cast

from evlog.interrupts import deferred

__all__ = ["COMPILE_SECONDS", "compile_seconds", "compiled", "inline"]

_F = TypeVar("_F", bound=Callable[..., object])

COMPILE_SECONDS: list[float] = [0.0]
"""Seconds this process spent compiling kernels (cache misses), in one mutable cell."""


def compile_seconds() -> float:
    """Seconds this process has spent compiling kernels so far."""
    return COMPILE_SECONDS[0]


class _Inline:
    """A function to be compiled into the kernels that call it, once numba is loaded.

    Called from Python before that, it runs as the plain function.
    """

    def __init__(self, function: Callable[..., object]) -> None:
        self.function = function
        functools.update_wrapper(self, function)

    def __call__(self, *args: object) -> object:
        return self.function(*args)


def inline(function: _F) -> _F:
    """``function`` compiled into the kernels that call it (numba, nopython, inlined).

    Inlined in numba's own IR: a call between compiled functions would otherwise
    count references to every array it passes, at every cell.
    """
    return cast(_F, _Inline(function))


def _materialize(function: Callable[..., object]) -> None:
    """Make the inline helpers ``function`` names (and theirs) numba functions."""
    import numba  # noqa: PLC0415

    names = function.__globals__
    for name in function.__code__.co_names:
        helper = names.get(name)
        if isinstance(helper, _Inline):
            _materialize(helper.function)
            names[name] = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(
                helper.function
            )


def compiled(function: _F) -> _F:
    """``function`` compiled by numba in nopython mode, nogil, cached.

    numba is imported at the kernel's first call, which compiles it or loads it from
    the cache with Ctrl-C and SIGTERM deferred (:func:`evlog.interrupts.deferred`:
    numba would swallow the interrupt); the seconds spent compiling are counted
    (:func:`compile_seconds`), so that a first run can leave them out of its rate.
    """
    kernel: Callable[..., object] | None = None

    @functools.wraps(function)
    def call(*args: object) -> object:
        nonlocal kernel
        if kernel is not None:
            return kernel(*args)
        # loading numba, compiling or loading the kernel: an interrupt waits until done (an
        # interrupt inside numba's import leaves it half made, and the exit code wrong)
        with deferred():
            import numba  # noqa: PLC0415 (at the first call: commands that need none never load it)

            start = time.perf_counter()
            _materialize(function)
            dispatcher = numba.njit(cache=True, nogil=True, error_model="numpy")(function)
            result = dispatcher(*args)
            if dispatcher.stats.cache_misses:
                COMPILE_SECONDS[0] += time.perf_counter() - start
        kernel = dispatcher
        return result

    return cast(_F, call)
