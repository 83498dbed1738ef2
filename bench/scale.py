"""Scale: memory against the recording's length, --jobs, and a 2000 x 2000 grid.

- Peak resident memory of ``evlog process`` (a child process, measured with
  ``os.wait4``) on the ``corridor`` scenario simulated 1x (60 s) and 10x (600 s)
  long: streaming keeps them within 10 % of each other.
- Throughput of ``--jobs 2`` against ``--jobs 1`` on two copies of ``corridor``.
- One filter step on 2000 x 2000 cells (100 m x 100 m at 5 cm), against a copy of
  its state, and the state's size.
"""

from __future__ import annotations

import dataclasses
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from evlog.evidence import EvidentialFilter, PerceptionGrid
from evlog.simulate import load_scenario, simulate
from tests.evidence.strategies import random_perception

SAMPLES = Path(__file__).resolve().parents[1] / "sample_data"


_MEASURED = """
import runpy, sys
sys.argv = ["evlog", *sys.argv[1:]]
try:
    runpy.run_module("evlog", run_name="__main__")
finally:
    # VmHWM: the peak resident set of this process since its exec (getrusage's
    # ru_maxrss would also count the forked parent's pages)
    status = open("/proc/self/status").read()
    peak = next(line for line in status.splitlines() if line.startswith("VmHWM"))
    print(int(peak.split()[1]), file=sys.stderr)
"""


def peak_rss_mib(args: list[str]) -> tuple[float, float]:
    """Run ``evlog args`` in a child; its peak resident memory (MiB) and seconds."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _MEASURED, *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        check=False,
    )
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"evlog {' '.join(args)} failed: {done.stderr}")
    return int(done.stderr.strip().splitlines()[-1]) / 1024, seconds


def longer_corridor(folder: Path, factor: int) -> Path:
    """The corridor scenario ``factor`` times longer (the people stop where they end)."""
    scenario = load_scenario(SAMPLES / "corridor.yaml")
    longer = dataclasses.replace(
        scenario,
        timing=dataclasses.replace(scenario.timing, frames=scenario.timing.frames * factor),
    )
    target = folder / f"corridor_x{factor}.mcap"
    simulate(longer, target)
    return target


def memory(folder: Path) -> dict[str, float]:
    """Peak memory of process on 1x and 10x corridor."""
    short = SAMPLES / "corridor.mcap"
    long = longer_corridor(folder, 10)
    rss_short, t_short = peak_rss_mib(["process", str(short), "-o", str(folder / "1x.mcap"), "-q"])
    rss_long, t_long = peak_rss_mib(["process", str(long), "-o", str(folder / "10x.mcap"), "-q"])
    print("memory against the recording's length (corridor, 400 x 400 cells)")
    print(f"  1x  (600 frames)   peak RSS {rss_short:7.1f} MiB   {t_short:6.1f} s")
    print(f"  10x (6000 frames)  peak RSS {rss_long:7.1f} MiB   {t_long:6.1f} s")
    print(f"  10x / 1x           {rss_long / rss_short:7.3f}        (goal <= 1.10)")
    return {"rss_1x_mib": rss_short, "rss_10x_mib": rss_long}


def jobs(folder: Path) -> dict[str, float]:
    """Throughput of --jobs 2 against --jobs 1 on two recordings."""
    inputs = [folder / "one.mcap", folder / "two.mcap"]
    for path in inputs:
        shutil.copy(SAMPLES / "corridor.mcap", path)
    times = {}
    for n in (1, 2):
        out = folder / f"jobs{n}"
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "evlog", "process", *map(str, inputs), "-o", str(out),
             "--jobs", str(n), "-q"],
            check=True, stdout=subprocess.DEVNULL,
        )  # fmt: skip
        times[n] = time.perf_counter() - start
    print("two corridor recordings")
    print(f"  --jobs 1   {times[1]:6.2f} s")
    print(f"  --jobs 2   {times[2]:6.2f} s")
    print(f"  throughput --jobs 2 / --jobs 1   {times[1] / times[2]:5.2f} x   (goal >= 1.7)")
    return {"jobs1_s": times[1], "jobs2_s": times[2]}


def big_grid(repeats: int = 10) -> dict[str, float]:
    """One filter step on 2000 x 2000 cells."""
    shape = (2000, 2000)
    rng = np.random.default_rng(0)
    f = EvidentialFilter(shape)
    grid = random_perception(rng, (200, 200))
    m_p = np.tile(grid, (10, 10, 1))  # a varied perception, built cheaply
    perception = PerceptionGrid.from_masses(m_p)
    f.step(perception, 0.0)  # decay per second: frames 0.1 s apart
    steps = []
    for frame in range(1, repeats + 1):
        start = time.perf_counter()
        f.step(perception, frame * 0.1)
        steps.append(time.perf_counter() - start)
    state, counter = f.planes(copy=False), f.counter()
    copies = []
    state_copy, counter_copy = np.empty_like(state), np.empty_like(counter)
    for _ in range(repeats):
        start = time.perf_counter()
        np.copyto(state_copy, state)
        np.copyto(counter_copy, counter)
        copies.append(time.perf_counter() - start)
    step, copy = statistics.median(steps), statistics.median(copies)
    megabytes = (state.nbytes + counter.nbytes) / 2**20
    print("filter step on 2000 x 2000 cells (100 m x 100 m at 5 cm)")
    print(f"  evlog step        {step * 1e3:8.2f} ms")
    print(f"  copy of state     {copy * 1e3:8.2f} ms   step / copy {step / copy:5.2f} x")
    print(f"  state             {megabytes:8.1f} MiB")
    return {"big_step_s": step, "big_copy_s": copy}


def main() -> dict[str, float]:
    """All three; the memory figure simulates a 10x corridor first (a few minutes)."""
    figures = big_grid()
    with tempfile.TemporaryDirectory() as scratch:
        figures |= jobs(Path(scratch))
        figures |= memory(Path(scratch))
    return figures


if __name__ == "__main__":
    main()
