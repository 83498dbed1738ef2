"""``python -m tests.cli._exec_interrupt ARGS``: evlog's command line, with its run
interrupted inside code that a string ``exec`` runs (as dataclasses and numba run
the code they make)."""

from __future__ import annotations

import evlog.pipeline
from evlog.cli import main


def _interrupted(*args: object, **kwargs: object) -> None:
    exec("raise KeyboardInterrupt")


setattr(evlog.pipeline, "process_recording", _interrupted)  # noqa: B010  (what the CLI calls)
main()
