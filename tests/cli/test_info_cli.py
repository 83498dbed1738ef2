"""``evlog info`` for scripts: exit 1 when it reports a PROBLEM, and the
same --config and --set as process, with did-you-mean."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from evlog.cli import cli
from tests.recording.recordings import Spec, write
from tests.recording.test_summary import recording

STRING = "std_msgs/msg/String"
SAMPLES = Path(__file__).resolve().parents[2] / "sample_data"


def invoke(*args: str | Path) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, [str(a) for a in args])
    return result.exit_code, result.stdout, result.stderr


def test_every_sample_is_fine_and_exits_0() -> None:
    for sample in ("paper.mcap", "paper.bag", "paper_ros2", "corridor.mcap"):
        code, out, err = invoke("info", SAMPLES / sample)
        assert code == 0, (sample, err)
        assert "PROBLEM" not in out
        assert err == ""


def test_a_problem_exits_1_after_the_whole_summary(tmp_path: Path) -> None:
    """Two people topics: which one is a PROBLEM until one is named."""
    path = recording(tmp_path, two_people=True)
    code, out, err = invoke("info", path)
    assert code == 1
    assert "  humans: PROBLEM: several topics can be the humans input: /people, /people2" in out
    assert "/chatter" in out  # the summary is printed whole
    assert err == f"evlog: {path}: 1 PROBLEM (humans): evlog process would not run as is\n"


def test_set_and_config_pick_the_topic_as_process_does(tmp_path: Path) -> None:
    path = recording(tmp_path)
    code, out, _ = invoke("info", path, "--set", "inputs.depth=/scan2")
    assert code == 0
    assert "depth: /scan2 (inputs.depth)" in out
    config = tmp_path / "evlog.yaml"
    config.write_text("inputs:\n  depth: /scan\nfilter:\n  gamma: 0.3\n")
    code, out, _ = invoke("info", path, "--config", config)
    assert code == 0
    assert "depth: /scan (inputs.depth)" in out


def test_bad_settings_are_refused_like_process_refuses_them(tmp_path: Path) -> None:
    path = recording(tmp_path)
    for args, message in [
        (["--set", "inputs.dpeth=/scan"], "did you mean 'inputs.depth'?"),
        (["--set", "filter.gama=0.2"], "did you mean 'filter.gamma'?"),
        (["--set", "audio.cone=0"], "audio.cone must be in (0, 360] degrees, got 0"),
        (["--set", "nonsense"], "KEY=VALUE"),
    ]:
        code, _, err = invoke("info", path, *args)
        assert code == 2, (args, err)
        assert message in err, (args, err)
        assert len(err.strip().splitlines()) == 1
        process_code, _, process_err = invoke("process", path, "-o", tmp_path / "r.mcap", *args)
        assert process_code == 2
        assert process_err == err  # the very same line
    bad = tmp_path / "bad.yaml"
    bad.write_text("filter:\n  gamma: 0.2\n  gamma: 0.3\n")
    code, _, err = invoke("info", path, "--config", bad)
    assert code == 2
    assert str(bad) in err


def test_process_exits_2_when_a_setting_must_choose_the_topic(tmp_path: Path) -> None:
    """Two people topics, or a named topic the recording lacks: a usage error, whose
    message names the key; a recording with no depth topic stays a failure (exit 1)."""
    path = recording(tmp_path, two_people=True)
    out = tmp_path / "run.mcap"
    code, _, err = invoke("process", path, "-o", out)
    assert code == 2, err
    assert "several topics can be the humans input: /people, /people2" in err
    assert "--set inputs.humans=/people" in err
    code, _, err = invoke("process", path, "-o", out, "--set", "inputs.humans=/people")
    assert code == 0, err
    code, _, err = invoke("process", path, "-o", out, "--force", "--set", "inputs.depth=/lidar")
    assert code == 2, err
    assert "inputs.depth names topic '/lidar', which the recording does not hold" in err
    code, _, err = invoke("process", path, "-o", out, "--force", "--set", "inputs.depth=/chatter")
    assert code == 2, err
    no_depth = write(tmp_path, "mcap", [Spec("/chatter", STRING, 2, {"data": "x"})], name="bare")
    code, _, err = invoke("process", no_depth, "-o", out, "--force")
    assert code == 1, err
    assert "no depth topic" in err
