"""Two-layer FABRIK baseline (§2.3): easy pose targets, result fields, limits, budget."""

import numpy as np
import pytest

from drake_snake import IkResult, SnakeArm, Status, solve
from drake_snake.solvers import orientation_error

TOL_P = 1e-5
TOL_O = np.radians(0.01)


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


@pytest.fixture(scope="module")
def easy_targets(arm):
    """Tool poses of joint vectors uniform within +-15 deg (a third of the limits)."""
    rng = np.random.default_rng(1)
    lim = np.radians(15.0)
    return [arm.fk(rng.uniform(-lim, lim, arm.nq)) for _ in range(10)]


def check_result(arm, X, res, mode):
    """The same IkResult contract as every method: FK-measured errors, limits, status."""
    assert isinstance(res, IkResult)
    assert res.method == "two_layer" and res.mode == mode
    assert res.q.shape == (arm.nq,) and np.all(np.isfinite(res.q))
    assert arm.within_limits(res.q)
    X_fk = arm.fk(res.q)
    assert res.position_error == pytest.approx(np.linalg.norm(X_fk[:3, 3] - X[:3, 3]), abs=1e-15)
    assert res.orientation_error == pytest.approx(
        orientation_error(mode, X_fk[:3, :3], X[:3, :3]), abs=1e-15
    )
    assert res.clearance == np.inf
    if res.status is Status.CONVERGED:
        assert res.position_error <= TOL_P and res.orientation_error <= TOL_O


def test_solves_easy_pose_targets_with_the_roll(arm, easy_targets):
    results = [solve(arm, X, mode="pose", method="two_layer") for X in easy_targets]
    for X, res in zip(easy_targets, results, strict=True):
        check_result(arm, X, res, "pose")
        assert 1 <= res.iterations <= 400
    # measured 9/10 on this set; the baseline is not expected to solve every one
    assert sum(r.success for r in results) >= 8


def test_outer_layer_corrects_the_roll_the_inner_layer_leaves(arm, easy_targets):
    """Traditional FABRIK (the inner layer alone) meets position and pointing but not the
    roll; the outer layer is what removes the roll error."""
    checked = 0
    for X in easy_targets[:4]:
        inner = solve(arm, X, mode="pose", method="fabrik")
        two = solve(arm, X, mode="pose", method="two_layer")
        if two.success:
            checked += 1
            assert inner.orientation_error > TOL_O
            assert two.orientation_error <= TOL_O
    assert checked >= 3


@pytest.mark.parametrize("mode", ["position", "pointing"])
def test_without_roll_it_is_its_inner_layer(arm, easy_targets, mode):
    """No roll to solve: the method is segmented FABRIK, the same q as "fabrik"."""
    for X in easy_targets[:3]:
        res = solve(arm, X, mode=mode, method="two_layer")
        check_result(arm, X, res, mode)
        ref = solve(arm, X, mode=mode, method="fabrik")
        np.testing.assert_array_equal(res.q, ref.q)
        assert res.iterations == ref.iterations


def test_iteration_budget_and_determinism(arm, easy_targets):
    X = easy_targets[0]
    short = solve(arm, X, mode="pose", method="two_layer", max_iterations=5)
    check_result(arm, X, short, "pose")
    assert short.iterations <= 5
    again = solve(arm, X, mode="pose", method="two_layer", max_iterations=5)
    np.testing.assert_array_equal(short.q, again.q)


def test_tight_asymmetric_limits_are_kept():
    arm = SnakeArm(6, 0.2, 0.02, np.radians([-20.0, -10.0]), np.radians([10.0, 30.0]))
    rng = np.random.default_rng(5)
    for _ in range(5):
        X = arm.fk(rng.uniform(arm.q_lower, arm.q_upper))
        res = solve(arm, X, mode="pose", method="two_layer")
        check_result(arm, X, res, "pose")


def test_unreachable_target(arm):
    X = np.eye(4)
    X[:3, 3] = [3.0, 0.0, 0.0]
    res = solve(arm, X, mode="pose", method="two_layer")
    assert res.status is Status.UNREACHABLE
    assert arm.within_limits(res.q) and np.all(np.isfinite(res.q))
