"""A run that measured its waypoints while the command was still rate-limited says so,
names the settings to change, and ``drake-snake run --strict`` exits 1 on it."""

import textwrap

import pytest

from drake_snake.cli import main
from drake_snake.demo import format_summary, run_scenario, summary_warnings
from drake_snake.scenario import load_scenario

#: two poses of the paper arm 0.53 m and 28.5 deg apart (FK of q = [0.05, 0.03] x 10
#: and [0.10, 0.03] x 10)
POSES = """
targets:
  kind: poses
  poses:
    - translation: [1.87155, 0.53218, -0.32119]
      rotation: !Rpy {deg: [3.93611, 16.56189, 29.43294]}
    - translation: [1.60484, 0.99267, -0.3035]
      rotation: !Rpy {deg: [7.38689, 14.77555, 58.66296]}
"""


def _scenario(tmp_path, name, timing):
    path = tmp_path / f"{name}.yaml"
    path.write_text(textwrap.dedent(POSES) + textwrap.dedent(timing), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def hurried(tmp_path_factory):
    # 0.1 s per segment at 0.2 rad/s: a joint moves at most 0.02 rad before the
    # second waypoint is measured
    path = _scenario(
        tmp_path_factory.mktemp("hurried"),
        "hurried",
        """
        controller: {max_joint_speed: 0.2}
        segment_duration: 0.1
        """,
    )
    return path, run_scenario(load_scenario(path), meshcat=False, progress=False)


def test_a_rate_limited_waypoint_is_named_with_the_settings_to_change(hurried):
    _, s = hurried
    assert s["rate_limited_waypoints"] == [1]
    (warning,) = summary_warnings(s)
    assert "still moving at the speed limit" in warning
    assert "segment_duration (now 0.1 s)" in warning
    assert "max_joint_speed (now 0.2 rad/s)" in warning
    assert "WARNING: 1 of 2 waypoints" in format_summary(s)


def test_strict_exits_nonzero_on_a_rate_limited_run(hurried, capsys):
    path, _ = hurried
    args = ["run", str(path), "--no-meshcat", "--no-progress", "--out", str(path.parent)]
    assert main([*args, "--strict"]) == 1
    assert "exit status 1" in capsys.readouterr().err
    # without --strict the run reports and exits 0
    assert main(args) == 0
    assert "WARNING" in capsys.readouterr().out


def test_a_run_given_time_to_settle_has_no_warning(tmp_path):
    path = _scenario(tmp_path, "patient", "segment_duration: 1.0\n")
    s = run_scenario(load_scenario(path), meshcat=False, progress=False)
    assert s["rate_limited_waypoints"] == []
    assert summary_warnings(s) == []
    args = ["run", str(path), "--no-meshcat", "--no-progress", "--out", str(tmp_path)]
    assert main([*args, "--strict"]) == 0
