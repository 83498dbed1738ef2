"""Start-up: building the command line loads none of the heavy libraries.

``evlog --version``, ``--help``, every command's ``--help`` and shell completion
import only click and evlog's command modules; matplotlib (pictures: ``export``)
and numba (the compiled kernels: a kernel's first call) are imported by the commands
that use them, when they run: ``info``, ``check`` and a CSV export never load numba.
Each check runs in a fresh interpreter, since this test session has long imported
everything. (How long ``evlog info`` takes to start is measured by ``make bench``.)
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from evlog.cli import cli
from evlog.cli.export import FORMATS as EXPORT_FORMATS
from evlog.cli.simulate import FORMATS as SIMULATE_FORMATS

HEAVY = ("matplotlib", "numba")
COMMANDS = ("process", "replay", "export", "check", "info", "simulate")


def run_python(code: str, env: dict[str, str] | None = None) -> tuple[list[str], str]:
    """The heavy top-level packages in ``sys.modules`` after running ``code``, and
    what ``code`` printed."""
    script = (
        "import json, sys\n"
        f"{code}\n"
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        timeout=120,
    )
    *printed, last = done.stdout.strip().splitlines()
    loaded: list[str] = json.loads(last)
    return loaded, "\n".join(printed)


def loaded_after(code: str) -> list[str]:
    """The heavy top-level packages in ``sys.modules`` after running ``code``."""
    return run_python(code)[0]


def invoking(*args: str) -> str:
    """Code that runs ``evlog ARGS`` in-process, as the ``evlog`` script does."""
    return (
        "from evlog.cli import cli\n"
        "try:\n"
        f"    cli({list(args)!r}, prog_name='evlog')\n"
        "except SystemExit as exit:\n"
        "    assert exit.code in (0, None), exit.code\n"
    )


def test_importing_the_cli_loads_no_heavy_library() -> None:
    assert loaded_after("import evlog.cli") == []


def test_the_check_itself_sees_a_heavy_import() -> None:
    """The probe works: running a kernel loads numba."""
    code = (
        "import numpy as np\n"
        "from evlog.evidence.comparison import estimate_difference\n"
        "a, label = np.zeros((8, 4), np.float32), np.zeros(4, np.uint8)\n"
        "estimate_difference(a, a, label, label)"
    )
    assert "numba" not in loaded_after(code.rsplit("\n", 1)[0])  # imported, not yet run
    assert "numba" in loaded_after(code)
    assert "matplotlib" in loaded_after("import evlog.export.pictures")


@pytest.fixture(scope="module")
def paper_run(recordings: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("startup")
    shutil.copy(recordings["mcap"], out / "paper.mcap")
    args = ["process", str(out / "paper.mcap"), "-o", str(out / "paper.run.mcap"), "-q"]
    assert CliRunner().invoke(cli, args).exit_code == 0
    return out / "paper.run.mcap"


EXPECT = Path(__file__).resolve().parents[2] / "sample_data" / "paper.expect.yaml"


@pytest.mark.parametrize(
    "command",
    [
        ("info", "{recording}"),
        ("info", "{run}"),
        ("check", "{run}", "--expect", str(EXPECT), "--recording", "{recording}"),
        ("export", "{run}", "-o", "{out}/csv", "--format", "csv", "--cell", "36,28"),
        ("export", "{run}", "-o", "{out}/layout", "--format", "foxglove-layout"),
    ],
)
def test_commands_that_need_no_kernel_do_not_load_numba(
    paper_run: Path, command: tuple[str, ...]
) -> None:
    names = {"recording": str(paper_run.parent / "paper.mcap"), "run": str(paper_run)}
    names["out"] = str(paper_run.parent)
    args = [word.format(**names) for word in command]
    loaded, _ = run_python(invoking(*args))
    assert "numba" not in loaded, args


LOADED_BY_BAGS = (
    "rosbags.typesys.stores.ros",  # a distribution's type store (ros2_humble, ros1_noetic)
    "rosbags.highlevel",  # rosbags' bag readers and their storage plugins
    "importlib.metadata",  # the plugins' entry points, and evlog.__version__
)


def test_info_on_an_mcap_loads_no_type_store_no_bag_reader_no_metadata() -> None:
    """The file's ros2msg schemas define its topics' types, and it is no bag: rosbags'
    humble store, its bag readers and importlib.metadata (most of ``info``'s start-up)
    stay unloaded. A bag folder (this sample embeds no definitions) loads them."""
    script = (
        "import sys\n"
        + invoking("info", str(EXPECT.parent / "{name}"))
        + f"print(sorted(p for p in {LOADED_BY_BAGS!r}"
        + " if any(m.startswith(p) for m in sys.modules)))"
    )
    _, printed = run_python(script.format(name="paper.mcap"))
    assert printed.rsplit("\n", 1)[-1] == "[]"
    _, printed = run_python(script.format(name="paper_ros2"))
    assert printed.rsplit("\n", 1)[-1] == str(sorted(LOADED_BY_BAGS))  # the probe sees them


NOT_FOR_INFO = (
    "yaml",  # read for a --config file or a --set value only
    "ctypes.util",  # finding the C library runs ldconfig: the allocator needs none of it
    "evlog.recording.frames",  # the frame composer and what it drives: info reads topics
    "evlog.recording.placer",
    "evlog.recording.synchronizer",
    "evlog.odometry.scan_matching",  # matching scans, when a recording's poses are estimated
    "evlog.sensors.audio",  # the sensor models and the filter's fusion: process and replay
    "evlog.sensors.video",
    "evlog.evidence.refinement",
    "evlog.pipeline",
    "evlog.output.run_writer",
)


def not_for_info_loaded(*options: str) -> list[str]:
    """The modules of :data:`NOT_FOR_INFO` loaded by ``evlog info paper.mcap OPTIONS``,
    run as the ``evlog`` script runs it (``evlog.cli.main``)."""
    script = (
        "import sys\n"
        "from evlog.cli import main\n"
        f"sys.argv = ['evlog', 'info', {str(EXPECT.parent / 'paper.mcap')!r}, *{options!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit as exit:\n"
        "    assert exit.code in (0, None), exit.code\n"
        f"print(json.dumps([m for m in {NOT_FOR_INFO!r} if m in sys.modules]))"
    )
    _, printed = run_python(script)
    loaded: list[str] = json.loads(printed.rsplit("\n", 1)[-1])
    return loaded


def test_info_on_a_recording_loads_no_frame_reading_no_sensor_model_no_yaml() -> None:
    """``evlog info`` reads a recording's topics, and its packages import only what that
    needs (docs/architecture.md#start-up): not the frame composer, the scan matcher,
    the sensor models or the filter's fusion, and no YAML without a --config or --set."""
    assert not_for_info_loaded("--set", "inputs.depth=/scan") == ["yaml"]  # the probe sees it
    assert not_for_info_loaded() == []


@pytest.mark.parametrize("args", [("--version",), ("--help",), *((c, "--help") for c in COMMANDS)])
def test_version_and_help_load_no_heavy_library(args: tuple[str, ...]) -> None:
    loaded, printed = run_python(invoking(*args))
    assert printed  # the version or the help text
    assert loaded == []


def test_shell_completion_loads_no_heavy_library() -> None:
    import os  # noqa: PLC0415  (only this test needs the environment)

    env = {**os.environ, "_EVLOG_COMPLETE": "bash_complete", "COMP_WORDS": "evlog pro"}
    env["COMP_CWORD"] = "1"
    loaded, printed = run_python(invoking() + "print()\n", env)
    assert "plain,process" in printed  # click completed "pro"
    assert loaded == []


def test_check_loads_neither_matplotlib_nor_the_simulation() -> None:
    """``evlog check`` reads ground truth without ``evlog.simulate`` or pictures."""
    script = "import evlog.check, sys\nassert 'evlog.simulate' not in sys.modules"
    assert "matplotlib" not in loaded_after(script)


def test_the_named_formats_are_the_enums() -> None:
    from evlog.export import ExportFormat  # noqa: PLC0415
    from evlog.simulate import RecordingFormat  # noqa: PLC0415

    assert tuple(f.value for f in ExportFormat) == EXPORT_FORMATS
    assert tuple(f.value for f in RecordingFormat) == SIMULATE_FORMATS
    assert RecordingFormat(SIMULATE_FORMATS[0]) is RecordingFormat.MCAP
