"""Recordings damaged under evlog's feet: a real second process changes the file while
a real evlog process reads it; exit codes, messages and what is left behind."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from tests.recording.damage import chunks, drive, flip
from tests.recording.recordings import write


def _wait_for_output(folder: Path, child: subprocess.Popen[str]) -> None:
    """Until the run has started writing (its first file in ``folder``), while it reads."""
    deadline = time.monotonic() + 120
    while not any(folder.iterdir()):
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline, "the run never started writing"
        time.sleep(0.02)


def test_a_bag_cut_while_it_is_read_exits_1_naming_it_and_leaves_nothing(tmp_path: Path) -> None:
    # a bag whose index is lost is read from the start, twice (its topics, then its
    # frames): mapped into memory, a cut while it was read killed evlog with SIGBUS
    # (exit 135, no message, a temporary output left behind)
    source = write(tmp_path, "ros1", drive(frames=3000, beams=360, noise=0.01), compression="lz4")
    bag = tmp_path / "cut.bag"
    bag.write_bytes(source.read_bytes()[: source.stat().st_size * 9 // 10])
    out = tmp_path / "out"
    out.mkdir()
    child = subprocess.Popen(
        [sys.executable, "-m", "evlog", "process", str(bag), "-o", str(out / "run.mcap")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    _wait_for_output(out, child)
    subprocess.run(["truncate", "-s", "100000", str(bag)], check=True)  # another process
    _, err = child.communicate(timeout=300)
    assert child.returncode == 1, err
    assert f"{bag}: the file changed while it was read" in err
    assert "Traceback" not in err
    assert list(out.iterdir()) == []


SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def test_replaying_a_bag_says_it_is_no_run(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "evlog", "replay", str(SAMPLES / "paper.bag"),
         "-o", str(tmp_path / "out.mcap")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert "paper.bag: not an evlog run: not an MCAP file at all" in done.stderr
    assert "invalid magic" not in done.stderr
    assert "(35, 82, 79" not in done.stderr


def test_replaying_a_run_cut_to_a_few_bytes_says_so(tmp_path: Path) -> None:
    run = tmp_path / "run.mcap"
    run.write_bytes((SAMPLES / "paper.mcap").read_bytes()[:12])
    done = subprocess.run(
        [sys.executable, "-m", "evlog", "replay", str(run), "-o", str(tmp_path / "out.mcap")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert "run.mcap: not a readable MCAP file (it has 12 bytes, too few for an MCAP" in done.stderr
    assert "Errno" not in done.stderr


def test_a_recording_modified_since_its_run_names_both_files(tmp_path: Path) -> None:
    recording = tmp_path / "rec.mcap"
    recording.write_bytes((SAMPLES / "paper.mcap").read_bytes())
    run = tmp_path / "run.mcap"
    evlog = [sys.executable, "-m", "evlog"]
    subprocess.run([*evlog, "process", str(recording), "-o", str(run), "-q"], check=True)
    with recording.open("ab") as stream:
        stream.write(b"\0")  # another process appends to the recording
    done = subprocess.run(
        [*evlog, "replay", str(run), "-o", str(tmp_path / "again.mcap"), "--set", "audio.cone=30"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert f"{run} was made from another recording: 'rec.mcap'" in done.stderr
    assert f"{recording} has the input's name: it was modified since the run was made" in (
        done.stderr
    )


def test_a_recording_whose_depth_messages_are_all_lost_names_the_damage(tmp_path: Path) -> None:
    # every chunk after the first has a bad CRC: the index lists the scans, none reads
    path = write(tmp_path, "mcap", drive(), chunk_size=2048, compression="none")
    data = path.read_bytes()
    for offset, length in chunks(path)[1:]:
        data = flip(data, offset + length // 2)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data)
    done = subprocess.run(
        [sys.executable, "-m", "evlog", "process", str(bad), "-o", str(tmp_path / "run.mcap")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert done.returncode == 1, done.stderr
    assert f"{bad}: the depth topic '/scan' has no message that can be read: the file is " in (
        done.stderr
    )
    assert "unreadable (CRCValidationError" in done.stderr
