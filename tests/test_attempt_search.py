"""Alg. 3's attempts in an environment: an attempt that meets the task only by cutting
the clearance margin does not end the search; a later attempt's clear configuration is
returned (and the status is CONVERGED), measured here by an independent FK and a dense
sampling of the links against the pipe's centerline.

The cases are warm starts along certified gauntlet paths (§5.3): from the certified
least-variance configuration of one waypoint to the next waypoint. On the steps where
the local refinement alone reaches the next target only through the margin (its result
is OBSTRUCTED), the full solve goes on and, on some of them, finds a clear
configuration (the certified set says one exists). Along a helix and a straight pipe
with a roll sweep every step is solved converged and clear.
"""

import math

import numpy as np
import pytest
from test_oracles import chain, sampled_pipe_clearance, task_errors

from drake_snake import SnakeArm, Status, solve
from drake_snake.gauntlet import load_certified

#: pipes whose every certified step is solved clear (measured)
SOLVED = ("003_helix", "004_straight_roll")
TOL_P, TOL_O = 1e-5, math.radians(0.01)  # solve()'s default tolerances


@pytest.fixture(scope="module")
def warm_steps():
    """(pipe name, pipe, X_BT, q0) for every step between consecutive certified pose
    waypoints of every certified pipe."""
    certified = load_certified()
    steps = []
    for i, gp in enumerate(certified["pipes"]):
        pipe = gp.pipe()
        X = gp.targets(pipe)
        idx = np.flatnonzero(certified["pose"]["feasible"][i])
        q_min = certified["pose"]["q_minvar"][i]
        pairs = zip(idx[:-1], idx[1:], strict=True)
        steps += [(gp.name, pipe, X[b], q_min[a]) for a, b in pairs]
    return certified["margin"], steps


def _check_converged_and_clear(arm, pipe, X, res, margin):
    assert res.status is Status.CONVERGED and res.success
    e_p, e_o = task_errors(arm, res.q, X, "pose")
    assert e_p <= TOL_P and e_o <= TOL_O
    P, _ = chain(arm, res.q)
    per_link, step = sampled_pipe_clearance(P, arm.link_radii, pipe.vertices, pipe.radius)
    assert per_link.min() >= margin - 1e-9
    assert res.clearance == pytest.approx(per_link.min(), abs=step)


def test_an_attempt_through_the_margin_does_not_end_the_search(warm_steps):
    margin, steps = warm_steps
    arm = SnakeArm.paper()
    rescued = 0
    for _, pipe, X, q0 in steps:
        kw = dict(mode="pose", q0=q0, pipe=pipe, clearance_margin=margin)
        local = solve(arm, X, local_only=True, **kw)
        if local.status is not Status.OBSTRUCTED:
            continue
        res = solve(arm, X, **kw)
        assert res.status in (Status.CONVERGED, Status.OBSTRUCTED, Status.MAX_ITERATIONS)
        if res.status is not Status.CONVERGED:
            continue  # no attempt found the certified clear configuration from q0
        rescued += 1
        _check_converged_and_clear(arm, pipe, X, res, margin)
    # a later attempt turns the local refinement's OBSTRUCTED into CONVERGED on eight
    # steps of the first 50 pipes (measured)
    assert rescued >= 2


def test_every_certified_step_of_a_helix_and_a_straight_roll_is_solved_clear(warm_steps):
    """The steps along two certified paths, each from the waypoint before: every one
    converged and clear (after convergence, the straightening must not push the arm
    into the margin)."""
    margin, steps = warm_steps
    arm = SnakeArm.paper()
    solved = [s for s in steps if s[0] in SOLVED]
    assert len(solved) >= 20
    for _, pipe, X, q0 in solved:
        res = solve(arm, X, mode="pose", q0=q0, pipe=pipe, clearance_margin=margin)
        _check_converged_and_clear(arm, pipe, X, res, margin)
