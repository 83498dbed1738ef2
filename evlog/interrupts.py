"""SIGTERM handled like Ctrl-C: the run stops where it is and its outputs clean up.

Python turns SIGINT (Ctrl-C) into :class:`KeyboardInterrupt` in the main thread;
:func:`terminate_as_interrupt` does the same for SIGTERM (what ``kill``, systemd,
Docker and CI runners send) with :class:`Terminated`, a ``KeyboardInterrupt``. The
exception unwinds through :func:`~evlog.output.atomic.atomic_output`, which removes
the unfinished output and leaves an existing one as it was. The command line exits
with the shell's code for the signal: :func:`exit_code`.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Terminated", "exit_code", "install_sigterm_handler", "terminate_as_interrupt"]


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM."""


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated(f"signal {signal.Signals(signum).name}")


def install_sigterm_handler() -> None:
    """From now on, SIGTERM raises :class:`Terminated` in the main thread."""
    signal.signal(signal.SIGTERM, _raise_terminated)


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated`.

    Outside the main thread nothing changes: only the main thread handles signals.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """128 + the signal's number: 143 for SIGTERM, 130 for SIGINT (Ctrl-C)."""
    signum = signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT
    return 128 + int(signum)
