"""SIGTERM handled like Ctrl-C: the run stops where it is and its outputs clean up.

Exit codes and what is left behind: docs/robustness.md#exit-codes.
"""

from __future__ import annotations

import functools
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import TYPE_CHECKING, Final

if TYPE_CHECKING:
    from sys import UnraisableHookArgs

__all__ = [
    "Terminated",
    "busy",
    "deferred",
    "exit_code",
    "install_sigterm_handler",
    "install_worker_handlers",
    "raise_if_interrupted",
    "stop_with_parent",
    "terminate_as_interrupt",
]

_busy = False
"""Whether this (worker) process is running a job."""
_received: int | None = None
"""The signal that interrupted the process, if one did (it may have been swallowed)."""
_DEFERRED: Final = (signal.SIGINT, signal.SIGTERM)
"""The signals :func:`deferred` holds back."""


class Terminated(KeyboardInterrupt):
    """The process received SIGTERM."""


def _interrupt(signum: int) -> KeyboardInterrupt:
    if signum == signal.SIGTERM:
        return Terminated(f"signal {signal.Signals(signum).name}")
    return KeyboardInterrupt()


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    global _received  # noqa: PLW0603  (what the handler saw, for raise_if_interrupted)
    _received = signum
    raise _interrupt(signum)


def raise_if_interrupted() -> None:
    """Raise the interrupt a signal raised before, in case the code it hit swallowed it."""
    if _received is not None:
        raise _interrupt(_received)


@contextmanager
def deferred() -> Iterator[Callable[[], bool]]:
    """Within the block SIGINT and SIGTERM are only noted; after it, the first is handled.

    For code that must not be cut short: numba compiling a kernel (it would swallow
    the interrupt), outputs being put in place (:mod:`evlog.output.atomic`). The
    function yielded says whether a signal came meanwhile, so that such a block can
    undo what it did. When the block ends the handlers come back and the one of the
    signal that came runs (evlog's raise ``KeyboardInterrupt`` or :class:`Terminated`);
    a signal whose disposition is the default is raised again, to the same effect.
    Python runs signal handlers in the main thread only, so there swapping the
    handlers defers them all; in another thread nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    came: list[signal.Signals] = []

    def note(signum: int, frame: FrameType | None) -> None:
        came.append(signal.Signals(signum))

    previous = {  # an ignored signal stays ignored (a background job's SIGINT)
        s: signal.signal(s, note) for s in _DEFERRED if signal.getsignal(s) != signal.SIG_IGN
    }
    try:
        yield lambda: bool(came)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
    if came:
        handler = previous[came[0]]
        if callable(handler):
            handler(came[0], None)
        elif handler == signal.SIG_DFL:
            signal.raise_signal(came[0])


def install_sigterm_handler() -> None:
    """From now on, SIGTERM raises :class:`Terminated` in the main thread."""
    signal.signal(signal.SIGTERM, _raise_interrupt)


@contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated`, SIGINT KeyboardInterrupt.

    A signal the parent made the process ignore stays ignored. Both are remembered
    for :func:`raise_if_interrupted`. Outside the main thread nothing changes: only the
    main thread handles signals.
    """
    global _received  # noqa: PLW0603  (a new block starts uninterrupted)
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _received = None
    previous = {  # an ignored signal stays ignored (a background job's SIGINT)
        s: signal.signal(s, _raise_interrupt)
        for s in (signal.SIGTERM, signal.SIGINT)
        if signal.getsignal(s) != signal.SIG_IGN
    }
    hook = sys.unraisablehook
    sys.unraisablehook = functools.partial(_quiet_interrupts, hook)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        sys.unraisablehook = hook
        _received = None  # raised out of the block, or never: nothing is pending after it


def _quiet_interrupts(
    hook: Callable[[UnraisableHookArgs], object], unraisable: UnraisableHookArgs
) -> None:
    """Pass ``unraisable`` to ``hook``, but for evlog's own interrupt: it is remembered.

    Python cannot raise from a finalizer or a weakref callback (an import lock's, while
    evlog starts), and would print such an interrupt with a traceback; the next
    :func:`raise_if_interrupted` raises it instead.
    """
    if not (isinstance(unraisable.exc_value, KeyboardInterrupt) and _received is not None):
        hook(unraisable)


def exit_code(interrupt: KeyboardInterrupt) -> int:
    """128 + the signal's number: 143 for SIGTERM, 130 for SIGINT (Ctrl-C).

    It also makes sure the process ends with it (:func:`_forget_unhandled_interrupt`).
    """
    _forget_unhandled_interrupt()
    signum = signal.SIGTERM if isinstance(interrupt, Terminated) else signal.SIGINT
    return 128 + int(signum)


def _forget_unhandled_interrupt() -> None:
    """Clear CPython's note of an interrupt that left a string ``exec``, caught since.

    When a ``KeyboardInterrupt`` ends code run by ``exec`` or ``eval`` of a string
    (dataclasses, namedtuple and numba make code that way), CPython notes it as
    unhandled even when a caller catches it; under ``python -m`` the interpreter
    then ends by killing itself with SIGINT (exit -2) instead of with the exit code
    given. A string ``exec`` starts by clearing that note, so one that does nothing
    clears it.
    """
    exec("pass")


def _worker_handler(signum: int, frame: FrameType | None) -> None:
    if not _busy:
        os._exit(128 + signum)  # an idle worker has nothing to clean up
    _raise_interrupt(signum, frame)


def install_worker_handlers(parent: int | None = None) -> None:
    """For a worker process: SIGINT and SIGTERM interrupt a job, end an idle worker.

    ``parent``: the pid of the process that started the worker. When it dies (a
    SIGKILL gives it no time to stop its workers), the worker gets SIGTERM: its job
    stops and writes nothing, an idle worker ends (:func:`stop_with_parent`).
    """
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _worker_handler)
    if parent is not None:
        stop_with_parent(parent)


_PR_SET_PDEATHSIG: Final = 1
_PARENT_POLL: Final = 0.5
"""Seconds between looks at the parent where the kernel cannot tell (not Linux)."""


def stop_with_parent(parent: int) -> None:
    """SIGTERM to this process when the process ``parent`` is gone.

    On Linux the kernel sends it (prctl PR_SET_PDEATHSIG; when the parent is gone
    already, it is sent at once); elsewhere a thread looks at the parent pid twice a
    second.
    """
    if sys.platform.startswith("linux") and _parent_death_signal():
        if os.getppid() != parent:  # died before the request was made
            os.kill(os.getpid(), signal.SIGTERM)
        return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(_PARENT_POLL)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="evlog-parent-watch", daemon=True).start()


def _parent_death_signal() -> bool:
    """Ask Linux for SIGTERM when the parent dies; whether it was granted."""
    import ctypes  # noqa: PLC0415  (only workers need it: start-up stays light)

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)) == 0
    except (AttributeError, OSError):
        return False


@contextmanager
def busy() -> Iterator[None]:
    """Mark this worker as running a job while the block runs."""
    global _busy, _received  # the signal handlers' view of the process
    _busy, _received = True, None
    try:
        yield
    finally:
        _busy, _received = False, None
