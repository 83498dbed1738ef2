"""SIGTERM handled like Ctrl-C: the run stops where it is and its outputs clean up.

Python turns SIGINT (Ctrl-C) into :class:`KeyboardInterrupt` in the main thread;
:func:`terminate_as_interrupt` does the same for SIGTERM (what ``kill``, systemd,
Docker and CI runners send) with :class:`Terminated`, a ``KeyboardInterrupt``. The
exception unwinds through :func:`~evlog.output.atomic.atomic_output`, which removes
the unfinished output and leaves an existing one as it was. The command line exits
with the shell's code for the signal: :func:`exit_code`.

Worker processes (``evlog process --jobs N``) install :func:`install_worker_handlers`:
a signal during a job (:func:`busy`) interrupts it the same way, so its unfinished
outputs go too, and ends an idle worker at once.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = [
    "Terminated",
    "busy",
    "exit_code",
    "install_sigterm_handler",
    "install_worker_handlers",
    "terminate_as_interrupt",
]

_busy = False
"""Whether this (worker) process is running a job."""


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


def _worker_handler(signum: int, frame: FrameType | None) -> None:
    if not _busy:
        os._exit(128 + signum)  # an idle worker has nothing to clean up
    if signum == signal.SIGTERM:
        raise Terminated(f"signal {signal.Signals(signum).name}")
    raise KeyboardInterrupt


def install_worker_handlers() -> None:
    """For a worker process: SIGINT and SIGTERM interrupt a job, end an idle worker."""
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _worker_handler)


@contextmanager
def busy() -> Iterator[None]:
    """Mark this worker as running a job while the block runs."""
    global _busy  # noqa: PLW0603  (the signal handler's view of the process)
    _busy = True
    try:
        yield
    finally:
        _busy = False
