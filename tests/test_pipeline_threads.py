"""No run leaves its writer thread behind: not a failed, a strict or an interrupted one.

The run MCAP is written by a thread (``evlog-writer``) that holds the queued grids;
a run that stops early must stop and join it, for process and replay alike, however
it stops: an error, ``--strict``, or Ctrl-C (a real SIGINT, raised in the main
thread while frames go by). Each case runs three times in a row, as a batch or a
notebook would, and then no writer thread may be left.
"""

from __future__ import annotations

import copy
import math
import signal
import threading
from collections.abc import Callable
from pathlib import Path

import pytest

from evlog.config import load_config
from evlog.errors import RecordingError
from evlog.pipeline import Progress, StrictError, process_recording
from evlog.run_replay import replay
from tests.recording.damage import drive
from tests.recording.recordings import Spec, write

WRITER: str = "evlog-writer"


def writer_threads() -> set[threading.Thread]:
    return {t for t in threading.enumerate() if t.name == WRITER and t.is_alive()}


def interrupt_at(frame: int) -> Progress:
    """A progress callback that sends this process SIGINT once ``frame`` frames are done."""

    def progress(frames: int, stamp: float) -> None:
        if frames == frame:
            signal.raise_signal(signal.SIGINT)

    return progress


def three_times(run: Callable[[int], object], error: type[BaseException]) -> None:
    """``run(i)`` fails with ``error`` three times; no writer thread is left after any."""
    before = writer_threads()
    for attempt in range(3):
        with pytest.raises(error):
            run(attempt)
        assert writer_threads() - before == set(), f"attempt {attempt}: a writer thread lives on"


def scan_at(specs: list[Spec], index: int) -> Spec:
    return [spec for spec in specs if spec.topic == "/scan"][index]


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("clean"), "mcap", drive(frames=8))


@pytest.fixture(scope="module")
def one_bad_reading(tmp_path_factory: pytest.TempPathFactory) -> Path:
    specs = copy.deepcopy(drive(frames=8))
    scan_at(specs, 5).fields["ranges"][:1] = [math.nan]
    return write(tmp_path_factory.mktemp("bad"), "mcap", specs)


@pytest.fixture(scope="module")
def all_refused(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every depth message is refused by the sensor models (range_max inf, no
    video.max_range): the writer exists, then the run fails with no frame made."""
    specs = copy.deepcopy(drive(frames=4))
    for i in range(4):
        scan_at(specs, i).fields["range_max"] = math.inf
    return write(tmp_path_factory.mktemp("refused"), "mcap", specs)


def test_the_writer_thread_ends_with_a_complete_run(clean: Path, tmp_path: Path) -> None:
    before = writer_threads()
    summary = process_recording(clean, tmp_path / "run.mcap", load_config())
    assert summary.frames == 8
    assert writer_threads() - before == set()


def test_a_failed_process_leaves_no_writer_thread(all_refused: Path, tmp_path: Path) -> None:
    def run(attempt: int) -> object:
        return process_recording(all_refused, tmp_path / f"{attempt}.mcap", load_config())

    three_times(run, RecordingError)
    assert list(tmp_path.iterdir()) == []


def test_a_strict_failed_process_leaves_no_writer_thread(
    one_bad_reading: Path, tmp_path: Path
) -> None:
    def run(attempt: int) -> object:
        target = tmp_path / f"{attempt}.mcap"
        return process_recording(one_bad_reading, target, load_config(), strict=True)

    three_times(run, StrictError)
    assert list(tmp_path.iterdir()) == []


def test_an_interrupted_process_leaves_no_writer_thread(clean: Path, tmp_path: Path) -> None:
    def run(attempt: int) -> object:
        target, csv_dir = tmp_path / f"{attempt}.mcap", tmp_path / f"csv{attempt}"
        config = load_config(overrides=["timeline.cells=[[10, 10]]"])
        return process_recording(clean, target, config, csv_dir=csv_dir, progress=interrupt_at(3))

    three_times(run, KeyboardInterrupt)
    assert list(tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def runs(clean: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Runs of the clean drive: with its perception grids, and without them."""
    folder = tmp_path_factory.mktemp("runs")
    made = {"run": folder / "run.mcap", "no_perception": folder / "no_perception.mcap"}
    process_recording(clean, made["run"], load_config())
    overrides = ["output.perception=false"]
    process_recording(clean, made["no_perception"], load_config(overrides=overrides))
    return made


def test_a_failed_replay_leaves_no_writer_thread(runs: dict[str, Path], tmp_path: Path) -> None:
    """A filter-only replay of a run without perception grids fails at its first frame,
    after its writer started."""

    def run(attempt: int) -> object:
        return replay(runs["no_perception"], tmp_path / f"{attempt}.mcap")

    three_times(run, RecordingError)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("settings", "recording"),
    [(["filter.gamma=0.2"], False), (["video.max_range=3.0"], True)],
    ids=["filter-only", "from-the-recording"],
)
def test_an_interrupted_replay_leaves_no_writer_thread(
    runs: dict[str, Path], clean: Path, tmp_path: Path, settings: list[str], recording: bool
) -> None:
    def run(attempt: int) -> object:
        return replay(
            runs["run"],
            tmp_path / f"{attempt}.mcap",
            overrides=settings,
            recording=clean if recording else None,
            csv_dir=tmp_path / f"csv{attempt}",
            progress=interrupt_at(3),
        )

    three_times(run, KeyboardInterrupt)
    assert list(tmp_path.iterdir()) == []


def test_a_replay_without_output_writes_nothing_and_starts_no_thread(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    seen: list[set[threading.Thread]] = []

    def progress(frames: int, stamp: float) -> None:
        seen.append(writer_threads())

    before = writer_threads()
    result = replay(runs["run"], None, overrides=["filter.gamma=0.2"], progress=progress)
    assert result.summary.frames == 8
    assert all(threads - before == set() for threads in seen)
    assert len(seen) == 8
