"""Property-based tests of the public solver API (hypothesis): random arms (3-100
modules, per-joint asymmetric limits, non-identity X_WB), reachable targets (FK of a
random q within the limits) and garbage input. For every method the invariants are:
the answer is finite and within the limits (compared with the limits the test drew,
not with the solver's own clip); CONVERGED exactly when an independent FK says the
errors are within tolerance; the iteration count within the cap; bad input a
ValueError that names the argument."""

from __future__ import annotations

import math

import numpy as np
import pytest
from examples import examples
from fk_oracle import errors, half_space_clearance
from hypothesis import given
from hypothesis import strategies as st

from drake_snake import SnakeArm, Status, solve
from drake_snake.solvers import Obstacles

METHODS = ("scfabrik", "improved", "fabrik", "two_layer", "dls")
MODES = ("position", "pointing", "pose")


SETTINGS = examples(100)


def rotation(rv):
    """Rotation matrix of a rotation vector (Rodrigues)."""
    rv = np.asarray(rv, dtype=float)
    t = float(np.linalg.norm(rv))
    if t < 1e-12:
        return np.eye(3)
    k = rv / t
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * (K @ K)


@st.composite
def arms(draw, max_modules=100):
    """(arm, lower, upper, link lengths): the limits as drawn, kept for the checks."""
    # mostly small arms, sometimes long ones: the solve time grows with the length
    small = st.integers(3, min(12, max_modules))
    n = draw(st.one_of(small, st.integers(13, max_modules)) if max_modules > 12 else small)
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.05, 0.3, n)
    r = rng.uniform(0.005, 0.03, n)
    lower = np.radians(rng.uniform(-90.0, 20.0, 2 * n))
    upper = lower + np.radians(rng.uniform(5.0, 120.0, 2 * n))
    X_WB = np.eye(4)
    X_WB[:3, :3] = rotation(rng.uniform(-3.0, 3.0, 3))
    X_WB[:3, 3] = rng.uniform(-2.0, 2.0, 3)
    return SnakeArm(n, a, r, lower, upper, X_WB=X_WB), lower, upper, a


TOL_O = math.radians(0.01)


def check_result(r, arm_data, X_BT, mode, cap, tol_p=1e-5, tol_o=TOL_O):
    arm, lower, upper, a = arm_data
    q = np.asarray(r.q)
    assert q.shape == (2 * len(a),)
    assert np.all(np.isfinite(q))
    assert not math.isnan(r.position_error) and not math.isnan(r.orientation_error)
    assert np.all(q >= lower) and np.all(q <= upper)
    assert 0 <= r.iterations <= cap
    e_p, e_o = errors(a, q, X_BT, mode)
    if r.status is Status.CONVERGED:
        assert e_p <= tol_p * (1 + 1e-6) and e_o <= tol_o * (1 + 1e-6), (e_p, e_o)
    else:
        assert r.status in (Status.MAX_ITERATIONS, Status.UNREACHABLE)
        assert e_p > tol_p * (1 - 1e-6) or e_o > tol_o * (1 - 1e-6), (r.status, e_p, e_o)


@examples(600)
@given(
    arm_data=arms(),
    method=st.sampled_from(METHODS),
    mode=st.sampled_from(MODES),
    seed=st.integers(0, 2**32 - 1),
    cap=st.one_of(st.integers(1, 60), st.sampled_from([200, 400])),
    warm=st.booleans(),
)
def test_reachable_targets(arm_data, method, mode, seed, cap, warm):
    arm, lower, upper, _ = arm_data
    rng = np.random.default_rng(seed)
    X_BT = arm.fk(rng.uniform(lower, upper))
    q0 = rng.uniform(lower, upper) if warm else None
    r = solve(arm, X_BT, mode=mode, method=method, q0=q0, max_iterations=cap)
    check_result(r, arm_data, X_BT, mode, cap)


@SETTINGS
@given(
    arm_data=arms(max_modules=30),
    method=st.sampled_from(METHODS),
    mode=st.sampled_from(MODES),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_base_placement_does_not_change_the_answer(arm_data, method, mode, seed):
    """Targets are in the base frame B: X_WB places the arm in the world and nothing else."""
    arm, lower, upper, a = arm_data
    at_origin = SnakeArm(len(a), a, arm.link_radii, lower, upper)
    rng = np.random.default_rng(seed)
    X_BT = arm.fk(rng.uniform(lower, upper))
    r = solve(arm, X_BT, mode=mode, method=method, max_iterations=40)
    r0 = solve(at_origin, X_BT, mode=mode, method=method, max_iterations=40)
    check_result(r, arm_data, X_BT, mode, 40)
    assert r.status is r0.status
    assert np.array_equal(r.q, r0.q)


@SETTINGS
@given(
    arm_data=arms(max_modules=20),
    method=st.sampled_from(METHODS),
    mode=st.sampled_from(MODES),
    scale=st.sampled_from([1.5, 10.0, 1e6, 1e150, 1e300]),
    seed=st.integers(0, 2**32 - 1),
)
def test_far_and_huge_targets_are_unreachable_without_nan(arm_data, method, mode, scale, seed):
    arm, _, _, a = arm_data
    rng = np.random.default_rng(seed)
    X_BT = np.eye(4)
    X_BT[:3, :3] = rotation(rng.uniform(-3.0, 3.0, 3))
    d = rng.normal(size=3)
    X_BT[:3, 3] = scale * float(np.sum(a)) * d / np.linalg.norm(d)
    r = solve(arm, X_BT, mode=mode, method=method, max_iterations=20)
    check_result(r, arm_data, X_BT, mode, 20)
    assert r.status is Status.UNREACHABLE


@SETTINGS
@given(
    arm_data=arms(max_modules=30),
    method=st.sampled_from(METHODS),
    mode=st.sampled_from(MODES),
    scale=st.sampled_from([3.0, 1e3, 1e300]),
    seed=st.integers(0, 2**32 - 1),
)
def test_a_start_outside_the_limits_is_clipped_not_propagated(arm_data, method, mode, scale, seed):
    arm, lower, upper, _ = arm_data
    rng = np.random.default_rng(seed)
    X_BT = arm.fk(rng.uniform(lower, upper))
    q0 = scale * rng.normal(size=arm.nq)
    r = solve(arm, X_BT, mode=mode, method=method, q0=q0, max_iterations=30)
    check_result(r, arm_data, X_BT, mode, 30)


@SETTINGS
@given(
    arm_data=arms(max_modules=20),
    method=st.sampled_from(METHODS),
    mode=st.sampled_from(MODES),
    seed=st.integers(0, 2**32 - 1),
    rows=st.integers(1, 4),
    margin=st.sampled_from([0.0, 0.005]),
)
def test_with_obstacles_converged_means_met_and_clear(arm_data, method, mode, seed, rows, margin):
    """Half-space obstacles: CONVERGED exactly when the task is met and every bound
    link is at least the margin clear (both measured by the test's own FK);
    OBSTRUCTED only for a met task that is not clear or an environment that blocks it."""
    arm, lower, upper, a = arm_data
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(rows, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    # each plane is 0.2-1.2 arm lengths from the base, on the side the normal points away
    points = -rng.uniform(0.2, 1.2, (rows, 1)) * float(np.sum(a)) * normals
    links = rng.integers(-1, len(a), rows)
    X_BT = arm.fk(rng.uniform(lower, upper))
    r = solve(
        arm, X_BT, mode=mode, method=method, max_iterations=40,
        obstacles=Obstacles(points, normals, links), clearance_margin=margin,
    )  # fmt: skip
    q = np.asarray(r.q)
    assert np.all(np.isfinite(q)) and np.all(q >= lower) and np.all(q <= upper)
    assert 0 <= r.iterations <= 40
    e_p, e_o = errors(a, q, X_BT, mode)
    c = half_space_clearance(a, arm.link_radii, q, points, normals, links)
    assert math.isclose(r.clearance, c, rel_tol=1e-9, abs_tol=1e-9)
    met = e_p <= 1e-5 * (1 + 1e-6) and e_o <= TOL_O * (1 + 1e-6)
    missed = e_p > 1e-5 * (1 - 1e-6) or e_o > TOL_O * (1 - 1e-6)
    if r.status is Status.CONVERGED:
        assert met and c >= margin - 1e-9, (e_p, e_o, c)
    else:
        assert missed or c < margin + 1e-9, (r.status, e_p, e_o, c)
    if r.status is Status.MAX_ITERATIONS:
        assert missed, (e_p, e_o)


def _bad_rotation(kind, rng):
    X = np.eye(4)
    X[:3, 3] = rng.uniform(-0.5, 0.5, 3)
    if kind == "scaled":
        X[:3, :3] = 1.5 * rotation(rng.uniform(-3, 3, 3))
    elif kind == "sheared":
        X[:3, :3] = rotation(rng.uniform(-3, 3, 3)) + 0.1 * rng.normal(size=(3, 3))
    elif kind == "reflection":
        X[:3, :3] = rotation(rng.uniform(-3, 3, 3)) @ np.diag([1.0, 1.0, -1.0])
    elif kind == "zero":
        X[:3, :3] = 0.0
    elif kind == "last_row":
        X[3, 0] = 0.5
    return X


GARBAGE_VALUES = st.sampled_from([math.nan, math.inf, -math.inf])


@SETTINGS
@given(
    arm_data=arms(max_modules=10),
    method=st.sampled_from(METHODS),
    case=st.sampled_from(
        [
            "target_nan",
            "target_shape",
            "target_string",
            "pose_rotation",
            "pointing_zero_axis",
            "q0_nan",
            "q0_shape",
            "tol_position",
            "tol_orientation",
            "max_iterations",
            "mode",
            "method",
            "arm",
            "obstacles_nan",
            "obstacles_zero_normal",
            "obstacles_shape",
            "obstacles_junk",
            "clearance_margin",
        ]
    ),
    bad=GARBAGE_VALUES,
    kind=st.sampled_from(["scaled", "sheared", "reflection", "zero", "last_row"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_bad_solve_input_is_a_value_error_naming_it(arm_data, method, case, bad, kind, seed):
    arm = arm_data[0]
    rng = np.random.default_rng(seed)
    X = arm.fk(np.clip(np.zeros(arm.nq), arm.q_lower, arm.q_upper))
    kwargs = dict(mode="pose", method=method)
    target = X
    name = "X_BT_target"
    if case == "target_nan":
        target = X.copy()
        target[rng.integers(0, 3), 3] = bad
        kwargs["mode"] = str(rng.choice(MODES))
    elif case == "target_shape":
        target = np.zeros(tuple(int(s) for s in rng.integers(1, 6, rng.integers(1, 3))))
        if target.shape == (4, 4) or target.shape == (3,):
            target = np.zeros((2, 5))
        kwargs["mode"] = str(rng.choice(MODES))
    elif case == "target_string":
        target = "pose"
        kwargs["mode"] = str(rng.choice(MODES))
    elif case == "pose_rotation":
        target = _bad_rotation(kind, rng)
        if kind == "last_row":
            kwargs["mode"] = str(rng.choice(["pointing", "pose"]))
    elif case == "pointing_zero_axis":
        target = X.copy()
        target[:3, 0] = 0.0
        kwargs["mode"] = "pointing"
    elif case == "q0_nan":
        q0 = np.zeros(arm.nq)
        q0[rng.integers(0, arm.nq)] = bad
        kwargs["q0"], name = q0, "q0"
    elif case == "q0_shape":
        kwargs["q0"], name = np.zeros(arm.nq + int(rng.integers(1, 3))), "q0"
    elif case in ("tol_position", "tol_orientation"):
        kwargs[case], name = [0.0, -1e-3, bad, "tight", None, [1e-3]][int(rng.integers(0, 6))], case
    elif case == "max_iterations":
        junk = [0, -3, 2.5, True, math.nan, math.inf, "7", [3]]
        kwargs[case], name = junk[int(rng.integers(0, len(junk)))], case
    elif case == "mode":
        kwargs["mode"], name = "orientation", "mode"
    elif case == "method":
        kwargs["method"], name = "newton", "method"
    elif case.startswith("obstacles"):
        points, normals = rng.uniform(-1, 1, (3, 3)), rng.normal(size=(3, 3))
        if case == "obstacles_nan":
            points[1, 2] = bad
        elif case == "obstacles_zero_normal":
            normals[2] = 0.0
        elif case == "obstacles_shape":
            normals = normals[:2]
        kwargs["obstacles"] = "junk" if case == "obstacles_junk" else (points, normals)
        name = "obstacles"
    elif case == "clearance_margin":
        kwargs[case], name = [-0.01, bad, "wide", None][int(rng.integers(0, 4))], case
    elif case == "arm":
        with pytest.raises(ValueError, match="arm"):
            solve("not an arm", X, **kwargs)
        return
    with pytest.raises(ValueError, match=name):
        solve(arm, target, **kwargs)


@SETTINGS
@given(
    case=st.sampled_from(
        ["n_modules", "link_length", "link_radius", "joint_lower", "joint_upper", "X_WB"]
    ),
    bad=GARBAGE_VALUES,
    kind=st.sampled_from(["scaled", "sheared", "reflection", "zero", "last_row"]),
    n=st.integers(3, 12),
)
def test_bad_arm_input_is_a_value_error_naming_it(case, bad, kind, n):
    rng = np.random.default_rng(n)
    args = dict(
        n_modules=n,
        link_length=0.2,
        link_radius=0.02,
        joint_lower=-0.5,
        joint_upper=0.5,
        X_WB=None,
    )
    name = case
    if case == "n_modules":
        args[case] = [0, -2, 2.5, True, "3"][n % 5]
    elif case in ("link_length", "link_radius"):
        v = np.full(n, 0.2)
        v[n // 2] = [0.0, -0.1, bad][n % 3]
        args[case] = v
    elif case in ("joint_lower", "joint_upper"):
        v = np.full(2 * n, -0.5 if case == "joint_lower" else 0.5)
        v[n] = bad
        args[case] = v if n % 2 else v[:-1]
    elif case == "X_WB":
        args[case] = _bad_rotation(kind, rng)
    with pytest.raises(ValueError, match=name):
        SnakeArm(**args)


def test_crossed_limits_are_a_value_error():
    with pytest.raises(ValueError, match="joint_lower"):
        SnakeArm(3, 0.2, 0.02, [0.3, -0.5], [0.2, 0.5])
