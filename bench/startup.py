"""Start-up of the ``evlog`` command, against ``python -c "import numpy"`` in the same run.

Each figure is the best of several fresh processes (the least disturbed by other
work on the machine): ``evlog --version``, ``evlog --help``, a command's ``--help``,
shell completion and ``evlog info`` on the small paper sample, each as the installed
``evlog`` script runs it, and the reference, an interpreter that imports numpy and
exits. Goal: ``--version``, ``--help`` and ``info`` within 3x the reference (the
command line imports neither numba nor matplotlib, and ``info`` no numba:
``tests/cli/test_startup.py``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

GOAL = 3.0
"""``--version`` and ``--help`` within this many times the reference."""


def _evlog() -> list[str]:
    """The installed ``evlog`` script beside this interpreter, else ``python -m evlog``."""
    script = Path(sys.executable).with_name("evlog")
    if script.exists():
        return [str(script)]
    found = shutil.which("evlog")
    return [found] if found else [sys.executable, "-m", "evlog"]


def best_seconds(command: list[str], repeats: int, env: dict[str, str] | None = None) -> float:
    """The shortest wall time of ``repeats`` runs of ``command`` (which must succeed)."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env=env)
        best = min(best, time.perf_counter() - start)
    return best


def main(repeats: int = 7) -> dict[str, float]:
    """Measure and print; return the figures (seconds, and ratios to the reference)."""
    evlog = _evlog()
    completion = {**os.environ, "_EVLOG_COMPLETE": "bash_complete"}
    completion |= {"COMP_WORDS": "evlog pro", "COMP_CWORD": "1"}
    reference = best_seconds([sys.executable, "-c", "import numpy"], repeats)
    small = Path(__file__).resolve().parents[1] / "sample_data" / "paper.mcap"
    figures = {
        "import_numpy_s": reference,
        "version_s": best_seconds([*evlog, "--version"], repeats),
        "help_s": best_seconds([*evlog, "--help"], repeats),
        "process_help_s": best_seconds([*evlog, "process", "--help"], repeats),
        "completion_s": best_seconds(evlog, repeats, completion),
        "info_s": best_seconds([*evlog, "info", str(small)], repeats),
    }
    print(f"start-up of {' '.join(evlog)}, best of {repeats} fresh processes")
    print(f"  python -c 'import numpy' (reference) {reference * 1e3:8.0f} ms")
    for name, label in (
        ("version_s", "evlog --version"),
        ("help_s", "evlog --help"),
        ("process_help_s", "evlog process --help"),
        ("completion_s", "tab completion of 'evlog pro'"),
        ("info_s", f"evlog info {small.name} ({small.stat().st_size // 1024} KiB)"),
    ):
        ratio = figures[name] / reference
        figures[name.removesuffix("_s") + "_ratio"] = ratio
        goal = f"   (goal <= {GOAL:g})" if name in {"version_s", "help_s", "info_s"} else ""
        print(f"  {label:<36} {figures[name] * 1e3:8.0f} ms {ratio:6.2f} x{goal}")
    return figures


if __name__ == "__main__":
    main()
