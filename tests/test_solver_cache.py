"""The one-call ``solve()`` keeps its Solver on the arm: the same answer as the object,
built once per arguments, validated as before, and never carried by a pickled arm."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from drake_snake import Pipe, SnakeArm, Solver, solve
from drake_snake.solvers import solver_for
from drake_snake.solvers.solver import SOLVERS_PER_ARM, arm_cache


@pytest.fixture
def arm():
    return SnakeArm.paper()


def _targets(arm, count=6, seed=5):
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, (count, arm.nq))]


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_solve_is_the_solver_answer_cold_and_warm(arm, mode):
    solver = Solver(arm, mode=mode)
    q_fn = q_obj = None
    for X in _targets(arm):
        a = solve(arm, X, mode=mode, q0=q_fn)
        b = solver.solve(X, q0=q_obj)
        assert a.status is b.status
        np.testing.assert_array_equal(a.q, b.q)
        assert a.position_error == b.position_error
        q_fn, q_obj = a.q, b.q


def test_one_solver_per_arguments(arm):
    s1 = solver_for(arm, mode="pose")
    assert solver_for(arm, mode="pose") is s1
    assert solver_for(arm, mode="pointing") is not s1
    assert solver_for(arm, mode="pose", tol_position=1e-4) is not s1
    assert solver_for(arm, mode="pose", local_only=True) is not s1
    assert solver_for(arm, mode="pose", local_only=True).options.local_only
    # the arm keeps them: another, equal arm has its own
    other = SnakeArm.paper()
    assert other == arm and solver_for(other, mode="pose") is not s1
    pipe = Pipe([[0.3, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.1)
    sp = solver_for(arm, mode="position", pipe=pipe, clearance_margin=0.005)
    assert sp.pipe is pipe and sp.clearance_margin == 0.005
    assert solver_for(arm, mode="position", pipe=pipe, clearance_margin=0.005) is sp
    # a pipe equal in geometry is another pipe (pipes are kept by identity)
    pipe2 = Pipe([[0.3, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.1)
    assert solver_for(arm, mode="position", pipe=pipe2, clearance_margin=0.005) is not sp


def test_equal_keys_of_other_types_are_validated(arm):
    X = arm.fk(np.full(arm.nq, 0.1))
    assert solve(arm, X, mode="pose", tol_position=1).status.name == "CONVERGED"
    # True == 1 as a key; as a tolerance it is refused, cached or not
    with pytest.raises(ValueError, match="tol_position"):
        solve(arm, X, mode="pose", tol_position=True)
    solve(arm, X, mode="pose", max_iterations=50)
    with pytest.raises(ValueError, match="max_iterations"):
        solve(arm, X, mode="pose", max_iterations=50.5)
    with pytest.raises(ValueError, match="mode"):
        solve(arm, X, mode=["pose"])  # unhashable: the long way, which names it
    with pytest.raises(ValueError, match="unknown option"):
        solve(arm, X, mode="pose", no_such_option=1)
    # a bad target is still named after a cache hit
    with pytest.raises(ValueError, match="X_BT_target"):
        solve(arm, np.full((4, 4), np.nan), mode="pose")


def test_the_cache_is_bounded_and_not_pickled(arm):
    X = arm.fk(np.full(arm.nq, 0.1))
    for k in range(SOLVERS_PER_ARM + 5):
        solve(arm, X, mode="position", tol_position=1e-5 * (1 + k))
    kept = arm_cache(arm, "solvers")
    assert len(kept) == SOLVERS_PER_ARM
    for clone in (pickle.loads(pickle.dumps(arm)), copy.deepcopy(arm)):
        assert clone == arm
        assert len(arm_cache(clone, "solvers")) == 0
        assert solve(clone, X, mode="pose").status.name == "CONVERGED"
