"""Every argument after the target is keyword-only in solve, track, insert and the Solver:
a positional one is Python's own TypeError (so a positional pipe can never become a q0),
and the keyword form gives the same answer as the Solver it stands for."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from drake_snake import Pipe, SnakeArm, Solver, Status, insert, solve, track
from drake_snake.solvers import solver_for

MOUTH_X = 2.1

#: function -> its positional parameters (the arm or solver, then the target)
POSITIONAL = {
    solve: ("arm", "X_BT_target"),
    track: ("arm", "X_BT_targets"),
    insert: ("arm", "pipe", "depths"),
    Solver: ("arm",),
    Solver.solve: ("self", "X_BT"),
    solver_for: ("arm",),
}


@pytest.mark.parametrize("fn", list(POSITIONAL), ids=lambda f: f.__qualname__)
def test_every_parameter_after_the_target_is_keyword_only(fn):
    params = list(inspect.signature(fn).parameters.values())
    head = tuple(p.name for p in params if p.kind is p.POSITIONAL_OR_KEYWORD)
    assert head == POSITIONAL[fn]
    rest = params[len(head) :]
    assert rest, "the keyword arguments are missing"
    assert all(p.kind in (p.KEYWORD_ONLY, p.VAR_KEYWORD) for p in rest), rest


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


@pytest.fixture(scope="module")
def X_BT(arm):
    return arm.fk(np.full(arm.nq, 0.1))


def test_solve_refuses_a_positional_mode(arm, X_BT):
    with pytest.raises(TypeError, match="positional argument"):
        solve(arm, X_BT, "position")
    with pytest.raises(TypeError, match="positional argument"):
        solve(arm, X_BT, "pose", np.zeros(arm.nq))
    res = solve(arm, X_BT, mode="position", q0=np.zeros(arm.nq))
    ref = Solver(arm, mode="position").solve(X_BT, q0=np.zeros(arm.nq))
    assert res.mode == "position" and res.status is Status.CONVERGED
    np.testing.assert_array_equal(res.q, ref.q)
    assert res.position_error <= 1e-4


def test_solver_refuses_positional_arguments_after_the_arm_and_the_target(arm, X_BT):
    with pytest.raises(TypeError, match="positional argument"):
        Solver(arm, "position")
    with pytest.raises(TypeError, match="positional argument"):
        solver_for(arm, "position")
    solver = Solver(arm, mode="pose")
    with pytest.raises(TypeError, match="positional argument"):
        solver.solve(X_BT, np.zeros(arm.nq))
    res = solver.solve(X_BT, q0=np.full(arm.nq, 0.1))
    assert res.status is Status.CONVERGED and res.mode == "pose"
    assert solver_for(arm, mode="pose").mode == "pose"


def test_track_refuses_a_positional_mode_or_pipe(arm):
    pipe = Pipe([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]], 0.14)
    targets = [np.eye(4), np.eye(4)]
    for k, X in enumerate(targets):
        X[:3, 3] = [1.85 + 0.05 * k, 0.0, 0.0]
    with pytest.raises(TypeError, match="positional argument"):
        track(arm, targets, "position")
    with pytest.raises(TypeError, match="positional argument"):
        track(arm, targets, "position", pipe)  # once a pipe taken for a q0
    run = track(arm, targets, mode="position", pipe=pipe, clearance_margin=0.002)
    assert run.success and len(run.results) == 2
    assert all(r.mode == "position" for r in run.results)
    # the pipe was used: every link clear of the wall by the margin
    assert run.min_clearance >= 0.002 - 1e-9


def test_insert_refuses_a_positional_mode():
    fed = SnakeArm.paper(feed_range=(0.0, MOUTH_X))
    pipe = Pipe([[MOUTH_X, 0.0, 0.0], [MOUTH_X + 2.0, 0.0, 0.0]], 0.07)
    depths = [0.2, 0.4]
    with pytest.raises(TypeError, match="positional argument"):
        insert(fed, pipe, depths, "pointing")
    plan = insert(fed, pipe, depths, mode="pointing")
    assert plan.mode == "pointing" and plan.success
    X = [fed.fk(q, f) for q, f in zip(plan.q, plan.feed, strict=True)]
    np.testing.assert_allclose(
        [x[:3, 3] for x in X], [[MOUTH_X + d, 0, 0] for d in depths], atol=1e-4
    )
    # pointing mode: the tool x axis along the centerline
    np.testing.assert_allclose([x[:3, 0] for x in X], [[1.0, 0.0, 0.0]] * 2, atol=1e-3)
