"""`drake-snake demo` / `run` end to end, and scenario files that are rejected."""

import subprocess
import sys
from pathlib import Path

import pytest

from drake_snake.scenario import load_scenario, scenario_dir


def _cli(args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_demo_end_to_end_writes_its_files(tmp_path):
    html = tmp_path / "replay" / "demo.html"
    out = _cli(["demo", "--duration", "0.3", "--html", str(html)], cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert html.is_file() and html.stat().st_size > 100_000
    png = tmp_path / "out" / "joint_angles.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "real-time factor" in out.stdout
    assert "SceneGraph min clearance" in out.stdout
    assert "%" not in out.stderr  # no progress line: stderr is a pipe, not a terminal


def test_run_without_meshcat_writes_only_the_plot(tmp_path):
    path = Path(scenario_dir()) / "straight_roll.yaml"
    out = _cli(["run", str(path), "--duration", "0.2", "--no-meshcat"], cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert not list(tmp_path.glob("out/*.html"))
    assert list(tmp_path.glob("out/*.png"))


def test_scenario_with_an_unknown_key_is_rejected_naming_it(tmp_path):
    text = (Path(scenario_dir()) / "curved_pipe.yaml").read_text(encoding="utf-8")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\nsurprise_key: 3\n", encoding="utf-8")
    with pytest.raises(Exception, match="surprise_key"):
        load_scenario(bad)
    out = _cli(["run", str(bad), "--duration", "0.1", "--no-meshcat"], cwd=tmp_path)
    assert out.returncode != 0
    assert "surprise_key" in out.stderr
