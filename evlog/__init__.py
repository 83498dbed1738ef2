"""evlog: evidential occupancy grids from recorded robot logs.

The package is layered: :mod:`evlog.evidence` holds the mathematics of the paper
(no I/O), :mod:`evlog.sensors` turns measurements into sensor grids,
:mod:`evlog.recording` reads MCAP and ROS bags, :mod:`evlog.output` writes results,
and :mod:`evlog.cli` is the command line.
"""

import os
import signal
import sys
from types import FrameType


def _is_the_evlog_program() -> bool:
    """Whether this process is the ``evlog`` script or ``python -m evlog``."""
    given = getattr(sys, "orig_argv", sys.argv)
    script = os.path.basename(sys.argv[0]) if sys.argv else ""
    return script == "evlog" or given[1:3] == ["-m", "evlog"]


def _exit_quietly(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)


# The evlog program: a Ctrl-C while Python imports the command line leaves nothing to
# clean up; exit 130 without a KeyboardInterrupt traceback. The command's own handlers
# take over when it runs (evlog.interrupts.terminate_as_interrupt).
if _is_the_evlog_program():
    signal.signal(signal.SIGINT, _exit_quietly)

from importlib.metadata import PackageNotFoundError, version  # noqa: E402  (it is slow)

try:
    __version__ = version("evlog")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

__all__ = ["__version__"]
