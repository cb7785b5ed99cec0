"""`drake-snake demo` / `run` / `bench` end to end, and scenario files that are rejected."""

import io
import os
import re
import signal
import subprocess
import sys
import time
from base64 import b64decode
from pathlib import Path

import pytest

from drake_snake.demo import format_summary
from drake_snake.progress import Progress
from drake_snake.scenario import load_scenario, scenario_dir


def _meshcat_paths(html):
    """The scene paths in a Meshcat HTML replay (its messages are base64 msgpack)."""
    paths = set()
    for blob in re.findall(r"base64,([A-Za-z0-9+/=]+)", html):
        paths.update(m.decode() for m in re.findall(rb"/drake[A-Za-z0-9_/.\-]*", b64decode(blob)))
    return paths


def _cli(args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_demo_writes_where_it_is_told_and_says_when_no_waypoint_was_reached(tmp_path):
    out = _cli(
        ["demo", "--duration", "0.3", "--out", "results", "--png", "plots/q.png"], cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    html = tmp_path / "results" / "demo.html"
    assert html.is_file() and html.stat().st_size > 100_000
    # ApplyVisualizationConfig: the illustration layer and the proximity layer (the
    # capsules and wall boxes the clearances are measured on, hidden until toggled)
    paths = _meshcat_paths(html.read_text(encoding="utf-8"))
    assert "/drake/illustration/snake_arm/link_0" in paths
    assert "/drake/proximity/snake_arm/link_0" in paths
    assert "/drake/proximity/pipe_contact_0" in paths  # what the plant's contact steps on
    assert "/drake/clearance/pipe_wall_0" in paths  # the wall the clearances are measured on
    assert "/drake/clearance/snake_arm/link_0" in paths
    assert (tmp_path / "plots" / "q.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "out").exists()
    assert "Meshcat: http://localhost:" in out.stdout
    assert "real-time factor" in out.stdout
    assert "SceneGraph min clearance" in out.stdout
    # 0.3 s ends before the first waypoint's hold (0.5 s): said in words, no NaN
    assert "no waypoint reached in 0.3 s" in out.stdout
    assert "nan" not in out.stdout.lower()
    # stderr is a pipe here, not a terminal: no progress line
    assert "%" not in out.stderr


def test_run_with_method_and_without_meshcat_writes_only_the_plot(tmp_path):
    path = Path(scenario_dir()) / "straight_roll.yaml"
    out = _cli(
        ["run", str(path), "--duration", "0.6", "--no-meshcat", "--method", "dls"], cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr
    assert not list(tmp_path.glob("out/*.html"))
    assert (tmp_path / "out" / "straight_roll_joint_angles.png").is_file()
    assert "scenario straight_roll (method dls)" in out.stdout
    assert "(2 of 61 waypoints)" in out.stdout


def _start_ignoring_sigint():
    # what a job started in the background of a non-interactive shell inherits
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("sigint", ["default", "inherited_ignored"])
def test_keep_open_keeps_meshcat_up_until_ctrl_c(tmp_path, sigint):
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_snake.cli", "run", "obstacle", "--duration", "0.05",
         "--keep-open", "--realtime", "1.0", "--no-progress"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_start_ignoring_sigint if sigint == "inherited_ignored" else None,
    )  # fmt: skip
    try:
        lines = []
        deadline = time.monotonic() + 600
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            assert line, f"exited early: {proc.wait()} {proc.stderr.read()[-3000:]}"
            lines.append(line)
            if "press Ctrl-C" in line:
                break
        assert "Meshcat stays open at http://localhost:" in lines[-1]
        time.sleep(0.5)
        assert proc.poll() is None  # still serving
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "closed" in rest
    assert "scenario obstacle" in "".join(lines)


def test_bench_help_lists_the_benchmarks_own_options(tmp_path):
    out = _cli(["bench", "--help"], cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    for option in ("--quick", "--out", "--methods", "--no-progress"):
        assert option in out.stdout


def test_realtime_rate_reaches_the_simulator():
    from drake_snake.demo import run_scenario

    scenario = load_scenario("obstacle")
    scenario.simulator_config.target_realtime_rate = 4.0
    s = run_scenario(scenario, duration=0.02, meshcat=False, progress=False)
    assert s["target_realtime_rate"] == 4.0
    assert s["waypoints_measured"] == 0
    assert "no waypoint reached" in format_summary(s)


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_drawn_on_a_terminal_only():
    tty, pipe = _Tty(), io.StringIO()
    for stream in (tty, pipe):
        bar = Progress("x", stream=stream)
        bar.start("run", 1.0, percent=True)
        bar.update(0.5)
        bar.finish()
    assert " 50%" in tty.getvalue() and "100%" in tty.getvalue()
    assert pipe.getvalue() == ""
    off = _Tty()
    bar = Progress("x", stream=off, enabled=False)  # --no-progress
    bar.start("run", 1.0, percent=True)
    bar.finish()
    assert off.getvalue() == ""


def test_scenario_with_an_unknown_key_is_rejected_naming_it(tmp_path):
    text = (Path(scenario_dir()) / "curved_pipe.yaml").read_text(encoding="utf-8")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\nsurprise_key: 3\n", encoding="utf-8")
    with pytest.raises(ValueError, match="surprise_key"):
        load_scenario(bad)
    out = _cli(["run", str(bad), "--duration", "0.1", "--no-meshcat"], cwd=tmp_path)
    assert out.returncode != 0
    assert "surprise_key" in out.stderr


def test_no_matplotlib_backend_switch(tmp_path):
    """Writing the plot leaves the process's matplotlib backend alone."""
    code = (
        "import matplotlib, numpy as np\n"
        "matplotlib.use('svg')\n"
        "from drake_snake.visualization import plot_joint_angles\n"
        "plot_joint_angles(np.arange(3.0), np.zeros((3, 4)), 'q.png')\n"
        "print(matplotlib.get_backend())\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"
    assert (tmp_path / "q.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
