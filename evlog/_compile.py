"""One decorator for evlog's compiled kernels (numba), typed for mypy.

Kernels are compiled on first use and the machine code is cached beside the module;
they release the GIL (so the writer thread runs meanwhile) and divide like numpy
(no Python exceptions from inside a loop).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

import numba

__all__ = ["compiled"]

_F = TypeVar("_F", bound=Callable[..., object])


def compiled(function: _F) -> _F:
    """``function`` compiled by numba in nopython mode, nogil, cached."""
    return cast(_F, numba.njit(cache=True, nogil=True, error_model="numpy")(function))
