"""The public API as an outsider meets it: odd arms (1-2 modules, zero-width and one-sided
limits), pipes nobody designed (kinks, near-collinear points, tiny segments, huge or
narrow bores), tracks and insertions with bad or hard targets, and the documented
ways of passing bad input. Every call returns a finite answer within the joint limits
whose CONVERGED an independent oracle confirms (FK and sampled pipe clearance from
tests/test_oracles.py), or raises a ValueError naming the argument. A generous wall-clock
bound per call guards against hangs (no speed is asserted).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest
from examples import examples
from hypothesis import given
from hypothesis import strategies as st
from test_oracles import chain, sampled_pipe_clearance, task_errors

from drake_snake import Pipe, SnakeArm, Solver, Status, insert, solve, track
from drake_snake.gauntlet import FAMILIES, generate, natural_roll
from drake_snake.solvers.types import DEFAULT_TOL_ORIENTATION, DEFAULT_TOL_POSITION
from drake_snake.tracking import EVENT_COLD, MAX_JOINT_STEP

MODES = ("position", "pointing", "pose")
#: a call taking longer than this (s) is a hang, not a slow solve
HANG = 60.0


@pytest.fixture(autouse=True, scope="module")
def compiled():
    """The kernels compiled (or loaded from numba's cache) before any call is timed."""
    arm = SnakeArm.paper()
    pipe = Pipe([[0.5, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.1)
    X = frame([1.3, 0.0, 0.0])
    for mode in MODES:
        solve(arm, X, mode=mode)
        track(arm, [X, X], mode=mode, pipe=pipe, clearance_margin=0.002)
    insert(arm.with_feed_range((-1.0, 0.5)), pipe, [0.8], mode="pose", inspection=X)


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    assert time.perf_counter() - t0 < HANG, "the call hung"
    return out


def frame(p, x=(1.0, 0.0, 0.0), roll=0.0):
    """A tool pose at p with its x axis along x, rolled by ``roll`` about it."""
    x = np.asarray(x, float) / np.linalg.norm(x)
    h = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(h, x)
    y /= np.linalg.norm(y)
    z = np.cross(x, y)
    c, s = math.cos(roll), math.sin(roll)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([x, c * y + s * z, -s * y + c * z])
    X[:3, 3] = p
    return X


def check_result(arm, res, X, mode, pipe=None, margin=0.0, tol_p=DEFAULT_TOL_POSITION):
    """The invariants of every IkResult, by independent measures."""
    q = np.asarray(res.q)
    assert q.shape == (arm.nq,) and np.all(np.isfinite(q))
    assert np.all(q >= arm.q_lower) and np.all(q <= arm.q_upper)
    assert isinstance(res.status, Status)
    for v in (res.position_error, res.orientation_error):
        assert math.isfinite(v) and v >= 0.0
    assert not math.isnan(res.clearance)
    if res.status is Status.CONVERGED:
        e_p, e_o = task_errors(arm, q, X, mode)
        assert e_p <= tol_p * (1 + 1e-6) + 1e-12
        assert e_o <= DEFAULT_TOL_ORIENTATION * (1 + 1e-6) + 1e-12
        if pipe is not None:
            P, _ = chain(arm, q)
            per_link, step = sampled_pipe_clearance(P, arm.link_radii, pipe.vertices, pipe.radius)
            assert per_link.min() >= margin - step - 1e-7, "CONVERGED in the wall"


# ---------------------------------------------------------------------- odd arms
@st.composite
def odd_arms(draw):
    """Arms an outsider might build: 1-16 modules, mixed lengths, limits one-sided,
    zero-width on some joints, or wider than a half turn."""
    n = draw(st.integers(1, 16))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    lengths = rng.uniform(0.02, 0.4, n) if draw(st.booleans()) else 0.2
    kind = draw(st.sampled_from(["symmetric", "one_sided", "zero_width", "wide"]))
    if kind == "symmetric":
        lo = -rng.uniform(0.1, 1.2, 2 * n)
        hi = -lo
    elif kind == "one_sided":
        lo = rng.uniform(0.0, 0.3, 2 * n)
        hi = lo + rng.uniform(0.0, 0.8, 2 * n)
    elif kind == "zero_width":
        lo = -rng.uniform(0.2, 0.8, 2 * n)
        hi = -lo
        frozen = rng.uniform(size=2 * n) < 0.4
        lo[frozen] = hi[frozen] = rng.uniform(-0.3, 0.3, int(frozen.sum()))
    else:
        lo = -rng.uniform(2.0, 4.0, 2 * n)
        hi = -lo
    return SnakeArm(n, lengths, 0.01, lo, hi), rng


@examples(150)
@given(odd_arms(), st.sampled_from(MODES), st.sampled_from(["fk", "random", "far", "base"]))
def test_odd_arms_solve_to_a_sensible_answer(arm_rng, mode, where):
    arm, rng = arm_rng
    if where == "fk":
        X = arm.fk(rng.uniform(arm.q_lower, arm.q_upper))
    elif where == "random":
        X = frame(rng.uniform(-1.0, 1.0, 3) * arm.length, rng.normal(size=3), rng.uniform(-3, 3))
    elif where == "far":
        X = frame([3.0 * arm.length, 0.1, 0.0])
    else:
        X = frame([0.0, 0.0, 0.0])
    q0 = rng.uniform(arm.q_lower, arm.q_upper) if rng.uniform() < 0.5 else None
    res = timed(solve, arm, X, mode=mode, q0=q0)
    check_result(arm, res, X, mode)
    assert res.iterations <= Solver(arm, mode=mode).max_iterations
    if where == "far":
        assert res.status is Status.UNREACHABLE


@examples(40)
@given(odd_arms(), st.sampled_from(MODES))
def test_odd_arms_track_within_the_bound_or_say_so(arm_rng, mode):
    arm, rng = arm_rng
    q = rng.uniform(arm.q_lower, arm.q_upper)
    dq = rng.uniform(-1.0, 1.0, arm.nq) * 0.02
    targets = [arm.fk(np.clip(q + k * dq, arm.q_lower, arm.q_upper)) for k in range(4)]
    run = timed(track, arm, targets, mode=mode)
    _check_track(arm, run, targets, mode, None)


def _check_track(arm, run, targets, mode, pipe, margin=0.0, q0=None):
    assert len(run.results) == len(targets)
    for r, X in zip(run.results, targets, strict=True):
        check_result(arm, r, X, mode, pipe, margin)
    # the reported largest step is the true one (from q0, or the first result)
    Q = np.array([run.results[0].q if q0 is None else q0] + [r.q for r in run.results])
    assert run.max_joint_step == pytest.approx(float(np.max(np.abs(np.diff(Q, axis=0)))))
    path = np.asarray(run.path)
    assert np.all(np.isfinite(path))
    for k, r in enumerate(run.results):
        assert np.array_equal(path[run.path_index[k]], r.q)
        if k == 0 or run.events[k] == EVENT_COLD:
            continue
        # after a start: every step within the bound, on the way to waypoint k
        rows = path[run.path_index[k - 1] : run.path_index[k] + 1]
        assert np.max(np.abs(np.diff(rows, axis=0)), initial=0.0) <= MAX_JOINT_STEP + 1e-12


def test_track_in_position_mode_takes_points_as_solve_does():
    arm = SnakeArm.paper()
    points = [[1.5, 0.0, 0.1], [1.5, 0.01, 0.1], [1.5, 0.02, 0.1]]
    poses = [frame(p) for p in points]
    by_pose = track(arm, poses, mode="position")
    for targets in (points, np.array(points), [np.array(p) for p in points]):
        run = track(arm, targets, mode="position")
        np.testing.assert_array_equal(run.q, by_pose.q)
        assert run.events == by_pose.events
    assert solve(arm, points[0], mode="position").success
    with pytest.raises(ValueError, match=r"X_BT_targets\[0\] must have shape \(4, 4\)"):
        track(arm, points, mode="pose")
    with pytest.raises(ValueError, match=r"X_BT_targets\[1\] contains NaN"):
        track(arm, [points[0], [np.nan, 0.0, 0.0]], mode="position")
    with pytest.raises(ValueError, match=r"\(N, 4, 4\) or \(N, 3\) in position mode"):
        track(arm, np.zeros((2, 2)), mode="position")


# ---------------------------------------------------------------------- odd pipes
def _kinked(rng, k):
    """A centerline of k points from a mouth near the base, turning by up to 170 deg."""
    pts = [np.array([rng.uniform(-0.2, 0.6), rng.uniform(-0.2, 0.2), 0.0])]
    d = np.array([1.0, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)])
    for _ in range(k - 1):
        d /= np.linalg.norm(d)
        pts.append(pts[-1] + rng.choice([1e-6, 0.01, 0.3, 1.0]) * d)
        turn = rng.uniform(0.0, math.radians(170.0))
        axis = np.cross(d, rng.normal(size=3))
        axis /= np.linalg.norm(axis)
        d = d * math.cos(turn) + np.cross(axis, d) * math.sin(turn)
    return np.array(pts)


@st.composite
def odd_pipes(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["two", "near_collinear", "kinked", "blended"]))
    if kind == "two":
        c = np.array([[rng.uniform(-0.5, 0.8), 0.0, 0.0], [2.5, rng.uniform(-0.3, 0.3), 0.0]])
    elif kind == "near_collinear":
        c = np.array([[0.3, 0.0, 0.0], [1.0, 0.0, 0.0], [2.5, rng.uniform(-1e-7, 1e-7), 0.0]])
    else:
        c = _kinked(rng, int(rng.integers(3, 6)))
    radius = float(rng.choice([0.04, 0.09, 0.14, 5.0]))
    blend = float(rng.uniform(0.0, 0.2)) if kind == "blended" else 0.0
    try:
        pipe = Pipe(c, radius, blend)
    except ValueError as exc:
        # only what the contract refuses: a blend that does not fit a short segment
        assert "blend_radius" in str(exc)
        pipe = Pipe(c, radius)
    return pipe, rng


@examples(150)
@given(odd_pipes(), st.sampled_from(["position", "pose"]), st.booleans())
def test_odd_pipes_never_report_converged_in_the_wall(pipe_rng, mode, inside):
    pipe, rng = pipe_rng
    arm = SnakeArm(10, 0.2, 0.02, -0.8, 0.8)
    margin = 0.002
    s = rng.uniform(0.0, pipe.length)
    p, t = pipe.point_at(s)
    if not inside:  # in the wall, or beyond it
        n = np.cross(t, rng.normal(size=3))
        p = p + rng.uniform(0.5, 2.0) * pipe.radius * n / np.linalg.norm(n)
    X = frame(p, t, rng.uniform(-math.pi, math.pi))
    res = timed(solve, arm, X, mode=mode, pipe=pipe, clearance_margin=margin)
    check_result(arm, res, X, mode, pipe, margin)


@examples(30)
@given(odd_pipes())
def test_odd_pipes_track_without_nan_or_unreported_jumps(pipe_rng):
    pipe, rng = pipe_rng
    arm = SnakeArm(10, 0.2, 0.02, -0.8, 0.8)
    s0 = rng.uniform(0.2, 1.0) * min(pipe.length, arm.length)
    targets = [frame(*pipe.point_at(s0 + 0.01 * k)) for k in range(3)]
    run = timed(track, arm, targets, pipe=pipe, clearance_margin=0.002)
    _check_track(arm, run, targets, "pose", pipe, 0.002)


def test_a_failed_cold_start_in_the_wall_is_not_the_next_start():
    # a sharp 90 deg corner the arm cannot take: the first waypoint's best q cuts the
    # wall (MAX_ITERATIONS, not OBSTRUCTED); the next waypoint is still a cold start
    # from q0, as for EVENT_COLD, not a warm start from inside the wall
    arm = SnakeArm.paper()
    pipe = Pipe([[0.3, 0.0, 0.0], [1.2, 0.0, 0.0], [1.2, 0.8, 0.0]], 0.14)
    X0, X1 = frame([1.1, 0.0, 0.0]), frame([1.1, 0.01, 0.0])
    run = track(arm, [X0, X1], pipe=pipe, clearance_margin=0.002)
    first = run.results[0]
    assert not first.success and first.clearance < 0.0
    assert run.events == (EVENT_COLD, EVENT_COLD)
    alone = solve(arm, X1, pipe=pipe, clearance_margin=0.002)
    np.testing.assert_array_equal(run.results[1].q, alone.q)


@pytest.mark.parametrize(
    "centerline",
    [
        [[0.3, 0.0, 0.0], [1e200, 0.0, 0.0]],
        [[-1e300, 0.0, 0.0], [1e300, 0.0, 0.0], [1e300, 1e300, 0.0]],
    ],
)
def test_a_centerline_whose_lengths_overflow_is_a_value_error(centerline):
    with pytest.raises(ValueError, match="centerline"):
        Pipe(centerline, 0.14)


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("tol", [1e-300, 1e-30, 1e-16, 1e-12])
def test_a_chord_tolerance_too_fine_to_sample_is_a_value_error(tol):
    # 1e-16 used to sample the arc for minutes, 1e-30 to divide by zero
    corner = [[0.3, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    with pytest.raises(ValueError, match="chord_tolerance"):
        timed(Pipe, corner, 0.14, 0.3, chord_tolerance=tol)


@pytest.mark.parametrize("blend", [1e-300, 1e-20, 1e-10])
def test_a_blend_shorter_than_a_repeated_point_is_a_sharp_corner(blend):
    corner = [[0.3, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no division by a zero-length arc
        pipe = Pipe(corner, 0.14, blend)
        sharp = Pipe(corner, 0.14)
        np.testing.assert_array_equal(pipe.vertices, sharp.vertices)
        for s in np.linspace(0.0, pipe.length, 9):
            p, t = pipe.point_at(s)
            assert np.all(np.isfinite(p)) and np.all(np.isfinite(t))
            c, s_c, t_c = pipe.closest_point(p + [0.0, 0.0, 0.05])
            assert np.all(np.isfinite(c)) and math.isfinite(s_c) and np.all(np.isfinite(t_c))


@pytest.mark.parametrize("method", [[], {}, ["scfabrik"]], ids=repr)
def test_an_unhashable_method_is_a_value_error_naming_it(method):
    from drake_snake.controller import ScfabrikController
    from drake_snake.scenario import ControllerParams

    arm = SnakeArm.paper()
    X = frame([1.6, 0.3, 0.2])
    for call in (
        lambda: solve(arm, X, method=method),
        lambda: Solver(arm, method=method),
        lambda: track(arm, [X], method=method),
        lambda: ScfabrikController(arm, 0.01, ControllerParams(method=method)),
        lambda: ControllerParams(method=method).validate(),
    ):
        with pytest.raises(ValueError, match="method must be one of"):
            call()


@pytest.mark.parametrize(
    "q0", [np.zeros(20, complex), [0.0] * 19 + [1j], np.full(20, 0.1 + 0.2j)], ids=str
)
def test_a_complex_q0_is_a_value_error_naming_it(q0):
    arm = SnakeArm.paper()
    X = frame([1.6, 0.3, 0.2])
    for call in (
        lambda: solve(arm, X, q0=q0),
        lambda: Solver(arm).solve(X, q0=q0),
        lambda: track(arm, [X], q0=q0),
    ):
        with pytest.raises(ValueError, match="q0 must be real"):
            call()


def test_complex_arm_and_pipe_data_are_value_errors_naming_them():
    with pytest.raises(ValueError, match="link_length must be real"):
        SnakeArm(3, [0.2, 0.2, 0.2 + 1e-3j], 0.02, -1.0, 1.0)
    with pytest.raises(ValueError, match="centerline must be real"):
        Pipe(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1j]]), 0.1)


def _insertion():
    arm = SnakeArm.paper(feed_range=(-1.0, 0.5))
    pipe = Pipe([[0.5, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.1)
    X = frame([1.3, 0.05, 0.0])
    return arm, pipe, X


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"inspection": np.full((4, 4), np.nan)}, "inspection"),
        ({"inspection": np.eye(3)}, "inspection"),
        ({"inspection": np.diag([2.0, 1.0, 1.0, 1.0])}, "inspection"),
        ({"inspection_mode": "position"}, "inspection_mode"),
        ({"inspection_modules": 0}, "inspection_modules"),
        ({"inspection_modules": 2.5}, "inspection_modules"),
        ({"inspection_modules": float("nan")}, "inspection_modules"),
        ({"inspection_modules": "3"}, "inspection_modules"),
    ],
)
def test_bad_inspection_arguments_of_insert_are_named_as_insert_calls_them(kwargs, name):
    arm, pipe, X = _insertion()
    kw = {"inspection": X, **kwargs}
    with pytest.raises(ValueError, match=f"^{name} "):
        insert(arm, pipe, [0.8], **kw)


@pytest.mark.parametrize("modules", [None, 4])
def test_insert_with_an_inspection_answers_within_limits_and_measured(modules):
    arm, pipe, X = _insertion()
    out = timed(insert, arm, pipe, [0.4, 0.8], inspection=X, inspection_modules=modules)
    ins = out.inspection
    assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.feed))
    assert ins is not None and np.all(np.isfinite(ins.q)) and arm.within_limits(ins.q)
    # the reported errors are the oracle's, for the base at the deepest depth's feed
    X_B0 = np.eye(4)
    X_B0[0, 3] = out.feed[-1]
    e_p, e_o = task_errors(arm, ins.q, np.linalg.inv(X_B0) @ X, "pose")
    assert ins.position_error == pytest.approx(e_p, abs=1e-9)
    assert ins.orientation_error == pytest.approx(e_o, abs=1e-9)
    met = e_p <= DEFAULT_TOL_POSITION and e_o <= DEFAULT_TOL_ORIENTATION
    assert not ins.success or met


# ---------------------------------------------------------------------- other arms
OTHER_ARMS = {
    "8x250mm": SnakeArm(8, 0.25, 0.0275, -np.radians(45.0), np.radians(45.0)),
    "16x100mm_asym": SnakeArm(16, 0.1, 0.02, np.radians([-20.0, -40.0]), np.radians([50.0, 30.0])),
}


@pytest.mark.parametrize("name, mode", [("8x250mm", "pose"), ("16x100mm_asym", "pointing")])
def test_gauntlet_pipes_made_for_another_arm(name, mode):
    arm = OTHER_ARMS[name]
    pipes = generate(len(FAMILIES), seed=11, arm=arm)
    assert [gp.family for gp in pipes] == list(FAMILIES)
    margin = 0.005
    for gp in pipes[:3]:
        pipe = gp.pipe()
        X = gp.targets(pipe)
        cold = timed(solve, arm, X[0], mode=mode, pipe=pipe, clearance_margin=margin)
        check_result(arm, cold, X[0], mode, pipe, margin)
        run = timed(track, arm, X, mode=mode, pipe=pipe, clearance_margin=margin)
        _check_track(arm, run, list(X), mode, pipe, margin)


def test_generate_for_another_arm_uses_its_reach_and_roll():
    arm = OTHER_ARMS["16x100mm_asym"]
    for gp in generate(5, seed=11, arm=arm):
        pipe = gp.pipe()
        roll0, s_laid = natural_roll(pipe, arm)
        # the deepest waypoint: where this arm laid along the pipe reaches, less <= 5 cm
        assert s_laid - 0.05 - 1e-12 <= max(gp.s) <= s_laid + 1e-12
        if gp.family != "straight_roll":  # the natural roll, give or take 10 deg
            assert abs(math.remainder(gp.roll[0] - roll0, 2 * math.pi)) <= np.radians(10.0)
    with pytest.raises(ValueError, match="arm must be a SnakeArm"):
        generate(3, arm="paper")


# ---------------------------------------------------------------------- the Drake block
def _not_orthonormal():
    from pydrake.math import RigidTransform, RotationMatrix

    # pydrake's RotationMatrix takes this unchecked in release builds
    R = RotationMatrix(np.diag([1.0, 1.0, 1.0 + 1e-3]))
    return RigidTransform(R, [1.5, 0.0, 0.0])


def test_the_block_holds_on_a_target_that_is_not_a_rigid_transform():
    from pydrake.math import RigidTransform

    from drake_snake.controller import ScfabrikController, status_as_dict

    arm = SnakeArm.paper()
    block = ScfabrikController(arm, time_step=0.01)
    context = block.CreateDefaultContext()
    q_start = np.full(arm.nq, 0.1)
    block.SetPositions(context, q_start)
    port = block.get_X_WT_desired_input_port()
    bad = [_not_orthonormal(), RigidTransform(np.diag([1.0, 1.0, -1.0, 1.0]))]
    huge = np.eye(4)
    huge[:3, 3] = 1.7e308  # finite, but not once expressed in B
    for X in bad:
        port.FixValue(context, X)
        context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
        status = status_as_dict(block.get_status_output_port().Eval(context))
        assert status["target_valid"] == 0.0 and status["converged"] == 0.0
        np.testing.assert_array_equal(block.get_q_commanded_output_port().Eval(context), q_start)
    moved = ScfabrikController(
        SnakeArm.paper(X_WB=frame([-0.5, 0.2, 0.0], (1.0, 1.0, 0.0))), time_step=0.01
    )
    ctx = moved.CreateDefaultContext()
    moved.get_X_WT_desired_input_port().FixValue(ctx, RigidTransform(huge))
    ctx.SetDiscreteState(moved.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert status_as_dict(moved.get_status_output_port().Eval(ctx))["target_valid"] == 0.0
    # a good target again: the block moves
    port.FixValue(context, RigidTransform(frame([1.6, 0.3, 0.2])))
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context))
    status = status_as_dict(block.get_status_output_port().Eval(context))
    assert status["target_valid"] == 1.0
    assert not np.array_equal(block.get_q_commanded_output_port().Eval(context), q_start)


def test_a_users_diagram_survives_bad_targets_and_a_state_beyond_the_limits():
    from pydrake.common.value import AbstractValue
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, LeafSystem

    from drake_snake.controller import ScfabrikController
    from drake_snake.model import add_arm
    from drake_snake.station import pd_gains

    arm = SnakeArm.paper(X_WB=frame([0.2, -0.1, 0.05], (1.0, 0.3, 0.0)))
    X_good = arm.X_WB @ frame([1.6, 0.3, 0.2])
    schedule = [  # (from time, target): good, not orthonormal, NaN, out of reach, good
        (0.0, RigidTransform(X_good)),
        (0.04, _not_orthonormal()),
        (0.08, RigidTransform(RotationMatrix(), [np.nan, 0.0, 0.0])),
        (0.12, RigidTransform(arm.X_WB @ frame([50.0, 0.0, 0.0]))),
        (0.16, RigidTransform(X_good)),
    ]

    class Targets(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareAbstractOutputPort(
                "X_WT", lambda: AbstractValue.Make(RigidTransform()), self._calc
            )

        def _calc(self, context, output):
            t = context.get_time()
            output.set_value([X for t0, X in schedule if t >= t0 - 1e-12][-1])

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=4e-3), builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    instance = add_arm(plant, arm)
    plant.Finalize()
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance)
    for a, p, d in zip(plant.GetJointActuatorIndices(instance), kp, kd, strict=True):
        plant.get_joint_actuator(a).set_controller_gains(PdControllerGains(p=p, d=d))
    controller = builder.AddSystem(
        ScfabrikController(arm, time_step=0.02, plant=plant, model_instance=instance)
    )
    targets = builder.AddSystem(Targets())
    builder.Connect(targets.GetOutputPort("X_WT"), controller.GetInputPort("X_WT_desired"))
    builder.Connect(scene_graph.GetOutputPort("query"), controller.GetInputPort("geometry_query"))
    builder.Connect(plant.get_state_output_port(instance), controller.GetInputPort("state"))
    builder.Connect(
        controller.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
    )
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    # the plant starts a little beyond its joint limits; the command starts clipped
    q_beyond = np.where(np.arange(arm.nq) % 2 == 0, 0.8, -0.8)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), instance, q_beyond)
    ctx = controller.GetMyContextFromRoot(root)
    seen = []
    for t in np.arange(0.02, 0.24, 0.02):
        simulator.AdvanceTo(t)
        x = controller.GetOutputPort("desired_state").Eval(ctx)
        assert np.all(np.isfinite(x))
        assert arm.within_limits(x[: arm.nq], tol=1e-12)
        seen.append(controller.GetStatus(ctx)["target_valid"])
    assert 0.0 in seen and seen[-1] == 1.0


def test_add_arm_on_a_finalized_plant_is_a_value_error_not_an_abort():
    import subprocess
    import sys

    # in a child process: before the check, Drake aborted the interpreter here
    code = (
        "from pydrake.multibody.plant import MultibodyPlant\n"
        "from drake_snake.model import add_arm\n"
        "plant = MultibodyPlant(0.0)\n"
        "add_arm(plant)\n"
        "plant.Finalize()\n"
        "try:\n"
        "    add_arm(plant, model_name='second')\n"
        "except ValueError as exc:\n"
        "    print('ValueError:', exc)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "ValueError: plant is finalized" in out.stdout


@pytest.mark.parametrize("name", ["", "left::arm", "a<b"])
def test_add_arm_with_a_bad_model_name_is_a_value_error_naming_it(name):
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm

    with pytest.raises(ValueError, match="^model_name must"):
        add_arm(MultibodyPlant(0.0), SnakeArm.paper(), model_name=name)


def test_two_arms_in_one_plant_each_with_its_controller():
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.controller import ScfabrikController
    from drake_snake.model import add_arm

    left = SnakeArm.paper()
    right = SnakeArm(6, 0.15, 0.02, -0.9, 0.9, X_WB=frame([0.0, 2.0, 0.0], (0.0, 1.0, 0.0)))
    plant = MultibodyPlant(1e-3)
    i_left = add_arm(plant, left, model_name="left")
    i_right = add_arm(plant, right, model_name="right")
    plant.Finalize()
    for arm, instance in ((left, i_left), (right, i_right)):
        block = ScfabrikController(arm, 0.01, plant=plant, model_instance=instance)
        assert block.arm == arm
    with pytest.raises(ValueError, match="12 positions, the arm has nq = 20"):
        ScfabrikController(left, 0.01, plant=plant, model_instance=i_right)


def test_a_plant_or_model_instance_of_the_wrong_kind_is_a_value_error_naming_it():
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import ModelInstanceIndex

    from drake_snake.controller import ScfabrikController
    from drake_snake.model import add_arm

    plant = MultibodyPlant(1e-3)
    instance = add_arm(plant)
    arm = SnakeArm.paper()
    with pytest.raises(ValueError, match="plant must be finalized"):
        ScfabrikController(arm, 0.01, plant=plant, model_instance=instance)
    plant.Finalize()
    cases = [
        ("not a plant", instance, "plant must be a MultibodyPlant"),
        (plant, int(instance), "model_instance must be a ModelInstanceIndex"),
        (
            plant,
            ModelInstanceIndex(99),
            "model_instance ModelInstanceIndex.99. is not in the plant",
        ),
    ]
    for p, i, match in cases:
        with pytest.raises(ValueError, match=match):
            SnakeArm.from_plant(p, i)
        with pytest.raises(ValueError, match=match):
            ScfabrikController(arm, 0.01, plant=p, model_instance=i)
        with pytest.raises(ValueError, match=match):
            ScfabrikController(None, 0.01, plant=p, model_instance=i)


@pytest.mark.parametrize(
    "field, value",
    [
        ("tol_position", np.float32(1e-5)),
        ("clearance_margin", np.float64(0.002)),
        ("max_iterations", np.int64(100)),
        ("max_joint_speed", 2),
    ],
)
def test_controller_params_of_numpy_types_are_taken_as_validate_takes_them(field, value):
    from drake_snake.controller import ScfabrikController
    from drake_snake.scenario import ControllerParams

    params = ControllerParams(**{field: value})
    params.validate()
    block = ScfabrikController(SnakeArm.paper(), 0.01, params)
    assert getattr(block.params, field) == value


# ---------------------------------------------------------------------- scenario files
@pytest.mark.parametrize(
    "text, match",
    [
        ("arm: [\n", "s.yaml: while parsing"),
        ("arm:\n  n_modules: ten\n", "arm.n_modules must be an integer, got 'ten'"),
        ("pipe:\n  centerline: [[0.4, 0, 0], [1.5, 0, 0]]\n  radius: wide\n", "pipe.radius"),
        ("targets:\n  count: many\n", "targets.count must be an integer"),
        ("controller:\n  tol_position: small\n", "controller.tol_position must be a number"),
    ],
)
def test_scenario_files_with_bad_values_name_them(tmp_path, text, match):
    from drake_snake.scenario import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_scenario(path)


def test_a_number_that_pyyaml_reads_as_a_string_still_loads(tmp_path):
    from drake_snake.scenario import load_scenario

    path = tmp_path / "s.yaml"
    # PyYAML 1.1 reads 1e-5 (no dot) as a string; Drake's typed loader takes it as a float
    path.write_text(
        "pipe:\n  centerline: [[0.4, 0, 0], [1.5, 0, 0]]\n  radius: 0.14\n"
        "targets:\n  s_start: 0.5\n  s_end: 0.6\n"
        "controller:\n  tol_position: 1e-5\n"
    )
    assert load_scenario(path).controller.tol_position == 1e-5


def test_an_arm_welded_at_any_rotation_matches_its_plant():
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm, arm_differences

    rng = np.random.default_rng(5)
    for _ in range(20):
        arm = SnakeArm(4, 0.2, 0.02, -0.7, 0.7, X_WB=frame(rng.normal(size=3), rng.normal(size=3)))
        plant = MultibodyPlant(0.0)
        instance = add_arm(plant, arm)
        plant.Finalize()
        assert arm_differences(arm, SnakeArm.from_plant(plant, instance, link_radius=0.02)) == []
    # and a real difference is still one: 1e-6 rad about z
    c, s = math.cos(1e-6), math.sin(1e-6)
    X = arm.X_WB @ np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    turned = SnakeArm(4, 0.2, 0.02, -0.7, 0.7, X_WB=X)
    assert any("X_WB" in d for d in arm_differences(arm, turned))


@pytest.mark.parametrize("text", ["0.14", b"0.14"])
def test_a_number_given_as_text_is_a_value_error_naming_it(text):
    with pytest.raises(ValueError, match="radius must be a number"):
        Pipe([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], text)
    with pytest.raises(ValueError, match="clearance_margin"):
        Solver(SnakeArm.paper(), mode="pose", clearance_margin=text)
