"""The certified obstacle gauntlet: helix-like targets with one wall through the bulge
of the free answer (drake_snake.obstacle_gauntlet, certified by
benchmarks/obstacle_certify.py). The certificates are checked by the tests' own FK,
the solver's answers by the same FK and the half-space distance of the links' end
points, and the statuses at the margin and the margin + 1e-6 m are compared."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fk_oracle import errors, half_space_clearance

from drake_snake import Obstacles, Status, solve
from drake_snake.obstacle_gauntlet import (
    NUDGE,
    certified_cases,
    evaluate,
    load_certified,
    sampled_clearance,
    summarise,
)

MODES = ("position", "pointing", "pose")
#: the certified cases per mode each test solves (the first ones)
SUBSET = 40
#: of which at least this many must be solved clear (the whole set's rate is the
#: bench's, >= 99 %: one miss in the subset is the most a CPU's round-off may add)
SUBSET_SOLVED = 39
TOL_P, TOL_O = 1e-5, math.radians(0.01)


@pytest.fixture(scope="module")
def certified():
    return load_certified()


@pytest.mark.parametrize("mode", MODES)
def test_certificates_meet_the_target_clear_of_the_wall(certified, mode):
    """Every certified configuration meets its target to the default tolerances and
    keeps every link the margin off the wall, by the tests' FK; most cases certify."""
    arm, d = certified["arm"], certified[mode]
    idx = certified_cases(certified, mode)
    assert len(idx) >= 0.85 * len(d["feasible"])
    for i in idx:
        q = d["q"][i]
        assert np.all(q >= arm.q_lower) and np.all(q <= arm.q_upper)
        e_p, e_o = errors(arm.link_lengths, q, d["X"][i], mode)
        assert e_p <= TOL_P and e_o <= TOL_O
        c = half_space_clearance(
            arm.link_lengths, arm.link_radii, q, [d["point"][i]], [d["normal"][i]], [-1]
        )
        assert c >= d["margin"][i] + NUDGE
        assert sampled_clearance(arm, q, d["point"][i], d["normal"][i]) == pytest.approx(
            c, abs=1e-12
        )
    # not certified: no configuration
    assert np.all(np.isnan(d["q"][~d["feasible"]]))


@pytest.mark.parametrize("mode", MODES)
def test_certified_cases_are_solved_clear_and_keep_their_status(certified, mode):
    """On the first SUBSET certified cases: nearly all solved clear (each answer checked
    by the tests' FK and half-space distance), and no status changes when the margin
    grows by 1e-6 m."""
    arm, d = certified["arm"], certified[mode]
    solved = flips = 0
    for i in certified_cases(certified, mode, SUBSET):
        obstacles = Obstacles(d["point"][i][None], d["normal"][i][None])
        m = float(d["margin"][i])
        res = solve(arm, d["X"][i], mode=mode, obstacles=obstacles, clearance_margin=m)
        nudged = solve(arm, d["X"][i], mode=mode, obstacles=obstacles, clearance_margin=m + NUDGE)
        flips += res.status is not nudged.status
        assert res.iterations <= {"position": 200, "pointing": 300, "pose": 400}[mode]
        if res.status is Status.CONVERGED:
            e_p, e_o = errors(arm.link_lengths, res.q, d["X"][i], mode)
            c = half_space_clearance(
                arm.link_lengths, arm.link_radii, res.q, [d["point"][i]], [d["normal"][i]], [-1]
            )
            assert e_p <= TOL_P and e_o <= TOL_O and c >= m - 1e-9
            solved += 1
    assert solved >= SUBSET_SOLVED, solved
    assert flips == 0


@pytest.mark.parametrize("budget", [1, 15, 60, 150])
def test_the_retries_keep_max_iterations(certified, budget):
    """Cases that the attempts alone miss (the retries run): every solve uses at most
    max_iterations, and the result is within the joint limits."""
    arm, d = certified["arm"], certified["pose"]
    for i in certified_cases(certified, "pose", 20):
        obstacles = Obstacles(d["point"][i][None], d["normal"][i][None])
        res = solve(
            arm, d["X"][i], mode="pose", obstacles=obstacles,
            clearance_margin=float(d["margin"][i]), max_iterations=budget,
        )  # fmt: skip
        assert 1 <= res.iterations <= budget
        assert np.all(res.q >= arm.q_lower) and np.all(res.q <= arm.q_upper)


def test_evaluate_and_summarise_count_what_they_see(certified):
    """evaluate's rows and summarise's figures agree with solving the cases directly."""
    rows = evaluate(certified, "position", 5)
    s = summarise(rows)
    assert s["cases"] == 5 == len(rows)
    assert s["solved_clear"] == sum(r["solved_clear"] for r in rows)
    assert s["flips"] == sum(r["status"] != r["nudged_status"] for r in rows)
    d = certified["position"]
    for r in rows:
        i = r["index"]
        res = solve(
            certified["arm"], d["X"][i], mode="position",
            obstacles=Obstacles(d["point"][i][None], d["normal"][i][None]),
            clearance_margin=float(d["margin"][i]),
        )  # fmt: skip
        assert r["status"] == res.status.name
        assert r["clearance"] == pytest.approx(
            sampled_clearance(certified["arm"], res.q, d["point"][i], d["normal"][i])
        )


def test_bench_obstacles_writes_its_section(tmp_path, capsys):
    """`drake-snake bench --obstacles --count 3` solves 3 certified cases per mode and
    writes one row per mode whose figures summarise() gives for the same cases."""
    import json

    from drake_snake.bench.command import main

    assert main(["--obstacles", "--count", "3", "--no-plots", "--no-progress",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    doc = json.loads((tmp_path / "bench.json").read_text())
    assert doc["command"] == "drake-snake bench --obstacles"
    rows = doc["sections"]["obstacles"]
    assert [r["mode"] for r in rows] == list(("position", "pointing", "pose"))
    cert = load_certified()
    for r in rows:
        s = summarise(evaluate(cert, r["mode"], 3))
        assert r["cases"] == 3
        assert (r["solved_clear"], r["flips"]) == (s["solved_clear"], s["flips"])
    assert "Obstacle gauntlet" in capsys.readouterr().out
    with pytest.raises(ValueError, match="--obstacles goes alone"):
        main(["--obstacles", "--pipes", "--out", str(tmp_path)])
