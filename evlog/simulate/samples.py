"""The bundled sample recordings: which scenario, in which format, under which name.

``make samples`` regenerates them, ``--check`` compares them: sample_data/README.md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError

from evlog.errors import EvlogError
from evlog.ros.typestore import ros2_typestore
from evlog.simulate.scenario_file import load_scenario
from evlog.simulate.simulation import simulate
from evlog.simulate.writers import RecordingFormat

__all__ = ["SAMPLES", "Sample", "differences", "main", "regenerate", "sample_dir"]


@dataclass(frozen=True, slots=True)
class Sample:
    """One bundled recording: ``sample_data/<output>`` from ``<scenario>.yaml``."""

    scenario: str
    format: RecordingFormat
    output: str


SAMPLES: tuple[Sample, ...] = (
    Sample("paper", RecordingFormat.MCAP, "paper.mcap"),
    Sample("paper", RecordingFormat.ROS2, "paper_ros2"),
    Sample("paper", RecordingFormat.ROS1, "paper.bag"),
    Sample("corridor", RecordingFormat.MCAP, "corridor.mcap"),
    Sample("occlusion", RecordingFormat.MCAP, "occlusion.mcap"),
    Sample("depth_camera", RecordingFormat.MCAP, "depth_camera.mcap"),
)


def sample_dir() -> Path:
    """``sample_data/`` of the source tree this package runs from."""
    return Path(__file__).resolve().parents[2] / "sample_data"


def regenerate(scenarios: Path, out: Path) -> list[Path]:
    """Write every sample of :data:`SAMPLES` from ``scenarios`` into ``out``."""
    written = []
    for sample in SAMPLES:
        scenario = load_scenario(scenarios / f"{sample.scenario}.yaml")
        summary = simulate(scenario, out / sample.output, fmt=sample.format, force=True)
        written.append(summary.path)
    return written


def _messages(path: Path) -> list[tuple[str, str, int, bytes]]:
    """``(topic, type, log time, serialized message)`` of every message of ``path``."""
    with AnyReader([path], default_typestore=ros2_typestore()) as reader:
        return [
            (connection.topic, connection.msgtype, timestamp, bytes(raw))
            for connection, timestamp, raw in reader.messages()
        ]


def _same(left: Path, right: Path) -> bool:
    try:
        return _messages(left) == _messages(right)
    except (AnyReaderError, EvlogError, OSError) as err:  # a damaged sample
        print(f"{right}: cannot be read: {err}", file=sys.stderr)
        return False


def differences(directory: Path) -> list[str]:
    """The samples in ``directory`` that are missing or differ from a fresh run.

    The recordings are golden files: a change to the simulation that alters them regenerates
    them in the same commit. Topics, types, log times and serialized messages are compared,
    not container bytes, so that another zstd, sqlite or mcap version does not make a sample
    stale.
    """
    with tempfile.TemporaryDirectory(prefix="evlog-samples-") as scratch:
        regenerate(directory, Path(scratch))
        return [
            sample.output
            for sample in SAMPLES
            if not (directory / sample.output).exists()
            or not _same(Path(scratch) / sample.output, directory / sample.output)
        ]


def main(argv: list[str] | None = None) -> int:
    """Regenerate (or ``--check``) the samples; the exit status of the command."""
    parser = argparse.ArgumentParser(
        prog="python -m evlog.simulate.samples", description=__doc__.splitlines()[0]
    )
    parser.add_argument("directory", nargs="?", type=Path, default=sample_dir())
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args(argv)
    if args.check:
        stale = differences(args.directory)
        for name in stale:
            print(f"{args.directory / name} is stale: run `make samples`", file=sys.stderr)
        return 1 if stale else 0
    for path in regenerate(args.directory, args.directory):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
