"""The lean Drake IK peer (§1, Table I): InverseKinematics + SNOPT on a program built
once per arm and mode, its target updated per solve; statuses checked against FK."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import Obstacles, SnakeArm, Solver, Status, solve
from drake_snake.solvers import DrakeIkLeanOptions
from drake_snake.solvers.baselines import drake_ik_lean

METHOD = "drake_ik_lean"
MODES = ("position", "pointing", "pose")
TOL_P = 1e-5
TOL_O = np.radians(0.01)


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


def _fk_random(arm, count, seed):
    """q uniform within the limits, tool pose by FK: reachable by construction."""
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))]


def _errors(arm, mode, q, X_target):
    """Position and orientation errors recomputed from FK, independently of finish()."""
    X = arm.fk(q)
    pos = float(np.linalg.norm(X[:3, 3] - X_target[:3, 3]))
    if mode == "position":
        return pos, 0.0
    if mode == "pointing":
        u, v = X[:3, 0], X_target[:3, 0]
        return pos, float(np.arctan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v)))
    R = X[:3, :3].T @ X_target[:3, :3]
    return pos, float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


@pytest.mark.parametrize(("mode", "least"), [("position", 20), ("pointing", 19), ("pose", 17)])
def test_solves_fk_random_targets_and_statuses_match_fk(arm, mode, least):
    solver = Solver(arm, mode=mode, method=METHOD)
    converged = 0
    for X in _fk_random(arm, 20, 41 + MODES.index(mode)):
        res = solver.solve(X)
        assert res.method == METHOD and res.mode == mode and res.iterations == 1
        assert np.all(np.isfinite(res.q))
        assert np.all(res.q >= arm.q_lower) and np.all(res.q <= arm.q_upper)
        pos, ori = _errors(arm, mode, res.q, X)
        assert res.position_error == pytest.approx(pos, abs=1e-12)
        assert res.orientation_error == pytest.approx(ori, abs=1e-7)
        within = pos <= TOL_P and ori <= TOL_O
        # CONVERGED exactly when the FK-measured errors are within the tolerances
        assert (res.status is Status.CONVERGED) == within, (res.status, pos, ori)
        if not within:
            assert res.status is Status.MAX_ITERATIONS
        converged += within
    assert converged >= least


def test_warm_start_near_the_solution_stays_near_it(arm):
    rng = np.random.default_rng(5)
    q_true = rng.uniform(0.5 * arm.q_lower, 0.5 * arm.q_upper)
    X = arm.fk(q_true)
    q0 = q_true + rng.uniform(-0.02, 0.02, arm.nq)
    res = solve(arm, X, mode="pose", method=METHOD, q0=q0)
    assert res.success
    assert np.max(np.abs(res.q - q0)) < 0.2


def test_unreachable_target_is_unreachable(arm):
    X = np.eye(4)
    X[:3, 3] = [1.2 * arm.length, 0.0, 0.0]
    for mode in MODES:
        res = solve(arm, X, mode=mode, method=METHOD)
        assert res.status is Status.UNREACHABLE, mode
        assert np.all(np.isfinite(res.q))


def test_obstacles_are_ignored_and_reported(arm):
    q = np.full(arm.nq, 0.1)
    X = arm.fk(q)
    # a half-space the whole arm lies in the wrong side of: every link violates it
    obstacles = Obstacles(points=[[0.0, 0.0, 10.0]], normals=[[0.0, 0.0, 1.0]])
    res = Solver(arm, mode="pose", method=METHOD).solve(X, q0=q, obstacles=obstacles)
    assert res.status is Status.OBSTRUCTED and res.clearance < 0.0


def test_program_is_built_once_and_its_target_replaced(arm, monkeypatch):
    builds = []
    real = drake_ik_lean.InverseKinematics

    def counting(*args, **kwargs):
        builds.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(drake_ik_lean, "InverseKinematics", counting)
    monkeypatch.setattr(drake_ik_lean, "_programs", {})
    targets = _fk_random(arm, 3, 77)
    solver = Solver(arm, mode="pose", method=METHOD)
    first = solver.solve(targets[0])
    lean = next(iter(drake_ik_lean._programs.values()))
    n_constraints = len(lean.prog.GetAllConstraints())
    for X in targets[1:]:
        solver.solve(X)
        # the orientation constraint is replaced, not piled up
        assert len(lean.prog.GetAllConstraints()) == n_constraints
    # the position bounds follow the target
    np.testing.assert_array_equal(lean.position.evaluator().lower_bound(), targets[-1][:3, 3])
    np.testing.assert_array_equal(lean.position.evaluator().upper_bound(), targets[-1][:3, 3])
    # a one-shot solve of the same arm and mode (an equal, separately built arm) reuses it
    again = solve(SnakeArm.paper(), targets[0], mode="pose", method=METHOD)
    assert len(builds) == 1
    np.testing.assert_allclose(again.q, first.q, atol=1e-9)
    assert again.status is first.status
    solve(arm, targets[0], mode="pointing", method=METHOD)
    assert len(builds) == 2


def test_options_are_validated(arm):
    X = arm.fk(np.full(arm.nq, 0.1))
    with pytest.raises(ValueError, match="major_step_limit"):
        solve(arm, X, method=METHOD, major_step_limit=0.0)
    with pytest.raises(ValueError, match="major_feasibility_tolerance"):
        DrakeIkLeanOptions(major_feasibility_tolerance=float("nan"))
    with pytest.raises(ValueError, match="step_limit"):
        solve(arm, X, method=METHOD, step_limit=0.1)
    res = solve(arm, X, method=METHOD, major_step_limit=0.5)
    assert res.success
