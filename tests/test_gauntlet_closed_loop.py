"""Three gauntlet pipes in closed loop: ScfabrikController on the plant tracks the
certified waypoints, SceneGraph's clearance to the wall never below the margin less
1 mm, the plant's tool at each waypoint at the end of its hold."""

import numpy as np
import pytest

from drake_snake.demo import run_scenario
from drake_snake.gauntlet import load_certified
from drake_snake.scenario import load_scenario

#: scenario -> the gauntlet pipe it is made of
SCENARIOS = {"gauntlet_elbow": 5, "gauntlet_s_bend": 36, "gauntlet_helix": 3}


@pytest.fixture(scope="module")
def runs():
    out = {}
    for name in SCENARIOS:
        sc = load_scenario(name)
        out[name] = (sc, run_scenario(sc, meshcat=False, progress=False))
    return out


def test_scenarios_are_the_certified_gauntlet_waypoints():
    cert = load_certified()
    for name, i in SCENARIOS.items():
        sc = load_scenario(name)
        gp = cert["pipes"][i]
        np.testing.assert_allclose(sc.pipe.centerline, gp.centerline, atol=1e-8)
        assert sc.pipe.radius == pytest.approx(gp.radius, abs=1e-12)
        X = sc.make_targets()
        T = gp.targets(gp.pipe())
        # each target is one of the pipe's certified pose waypoints
        for Xi in X:
            k = int(np.argmin(np.linalg.norm(T[:, :3, 3] - Xi[:3, 3], axis=1)))
            assert cert["pose"]["feasible"][i][k], (name, k)
            np.testing.assert_allclose(Xi, T[k], atol=1e-7)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_clearance_never_below_the_margin_less_1mm(runs, name):
    sc, s = runs[name]
    margin = sc.controller.clearance_margin
    wall = s["_log"]["wall_clearance"]
    assert len(wall) == s["samples"] and s["samples"] >= int(sc.duration() / 0.01)
    assert np.all(wall >= margin - 1e-3), float(wall.min())
    assert s["max_abs_q_rad"] <= s["joint_limit_rad"] + 1e-9


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_tool_reaches_every_waypoint_at_its_hold(runs, name):
    sc, s = runs[name]
    n = len(sc.make_targets())
    tr = s["_log"]["tracking"]
    np.testing.assert_array_equal(tr[:, 0], np.arange(n))
    assert np.all(tr[:, 1] < 5e-4)  # plant tool position error (m)
    assert np.all(np.degrees(tr[:, 2]) < 0.1)  # plant tool orientation error
    assert s["converged_fraction"] == 1.0


def test_run_writes_the_meshcat_replay(tmp_path):
    from drake_snake.cli import main

    assert main(["run", "gauntlet_s_bend", "--out", str(tmp_path), "--no-progress"]) == 0
    html = tmp_path / "gauntlet_s_bend.html"
    assert html.is_file() and html.stat().st_size > 10_000
    assert "meshcat" in html.read_text(encoding="utf-8", errors="replace").lower()
    assert (tmp_path / "gauntlet_s_bend_joint_angles.png").is_file()
