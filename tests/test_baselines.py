"""The DLS and Drake-IK baselines (§1, Table I) through the common ``solve`` API."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import Obstacles, SnakeArm, Status, solve
from drake_snake.solvers.baselines.dls import geometric_jacobian

DRAKE_METHODS = ("drake_ik_snopt", "drake_ik_ipopt")
N_EASY = 12


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


@pytest.fixture(scope="module")
def easy_targets(arm):
    """FK of small random joint vectors: well inside the workspace and the limits."""
    rng = np.random.default_rng(20240611)
    return [arm.fk(rng.uniform(-0.3, 0.3, arm.nq)) for _ in range(N_EASY)]


def _angle(u, v):
    return float(np.arctan2(np.linalg.norm(np.cross(u, v)), np.dot(u, v)))


def _expected_errors(arm, mode, q, X_target):
    """Errors recomputed here from FK, independently of solve()'s own measurement."""
    X = arm.fk(q)
    pos = float(np.linalg.norm(X[:3, 3] - X_target[:3, 3]))
    if mode == "position":
        return pos, 0.0
    if mode == "pointing":
        return pos, _angle(X[:3, 0], X_target[:3, 0])
    R = X[:3, :3].T @ X_target[:3, :3]
    return pos, float(np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))


def _check_result(arm, res, mode, method, X_target):
    assert res.mode == mode
    assert res.method == method
    assert res.q.shape == (arm.nq,)
    assert np.all(np.isfinite(res.q))
    assert np.all(res.q >= arm.q_lower) and np.all(res.q <= arm.q_upper)
    assert isinstance(res.iterations, int) and res.iterations >= 0
    pos, ori = _expected_errors(arm, mode, res.q, X_target)
    assert res.position_error == pytest.approx(pos, abs=1e-12)
    # arccos loses precision near 0; 1e-7 rad is far below anything that matters here
    assert res.orientation_error == pytest.approx(ori, abs=1e-7)


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_dls_solves_easy_targets(arm, easy_targets, mode):
    for X in easy_targets:
        res = solve(arm, X, mode=mode, method="dls")
        assert res.success, (res.status, res.position_error, res.orientation_error)
        assert res.status is Status.CONVERGED
        assert res.position_error <= 1e-5
        assert res.orientation_error <= np.radians(0.01)
        assert res.iterations <= 300
        _check_result(arm, res, mode, "dls", X)


@pytest.mark.parametrize("method", DRAKE_METHODS)
@pytest.mark.parametrize("mode", ["position", "pose"])
def test_drake_ik_solves_easy_targets(arm, easy_targets, method, mode):
    for X in easy_targets:
        res = solve(arm, X, mode=mode, method=method)
        assert res.success, (res.status, res.position_error, res.orientation_error)
        assert res.position_error <= 1e-5
        assert res.orientation_error <= np.radians(0.01)
        _check_result(arm, res, mode, method, X)


@pytest.mark.parametrize("method", DRAKE_METHODS)
def test_drake_ik_pointing(arm, easy_targets, method):
    for X in easy_targets[:4]:
        res = solve(arm, X, mode="pointing", method=method)
        assert res.success, (res.status, res.position_error, res.orientation_error)
        _check_result(arm, res, "pointing", method, X)


def test_dls_geometric_jacobian_matches_finite_differences(arm):
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.7, 0.7, arm.nq)
    J = geometric_jacobian(arm, q)
    assert J.shape == (6, arm.nq)
    h = 1e-6
    R0 = arm.fk(q)[:3, :3]
    for i in range(arm.nq):
        dq = np.zeros(arm.nq)
        dq[i] = h
        Xp, Xm = arm.fk(q + dq), arm.fk(q - dq)
        v = (Xp[:3, 3] - Xm[:3, 3]) / (2 * h)
        W = (Xp[:3, :3] - Xm[:3, :3]) / (2 * h) @ R0.T  # skew matrix of the angular velocity
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        np.testing.assert_allclose(J[:3, i], v, atol=1e-8)
        np.testing.assert_allclose(J[3:, i], w, atol=1e-8)


def test_dls_obeys_tight_asymmetric_limits():
    arm = SnakeArm(6, [0.1, 0.15, 0.1, 0.2, 0.1, 0.15], 0.01, [-0.2, 0.1], [0.5, 0.9])
    rng = np.random.default_rng(8)
    for _ in range(5):
        q = rng.uniform(arm.q_lower, arm.q_upper)
        X = arm.fk(q)
        res = solve(arm, X, mode="pose", method="dls")
        assert res.success, (res.status, res.position_error, res.orientation_error)
        _check_result(arm, res, "pose", "dls", X)


def test_dls_is_deterministic_and_warm_start_at_solution_takes_no_step(arm, easy_targets):
    X = easy_targets[0]
    a = solve(arm, X, mode="pose", method="dls")
    b = solve(arm, X, mode="pose", method="dls")
    np.testing.assert_array_equal(a.q, b.q)
    c = solve(arm, X, mode="pose", method="dls", q0=a.q)
    assert c.iterations == 0
    np.testing.assert_array_equal(c.q, a.q)


def test_dls_ignores_obstacles_and_finish_reports_obstructed(arm, easy_targets):
    X = easy_targets[1]
    free = solve(arm, X, mode="pose", method="dls")
    # a half-space just above the middle joint's height pushes down on the arm:
    # DLS does not see it, so it converges into it and finish() flags the violation
    P = arm.joint_points(free.q)
    k = arm.n_modules // 2
    obstacles = Obstacles(points=[P[k] + [0.0, 0.0, -0.01]], normals=[[0.0, 0.0, -1.0]])
    res = solve(arm, X, mode="pose", method="dls", obstacles=obstacles)
    np.testing.assert_array_equal(res.q, free.q)
    assert res.position_error <= 1e-5
    assert res.status is Status.OBSTRUCTED
    assert not res.success
    assert res.clearance < 0.0


@pytest.mark.parametrize("method", ("dls",) + DRAKE_METHODS)
@pytest.mark.parametrize("mode", ["position", "pose"])
def test_unreachable_target(arm, method, mode):
    X = np.eye(4)
    X[:3, 3] = [3.0, 0.0, 0.0]
    res = solve(arm, X, mode=mode, method=method)
    assert not res.success
    assert res.status is Status.UNREACHABLE
    assert np.all(np.isfinite(res.q))
    assert arm.within_limits(res.q)
    # the best the arm can do is stretch straight toward the target: 1 m short
    assert res.position_error == pytest.approx(3.0 - arm.length, abs=1e-3)
    _check_result(arm, res, mode, method, X)


def test_drake_plant_kinematics_equal_snake_arm_fk(arm):
    from drake_snake.solvers.baselines.drake_ik import arm_plant

    other = SnakeArm(
        7,
        np.linspace(0.05, 0.3, 7),
        0.02,
        [-0.4, -1.2],
        [1.0, 0.3],
        X_WB=np.array([[0, -1, 0, 0.5], [1, 0, 0, -0.2], [0, 0, 1, 1.0], [0, 0, 0, 1.0]]),
    )
    rng = np.random.default_rng(11)
    for a in (arm, other):
        ap = arm_plant(a)
        assert ap.plant.num_positions() == a.nq
        # the plant's limits are the arm's, in SnakeArm's q order
        np.testing.assert_array_equal(ap.from_plant(ap.plant.GetPositionLowerLimits()), a.q_lower)
        np.testing.assert_array_equal(ap.from_plant(ap.plant.GetPositionUpperLimits()), a.q_upper)
        context = ap.plant.CreateDefaultContext()
        for _ in range(20):
            q = rng.uniform(-np.pi, np.pi, a.nq)
            # the plant is posed in the base frame B, whatever the arm's X_WB
            np.testing.assert_allclose(ap.X_BT(q, context), a.fk(q), rtol=0, atol=1e-12)


def test_drake_plant_is_cached_by_parameters():
    from drake_snake.solvers.baselines.drake_ik import arm_plant

    assert arm_plant(SnakeArm.paper()) is arm_plant(SnakeArm.paper())
    longer = SnakeArm(10, 0.25, 0.0275, -np.radians(45), np.radians(45))
    assert arm_plant(longer) is not arm_plant(SnakeArm.paper())


@pytest.mark.parametrize(
    "formulation", ["constraint", "cost", "points", "cost+constraint", "cost+points"]
)
def test_drake_ik_formulations_return_valid_results(arm, easy_targets, formulation):
    X = easy_targets[2]
    res = solve(arm, X, mode="pose", method="drake_ik_snopt", formulation=formulation)
    _check_result(arm, res, "pose", "drake_ik_snopt", X)
    if "+" in formulation:
        # the two-phase formulations are the ones that succeed (the single ones fail
        # on a good share of targets from the straight start; see the benchmark)
        assert res.success, (res.status, res.position_error, res.orientation_error)
    else:
        # whatever the solver does, the result is never worse than the start (here an
        # explicit, not exactly straight q0, which the method uses as given)
        q0 = np.full(arm.nq, 0.01)
        res = solve(arm, X, mode="pose", q0=q0, method="drake_ik_snopt", formulation=formulation)
        _check_result(arm, res, "pose", "drake_ik_snopt", X)
        tol_p, tol_o = 1e-5, np.radians(0.01)
        p0, o0 = _expected_errors(arm, "pose", q0, X)
        merit = max(res.position_error / tol_p, res.orientation_error / tol_o)
        assert merit <= max(p0 / tol_p, o0 / tol_o)


def test_drake_ik_warm_start_at_solution_solves_nothing(arm, easy_targets):
    X = easy_targets[3]
    a = solve(arm, X, mode="pose", method="drake_ik_snopt")
    b = solve(arm, X, mode="pose", method="drake_ik_snopt", q0=a.q)
    assert b.success and b.iterations == 0


def test_bad_options_are_value_errors(arm, easy_targets):
    X = easy_targets[0]
    with pytest.raises(ValueError, match="length_scale"):
        solve(arm, X, method="dls", length_scale=-1.0)
    with pytest.raises(ValueError, match="seed"):
        solve(arm, X, method="dls", seed=1.5)
    with pytest.raises(ValueError, match="formulation"):
        solve(arm, X, method="drake_ik_snopt", formulation="magic")
    with pytest.raises(ValueError, match="regularization"):
        solve(arm, X, method="drake_ik_ipopt", regularization=float("nan"))
    with pytest.raises(ValueError, match="solver_options"):
        solve(arm, X, method="drake_ik_snopt", solver_options=[("a", 1)])
