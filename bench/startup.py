"""Start-up of the ``evlog`` command, against ``python -c "import numpy"`` in the same run.

Each command (``evlog --version``, ``--help``, a command's ``--help``, shell completion
and ``evlog info`` on the small paper sample, as the installed ``evlog`` script runs
them) and the reference, an interpreter that imports numpy and exits, run once per
round in a fresh process, the rounds interleaving all of them so that a change in
the host's load falls on each alike; the figure is the median of the rounds, and the
best is printed beside it. Goal: ``--version``, ``--help`` and ``info`` within 3x
the reference (what ``info`` imports: ``tests/cli/test_startup.py``). Python's
bytecode cache is written and read, for evlog as for numpy (installed with its
bytecode), also where ``PYTHONDONTWRITEBYTECODE`` is set: bench/README.md, start-up.

``python -m bench.startup --compare DIR`` adds ``evlog info`` run from the source tree
DIR (``PYTHONPATH``, e.g. ``git archive main evlog schemas`` unpacked) to the rounds;
``--uncached`` runs every command without writing bytecode and with no round before.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

GOAL = 3.0
"""``--version``, ``--help`` and ``info`` within this many times the reference."""


def _evlog() -> list[str]:
    """The installed ``evlog`` script beside this interpreter, else ``python -m evlog``."""
    script = Path(sys.executable).with_name("evlog")
    if script.exists():
        return [str(script)]
    found = shutil.which("evlog")
    return [found] if found else [sys.executable, "-m", "evlog"]


def _seconds(command: list[str], env: dict[str, str]) -> float:
    """The wall time of one run of ``command`` (which must succeed)."""
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def interleaved_seconds(
    commands: dict[str, tuple[list[str], dict[str, str]]], rounds: int, *, warm: bool = True
) -> dict[str, list[float]]:
    """The wall times of ``rounds`` runs of each command, each round running them all
    (a round's order rotates), after one round not counted that writes the caches
    (``warm``)."""
    for command, env in commands.values() if warm else ():
        _seconds(command, env)
    names = list(commands)
    times: dict[str, list[float]] = {name: [] for name in names}
    for round_ in range(rounds):
        shift = round_ % len(names)
        for name in names[shift:] + names[:shift]:
            times[name].append(_seconds(*commands[name]))
    return times


def main(
    rounds: int = 15, compare: tuple[Path, ...] = (), *, cached: bool = True
) -> dict[str, float]:
    """Measure and print; return the figures (median seconds, and ratios to the reference).

    ``compare``: source trees whose ``evlog info`` joins the rounds; ``cached`` False:
    no bytecode written, no round before (for trees that hold none, it is compiled at
    every start).
    """
    evlog = _evlog()
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    if not cached:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    completion = env | {"_EVLOG_COMPLETE": "bash_complete", "COMP_WORDS": "evlog pro"}
    completion |= {"COMP_CWORD": "1"}
    small = Path(__file__).resolve().parents[1] / "sample_data" / "paper.mcap"
    commands = {
        "import_numpy_s": ([sys.executable, "-c", "import numpy"], env),
        "version_s": ([*evlog, "--version"], env),
        "help_s": ([*evlog, "--help"], env),
        "process_help_s": ([*evlog, "process", "--help"], env),
        "completion_s": (evlog, completion),
        "info_s": ([*evlog, "info", str(small)], env),
    }
    for tree in compare:
        commands[f"info {tree}"] = ([*evlog, "info", str(small)], env | {"PYTHONPATH": str(tree)})
    load = os.getloadavg()[0]
    times = interleaved_seconds(commands, rounds, warm=cached)
    load = max(load, os.getloadavg()[0])
    figures = {name: statistics.median(seconds) for name, seconds in times.items()}
    reference = figures["import_numpy_s"]
    print(
        f"start-up of {' '.join(evlog)}, median (best) of {rounds} interleaved rounds of "
        f"fresh processes, host load average up to {load:.1f} on {os.cpu_count()} cores"
    )
    best = min(times["import_numpy_s"])
    print(f"  python -c 'import numpy' (reference) {reference * 1e3:8.0f} ms ({best * 1e3:.0f})")
    for name, label in (
        ("version_s", "evlog --version"),
        ("help_s", "evlog --help"),
        ("process_help_s", "evlog process --help"),
        ("completion_s", "tab completion of 'evlog pro'"),
        ("info_s", f"evlog info {small.name} ({small.stat().st_size // 1024} KiB)"),
        *((f"info {tree}", f"the same, evlog from {tree}") for tree in compare),
    ):
        ratio = figures[name] / reference
        figures[name.removesuffix("_s") + "_ratio"] = ratio  # "info DIR_ratio" for DIR
        goal = f"   (goal <= {GOAL:g})" if name in {"version_s", "help_s", "info_s"} else ""
        best = min(times[name])
        print(
            f"  {label:<36} {figures[name] * 1e3:8.0f} ms ({best * 1e3:.0f}) {ratio:6.2f} x{goal}"
        )
    return figures


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Start-up of evlog against importing numpy.")
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--compare", type=Path, action="append", default=[], metavar="DIR")
    parser.add_argument(
        "--uncached",
        action="store_true",
        help="write no bytecode and run no round before: compare trees that hold none",
    )
    given = parser.parse_args()
    main(given.rounds, tuple(given.compare), cached=not given.uncached)
