"""SCFABRIK solver core: modes, limits, statuses, error measurement, bad input."""

import numpy as np
import pytest

from drake_snake import IkResult, SnakeArm, Status, solve
from drake_snake.solvers import orientation_error
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.kinematics import chain_from_q
from drake_snake.solvers.pointing import POINT_FRAME
from drake_snake.solvers.reaching import backward_reach, forward_reach
from drake_snake.solvers.virtual_arm import wind, winding_profile

TOL_P = 1e-5
TOL_O = np.radians(0.01)


def random_targets(arm, count, seed):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))
    return [arm.fk(q) for q in Q]


def check_result(arm, X, res, mode):
    """Every result: finite, within limits, errors equal to the FK-measured ones."""
    assert isinstance(res, IkResult)
    assert res.q.shape == (arm.nq,)
    assert np.all(np.isfinite(res.q))
    assert arm.within_limits(res.q)
    X_fk = arm.fk(res.q)
    assert res.position_error == pytest.approx(np.linalg.norm(X_fk[:3, 3] - X[:3, 3]), abs=1e-15)
    assert res.orientation_error == pytest.approx(
        orientation_error(mode, X_fk[:3, :3], X[:3, :3]), abs=1e-15
    )
    if res.status is Status.CONVERGED:
        assert res.position_error <= TOL_P
        assert res.orientation_error <= TOL_O
        assert res.success


@pytest.fixture(scope="module")
def paper_arm():
    return SnakeArm.paper()


@pytest.fixture(scope="module")
def paper_targets(paper_arm):
    return random_targets(paper_arm, 150, seed=7)


@pytest.mark.parametrize(
    "mode, min_success", [("position", 1.0), ("pointing", 0.99), ("pose", 0.96)]
)
def test_random_reachable_targets(paper_arm, paper_targets, mode, min_success):
    results = [solve(paper_arm, X, mode=mode) for X in paper_targets]
    for X, res in zip(paper_targets, results, strict=True):
        check_result(paper_arm, X, res, mode)
        assert res.iterations <= 400
    rate = np.mean([r.success for r in results])
    assert rate >= min_success, f"{mode}: success {rate:.3f}"


def test_pose_shape_is_controlled(paper_arm, paper_targets):
    """Over successful pose solves the arm bends less than the arms that made the targets."""
    results = [solve(paper_arm, X, mode="pose") for X in paper_targets[:60]]
    ok = [r for r in results if r.success]
    max_q = np.median([np.max(np.abs(r.q)) for r in ok])
    assert max_q < np.radians(35.0)


def test_rigid_transform_and_vector_targets(paper_arm):
    from pydrake.math import RigidTransform

    X = paper_arm.fk(np.full(paper_arm.nq, 0.2))
    res = solve(paper_arm, RigidTransform(X), mode="pose")
    assert res.success
    res = solve(paper_arm, X[:3, 3], mode="position")
    assert res.success and res.orientation_error == 0.0


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_straight_start_bends_for_a_collinear_target(paper_arm, mode):
    X = np.eye(4)
    X[:3, 3] = [1.5, 0.0, 0.0]  # on the straight arm's line, closer than its length
    res = solve(paper_arm, X, mode=mode, q0=None)
    check_result(paper_arm, X, res, mode)
    assert res.success
    assert np.max(np.abs(res.q)) > 0.05


def test_unreachable_target_ends_quickly_with_status(paper_arm):
    X = np.eye(4)
    X[:3, 3] = [3.0, 0.5, 0.0]
    for mode in ("position", "pointing", "pose"):
        res = solve(paper_arm, X, mode=mode, max_iterations=300)
        check_result(paper_arm, X, res, mode)
        assert res.status is Status.UNREACHABLE
        assert not res.success
        assert res.iterations <= 300
        # best effort: stretched towards the target
        assert res.position_error == pytest.approx(np.linalg.norm(X[:3, 3]) - 2.0, abs=1e-3)


def test_pose_forbidden_by_limits_is_not_success(paper_arm):
    X = np.eye(4)
    X[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # pointing along +y
    X[:3, 3] = [1.995, 0.0, 0.0]  # nearly stretched along x: no room for the turn
    res = solve(paper_arm, X, mode="pose", max_iterations=200)
    check_result(paper_arm, X, res, "pose")
    assert res.status is Status.MAX_ITERATIONS
    assert res.iterations <= 200


@pytest.mark.parametrize("n_modules, min_success", [(3, 0.8), (25, 0.97)])
def test_other_module_counts(n_modules, min_success):
    lengths = np.linspace(0.15, 0.25, n_modules)
    arm = SnakeArm(n_modules, lengths, 0.02, np.radians(-45), np.radians(45))
    targets = random_targets(arm, 40, seed=n_modules)
    for mode in ("position", "pose"):
        results = [solve(arm, X, mode=mode) for X in targets]
        for X, res in zip(targets, results, strict=True):
            check_result(arm, X, res, mode)
        rate = np.mean([r.success for r in results])
        need = 1.0 if mode == "position" and n_modules > 3 else min_success
        assert rate >= need, f"{n_modules} modules, {mode}: {rate:.2f}"


def test_bad_input_is_value_error(paper_arm):
    X = paper_arm.fk(np.zeros(paper_arm.nq))
    with pytest.raises(ValueError, match="X_BT_target"):
        solve(paper_arm, np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="X_BT_target"):
        solve(paper_arm, np.eye(3))
    bad = X.copy()
    bad[:3, :3] *= 2.0
    with pytest.raises(ValueError, match="orthonormal"):
        solve(paper_arm, bad, mode="pose")
    zero = X.copy()
    zero[:3, 0] = 0.0
    with pytest.raises(ValueError, match="pointing axis"):
        solve(paper_arm, zero, mode="pointing")
    with pytest.raises(ValueError, match="mode"):
        solve(paper_arm, X, mode="roll")
    with pytest.raises(ValueError, match="method"):
        solve(paper_arm, X, method="magic")
    with pytest.raises(ValueError, match="q0"):
        solve(paper_arm, X, q0=np.zeros(3))
    with pytest.raises(ValueError, match="q0"):
        solve(paper_arm, X, q0=np.full(paper_arm.nq, np.inf))
    with pytest.raises(ValueError, match="tol_position"):
        solve(paper_arm, X, tol_position=-1.0)
    with pytest.raises(ValueError, match="max_iterations"):
        solve(paper_arm, X, max_iterations=0)
    with pytest.raises(ValueError, match="arm"):
        solve("arm", X)


def test_kernels_match_the_arm_kinematics(paper_arm):
    rng = np.random.default_rng(3)
    a = np.ascontiguousarray(paper_arm.link_lengths)
    for _ in range(20):
        q = rng.uniform(-1.0, 1.0, paper_arm.nq)
        P = np.empty((paper_arm.n_modules + 1, 3))
        R = np.empty((3, 3))
        chain_from_q(q, a, P, R)
        np.testing.assert_allclose(P, paper_arm.joint_points(q), atol=1e-13)
        np.testing.assert_allclose(R, paper_arm.fk(q)[:3, :3], atol=1e-13)


def test_passes_respect_limits_and_reproduce_fk(paper_arm):
    """The forward pass keeps link lengths; the backward pass returns q within limits
    whose forward kinematics are its points (so errors measured inside are honest)."""
    rng = np.random.default_rng(5)
    a = np.ascontiguousarray(paper_arm.link_lengths)
    lo, hi = np.ascontiguousarray(paper_arm.q_lower), np.ascontiguousarray(paper_arm.q_upper)
    cons = pack_constraints(paper_arm)
    for _ in range(20):
        P = np.cumsum(np.vstack([np.zeros(3), rng.normal(size=(paper_arm.n_modules, 3))]), axis=0)
        R = np.eye(3)
        X = paper_arm.fk(rng.uniform(lo, hi))
        v3, m33 = np.empty((6, 3)), np.empty((3, 3, 3))
        forward_reach(
            P, a, lo, hi, X[:3, 3].copy(), X[:3, :3].copy(), POINT_FRAME, R, cons, v3, m33
        )
        np.testing.assert_allclose(np.linalg.norm(np.diff(P, axis=0), axis=1), a, atol=1e-12)
        q = np.empty(paper_arm.nq)
        backward_reach(P, a, lo, hi, q, R, cons, v3, m33)
        assert paper_arm.within_limits(q)
        np.testing.assert_allclose(P, paper_arm.joint_points(q), atol=1e-12)
        # the backward pass is Shape2angle: the same angles as angles_from_points
        np.testing.assert_allclose(paper_arm.angles_from_points(P), q, atol=1e-9)
        np.testing.assert_allclose(R, paper_arm.fk(q)[:3, :3], atol=1e-12)


def test_winding_profile_is_eq_4_and_5():
    a = np.full(10, 0.2)
    rho, phi, av = np.empty(11), np.empty(11), np.empty(10)
    R, theta = 0.07, np.radians(300.0)
    winding_profile(a, R, theta, rho, phi, av)
    alpha = theta / 10  # Eq. 5
    np.testing.assert_allclose(phi, alpha * np.arange(11))
    interior = (rho[:-1] > 0) & (rho[1:] > 0)
    expected = np.sqrt(0.2**2 - (2 * R * np.sin(alpha / 2)) ** 2)  # Eq. 4
    np.testing.assert_allclose(av[interior], expected)
    assert rho[0] == 0.0 and rho[-1] == 0.0 and rho[-2] == 0.0


def test_winding_changes_the_roll(paper_arm):
    """Winding the arm around its virtual arm (§3.2) turns the end roll."""
    X = paper_arm.fk(np.full(paper_arm.nq, 0.1))
    a = np.ascontiguousarray(paper_arm.link_lengths)
    lo, hi = np.ascontiguousarray(paper_arm.q_lower), np.ascontiguousarray(paper_arm.q_upper)
    cons = pack_constraints(paper_arm)
    rolls = []
    for theta in np.radians([0.0, 180.0, 360.0]):
        qv = np.full(paper_arm.nq, 0.1)
        q = np.empty(paper_arm.nq)
        rolls.append(
            wind(theta, 0.07, qv, a, lo, hi, X[:3, 3].copy(), X[:3, :3].copy(), cons, q, 20)
        )
        assert paper_arm.within_limits(q)
    assert np.ptp(rolls) > np.radians(5.0)


def test_solver_core_imports_no_drake():
    """The numpy solver core (and the package's import) never loads pydrake."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, drake_snake as ds\n"
        "arm = ds.SnakeArm.paper()\n"
        "for m in ('position', 'pointing', 'pose'):\n"
        "    ds.solve(arm, arm.fk(np.full(arm.nq, 0.1)), mode=m)\n"
        "ds.track(arm, [arm.fk(np.full(arm.nq, 0.1))], pipe=ds.Pipe([[0, 0, 0], [3, 0, 0]], 0.5))\n"
        "print(sorted(m for m in sys.modules if m.startswith('pydrake')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
