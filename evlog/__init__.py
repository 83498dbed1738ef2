"""evlog: evidential occupancy grids from recorded robot logs.

Its layers, lowest first: docs/architecture.md#layout.
"""

# First of all, the evlog program: a Ctrl-C while Python imports the command line
# leaves nothing to clean up; exit 130 without a KeyboardInterrupt traceback. _signal,
# os and sys are loaded already (signal.py would import enum first); the command's own
# handlers take over when it runs (evlog.interrupts.terminate_as_interrupt).
import _signal  # type: ignore[import-not-found]  # built in, without stubs
import os
import sys


def _is_the_evlog_program() -> bool:
    """Whether this process is the ``evlog`` script or ``python -m evlog``."""
    given = getattr(sys, "orig_argv", sys.argv)
    script = sys.argv[0].replace("\\", "/").rsplit("/", 1)[-1] if sys.argv else ""
    return script == "evlog" or given[1:3] == ["-m", "evlog"]


def _exit_quietly(signum: int, frame: object) -> None:
    os._exit(128 + signum)  # an exception would surface where it lands


# A SIGINT its parent made it ignore (a background job of a shell script) stays ignored.
if _is_the_evlog_program() and _signal.getsignal(_signal.SIGINT) != _signal.SIG_IGN:
    _signal.signal(_signal.SIGINT, _exit_quietly)

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``evlog.__version__``, read from the installed package's metadata when asked for.

    importlib.metadata takes a third of numpy's import time, which every command would
    pay at start-up (``evlog info`` needs no version).
    """
    if name != "__version__":
        raise AttributeError(f"module 'evlog' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    try:
        found = version("evlog")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        found = "0.0.0"
    globals()["__version__"] = found
    return found
