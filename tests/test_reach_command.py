"""``drake-snake reach``'s options as a user sees them in the map it writes: the
margin and the feed range it was made with, the default folder, folders made on the
way, the seed, the worker count, and a scenario without a pipe."""

from __future__ import annotations

import json

import pytest

from drake_snake.cli import main
from drake_snake.scenario import load_scenario

FAST = ["--depths", "2", "--rolls", "2", "--workers", "1", "--no-progress"]


def _run(tmp_path, *extra):
    path = tmp_path / "r.json"
    argv = ["reach", "curved_pipe", *FAST, "--json", str(path), "--png", str(tmp_path / "r.png")]
    assert main([*argv, *extra]) == 0
    return json.loads(path.read_text())


def test_the_margin_is_the_scenarios_unless_given(tmp_path):
    default = _run(tmp_path, "--no-feed")
    assert default["clearance_margin_m"] == load_scenario("curved_pipe").controller.clearance_margin
    given = _run(tmp_path, "--no-feed", "--margin", "0.002")
    assert given["clearance_margin_m"] == 0.002


def test_the_feed_range_is_the_default_unless_given(tmp_path):
    # curved_pipe: the mouth 0.4 m ahead of the 2 m arm
    assert _run(tmp_path)["feed_range_m"] == pytest.approx([0.4 - 2.0, 0.4])
    given = _run(tmp_path, "--feed", "-0.5", "0.3")
    assert given["feed_range_m"] == [-0.5, 0.3]
    assert given["with_feed"] is not None
    assert _run(tmp_path, "--no-feed")["feed_range_m"] is None


def test_the_seed_is_recorded(tmp_path):
    assert _run(tmp_path, "--no-feed", "--seed", "7")["seed"] == 7


def test_the_worker_count_is_passed_on(tmp_path, monkeypatch):
    import drake_snake.reachability as reachability

    seen = {}
    real = reachability.reach_map

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(reachability, "reach_map", spy)
    _run(tmp_path, "--no-feed")
    assert seen["workers"] == 1 and seen["depths"] == 2 and seen["rolls"] == 2


def test_the_default_folder_is_out_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["reach", "curved_pipe", *FAST, "--no-feed"]) == 0
    assert (tmp_path / "out" / "curved_pipe_reach.json").is_file()
    assert (tmp_path / "out" / "curved_pipe_reach.png").is_file()


def test_the_folders_of_the_files_are_made(tmp_path):
    deep = tmp_path / "a" / "b" / "map.json"
    argv = ["reach", "curved_pipe", *FAST, "--no-feed", "--out", str(tmp_path / "o")]
    assert main([*argv, "--json", str(deep)]) == 0
    assert deep.is_file() and (tmp_path / "o" / "curved_pipe_reach.png").is_file()


def test_a_scenario_without_a_pipe_is_an_error_naming_it(capsys):
    assert main(["reach", "obstacle", *FAST]) == 2
    err = capsys.readouterr().err
    assert "'obstacle' has no pipe to map" in err


def test_no_progress_draws_no_bar_even_on_a_terminal(tmp_path, monkeypatch):
    """--no-progress: "no progress bar on stderr"; without it the bar is drawn on a
    terminal."""
    import io
    import sys

    class Tty(io.StringIO):
        def isatty(self):
            return True

    argv = ["reach", "curved_pipe", "--depths", "2", "--rolls", "2", "--workers", "1"]
    argv += ["--no-feed", "--out", str(tmp_path)]
    for extra, drawn in (([], True), (["--no-progress"], False)):
        tty = Tty()
        monkeypatch.setattr(sys, "stderr", tty)
        assert main([*argv, *extra]) == 0
        assert ("2/2 depths" in tty.getvalue()) is drawn, extra


@pytest.mark.parametrize("feed", [False, True])
def test_the_summary_states_the_maps_fractions_and_files(tmp_path, capsys, feed):
    """The printed summary: the depth and roll counts, the time the map took (no more
    than the command did), the fractions of the JSON it wrote (with the feed's only
    when mapped) and the two files."""
    import re
    import time

    path, png = tmp_path / "m.json", tmp_path / "m.png"
    argv = ["reach", "curved_pipe", *FAST, "--json", str(path), "--png", str(png)]
    t0 = time.perf_counter()
    assert main([*argv, *([] if feed else ["--no-feed"])]) == 0
    wall = time.perf_counter() - t0
    out = capsys.readouterr().out
    frac = json.loads(path.read_text())["reachable_fraction"]
    m = re.search(
        r"2 depths x 2 rolls in ([0-9.]+) s; reachable with the base fixed ([0-9.]+)%", out
    )
    assert m, out
    assert 0.0 <= float(m.group(1)) <= wall + 0.05
    assert float(m.group(2)) == pytest.approx(100 * frac["fixed_base"], abs=0.05)
    with_feed = re.search(r", with the feed ([0-9.]+)%", out)
    if feed:
        assert with_feed and float(with_feed.group(1)) == pytest.approx(
            100 * frac["with_feed"], abs=0.05
        )
    else:
        assert with_feed is None and frac["with_feed"] is None
        assert re.search(r"fixed [0-9.]+%\n", out)
    assert f"wrote {path} and {png}" in out


def test_the_sweep_measures_the_start_roll_about_the_path_frame():
    """The roll sweep starts "from the start shape's own roll": the roll of a tool pose
    about the path frame's x axis, from its y axis, wherever the frame stands."""
    import math

    import numpy as np
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_snake.reachability import _roll_of

    X_ref = RigidTransform(RollPitchYaw(0.3, -0.5, 1.2), [0.8, -0.4, 0.6]).GetAsMatrix4()
    for roll in np.linspace(-3.0, 3.0, 13):
        c, s = math.cos(roll), math.sin(roll)
        X = X_ref.copy()
        X[:3, :3] = X_ref[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        X[:3, 3] += [0.1, 0.2, -0.3]  # the roll does not depend on where the tool is
        assert _roll_of(X, X_ref) == pytest.approx(roll, abs=1e-12)
