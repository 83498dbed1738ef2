"""A Ctrl-C swallowed by the code it landed in (numba's compiler does) still stops the run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from evlog.config import load_config
from evlog.evidence import EvidentialFilter
from evlog.interrupts import (
    Terminated,
    deferred,
    raise_if_interrupted,
    terminate_as_interrupt,
)
from evlog.pipeline import process_recording


def _swallowing_step(signum: int) -> Any:
    original = EvidentialFilter.step
    calls = {"n": 0}

    def step(self: EvidentialFilter, *args: Any, **kwargs: Any) -> Any:
        calls["n"] += 1
        if calls["n"] == 3:
            try:  # the signal lands here and is swallowed, as by numba's compiler
                os.kill(os.getpid(), signum)
                time.sleep(1.0)
            except KeyboardInterrupt:
                pass
        return original(self, *args, **kwargs)

    return step, calls


@pytest.mark.parametrize(
    ("signum", "kind"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)]
)
def test_a_swallowed_interrupt_still_stops_the_run_and_leaves_nothing(
    recordings: dict[str, Path],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    signum: int,
    kind: type[KeyboardInterrupt],
) -> None:
    step, calls = _swallowing_step(signum)
    monkeypatch.setattr(EvidentialFilter, "step", step)
    target = tmp_path / "run.mcap"
    with pytest.raises(kind), terminate_as_interrupt():
        process_recording(
            recordings["mcap"], target, load_config(), csv_dir=tmp_path / "csv", force=False
        )
    assert calls["n"] == 3  # it stopped at the next frame, not at the end
    assert list(tmp_path.iterdir()) == []


def _swallow_a_ctrl_c_then_ask() -> None:
    with terminate_as_interrupt():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        raise_if_interrupted()


def test_a_new_block_starts_uninterrupted() -> None:
    with pytest.raises(KeyboardInterrupt):
        _swallow_a_ctrl_c_then_ask()
    with terminate_as_interrupt():
        raise_if_interrupted()  # nothing pending


_FINALIZER_INTERRUPTED = """
import signal
from evlog.interrupts import raise_if_interrupted, terminate_as_interrupt

class SignalledWhenCollected:
    def __del__(self):
        signal.raise_signal(signal.SIGINT)

try:
    with terminate_as_interrupt():
        SignalledWhenCollected()  # collected at once: the Ctrl-C lands in its __del__
        print("went on")
        raise_if_interrupted()
except KeyboardInterrupt:
    print("stopped")
"""


def test_an_interrupt_python_cannot_raise_is_quiet_and_still_stops() -> None:
    """Python cannot raise from a finalizer or a weakref callback (an import lock's,
    while evlog starts): it prints "Exception ignored in ..." and a traceback. evlog's
    interrupt there prints nothing, and the next check raises it."""
    done = subprocess.run(
        [sys.executable, "-c", _FINALIZER_INTERRUPTED], capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ["went", "on", "stopped"]
    assert done.stderr == ""


def _interrupted_inside_deferred(seen: list[str]) -> None:
    with terminate_as_interrupt(), deferred():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)
        seen.append("the block went on")  # no KeyboardInterrupt inside the block
    seen.append("not reached")


def test_a_deferred_block_runs_to_its_end_then_the_interrupt_is_raised() -> None:
    seen: list[str] = []
    with pytest.raises(KeyboardInterrupt):
        _interrupted_inside_deferred(seen)
    assert seen == ["the block went on"]


def test_nothing_is_pending_after_the_block(recordings: dict[str, Path], tmp_path: Path) -> None:
    with pytest.raises(KeyboardInterrupt):
        _swallow_a_ctrl_c_then_ask()
    raise_if_interrupted()  # outside any block: nothing pending
    summary = process_recording(recordings["mcap"], tmp_path / "run.mcap", load_config())
    assert summary.frames == 26
