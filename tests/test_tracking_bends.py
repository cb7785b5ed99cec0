"""track() in a curved pipe and an S-bend, with steps too long for one local solve.

Alg. 4's fallback splits such a step into 2, 4, 8 ... sub-steps. These tests count the
solves themselves (a wrapper around the solver), check where the sub-step targets lie,
and recompute every figure TrackResult reports: the errors and clearances by the
independent oracles of tests/test_oracles.py, ``max_joint_step`` from the q's,
``substeps`` from the solves counted.
"""

import math

import numpy as np
import pytest
from perturb import nudges
from test_oracles import chain, sampled_pipe_clearance, task_errors

from drake_snake import Solver, solve
from drake_snake.scenario import load_scenario, transported_frames
from drake_snake.tracking import MAX_JOINT_STEP, track

MARGIN = 0.005
TOL_P, TOL_O = 1e-5, math.radians(0.01)


def centerline_poses(pipe, s):
    """Tool poses on the centerline at arc lengths s, x along the tangent, no twist."""
    R = transported_frames(pipe, s, np.array([0.0, 1.0, 0.0]))
    X = np.tile(np.eye(4), (len(s), 1, 1))
    for i, si in enumerate(s):
        X[i, :3, 3] = pipe.point_at(si)[0]
        X[i, :3, :3] = R[i]
    return X


class CountingSolve:
    """Wraps Solver.solve (every solver, also those track() derives with other
    options): records every target it is asked for."""

    def __init__(self, monkeypatch):
        self.targets = []
        original = Solver.solve
        calls = self.targets

        def counted(solver, X_BT, *args, **kwargs):
            calls.append(np.array(X_BT, dtype=float))
            return original(solver, X_BT, *args, **kwargs)

        monkeypatch.setattr(Solver, "solve", counted)


CASES = {
    # tool 30 cm back along the bend in five moves (measured: 56 extra solves)
    "curved_pipe": np.linspace(1.6, 1.3, 6),
    # 24 cm back through the S-bend in two moves (measured: 45 extra solves)
    "s_bend": np.linspace(1.69, 1.45, 3),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request):
    sc = load_scenario(request.param)
    arm, pipe = sc.make_arm(), sc.make_pipe()
    return request.param, arm, pipe, centerline_poses(pipe, CASES[request.param])


def test_long_steps_are_split_and_every_target_is_met(case, monkeypatch):
    name, arm, pipe, targets = case
    calls = CountingSolve(monkeypatch)
    run = track(arm, targets, pipe=pipe, clearance_margin=MARGIN)
    # reported sub-steps = the solves beyond one per target
    assert run.substeps == len(calls.targets) - len(targets)
    # more than the one global retry per step: the moves were subdivided
    assert run.substeps > 2 * (len(targets) - 1), run.substeps
    assert run.success and run.converged_fraction == 1.0
    # every intermediate target lies on the straight line between two waypoints (a
    # fraction i / 2^k of the way, or, for a reshaping sub-step, as far as the shape has
    # gone); the last solve of each step is the waypoint itself
    p = targets[:, :3, 3]
    inner = 0
    for X in calls.targets:
        if any(np.allclose(X, T, atol=1e-12) for T in targets):
            continue
        inner += 1
        for a, b in zip(p[:-1], p[1:], strict=True):
            s = float(np.dot(X[:3, 3] - a, b - a) / np.dot(b - a, b - a))
            if np.allclose(X[:3, 3], a + s * (b - a), atol=1e-12) and 0 < s < 1:
                break
        else:
            raise AssertionError(f"sub-step target {X[:3, 3]} is off every segment")
    assert inner >= 2
    # what each step returns is the result for its own waypoint, met and clear
    for X, res in zip(targets, run.results, strict=True):
        pos, ori = task_errors(arm, res.q, X, "pose")
        assert pos <= TOL_P and ori <= TOL_O
        P, _ = chain(arm, res.q)
        per_link, step = sampled_pipe_clearance(P, arm.link_radii, pipe.vertices, pipe.radius)
        assert np.min(per_link) >= MARGIN - 1e-9
        assert np.min(per_link) - step - 1e-12 <= res.clearance <= np.min(per_link) + 1e-12


def test_reported_figures_equal_recomputed_ones(case):
    name, arm, pipe, targets = case
    run = track(arm, targets, pipe=pipe, clearance_margin=MARGIN)
    Q = np.array([r.q for r in run.results])
    # with no q0 the first result is the reference (no step before it)
    assert run.max_joint_step == np.max(np.abs(np.diff(Q, axis=0)))
    np.testing.assert_array_equal(run.q, Q)
    sampled = []
    for res in run.results:
        P, _ = chain(arm, res.q)
        per_link, step = sampled_pipe_clearance(P, arm.link_radii, pipe.vertices, pipe.radius)
        sampled.append(np.min(per_link))
    assert run.min_clearance == min(r.clearance for r in run.results)
    assert min(sampled) - step - 1e-12 <= run.min_clearance <= min(sampled) + 1e-12
    # the sub-steps keep the joints moving gently: a step that jumped to the end in one
    # solve moved a joint by 74 deg in the curved pipe; the dense path the arm takes
    # moves no joint by more than MAX_JOINT_STEP at a time, and only a waypoint reached
    # off the tool path moves the joints far between waypoints
    assert 0.0 < run.max_joint_step
    assert np.max(np.abs(np.diff(run.path, axis=0))) <= MAX_JOINT_STEP + 1e-12
    for i, event in enumerate(run.events[1:], start=1):
        if event != "off_path":
            assert np.max(np.abs(Q[i] - Q[i - 1])) < math.radians(45.0), (i, event)


def test_max_joint_step_counts_the_move_from_q0(case):
    name, arm, pipe, _ = case
    q0 = np.zeros(arm.nq)
    s0 = CASES[name][0]
    targets = centerline_poses(pipe, [s0, s0 - 0.01])  # one long move, then a short one
    run = track(arm, targets, pipe=pipe, q0=q0, clearance_margin=MARGIN)
    Q = np.vstack([q0, [r.q for r in run.results]])
    expected = np.max(np.abs(np.diff(Q, axis=0)))
    assert run.max_joint_step == expected
    # from the straight arm deep into the pipe is the largest move here
    assert expected == np.max(np.abs(run.results[0].q))
    assert expected > np.max(np.abs(run.results[1].q - run.results[0].q))


def test_min_clearance_is_the_smallest_over_the_steps():
    sc = load_scenario("curved_pipe")
    arm, pipe = sc.make_arm(), sc.make_pipe()
    # the tool going deeper: the clearance changes from step to step
    targets = centerline_poses(pipe, np.linspace(1.46, 1.64, 4))
    run = track(arm, targets, pipe=pipe, clearance_margin=MARGIN)
    clearances = [r.clearance for r in run.results]
    assert max(clearances) - min(clearances) > 1e-4
    assert run.min_clearance == min(clearances)


def test_prefer_continuity_keeps_the_converged_answer_nearest_the_start():
    """Tracking's last resort (option prefer_continuity): every attempt runs and the
    converged answer that moves the joints least wins. It is never farther from q0 than
    the default's first converged answer, which is one of its candidates, and on these
    targets it is often nearer (measured: by over 1 deg on 17 of 38)."""
    from drake_snake import SnakeArm
    from drake_snake.bench.sets import random_set

    arm = SnakeArm.paper()
    targets = random_set(arm, 40, seed=21)
    q0 = solve(arm, targets[0]).q
    nearer = 0
    for X in targets[1:]:
        near = solve(arm, X, q0=q0, prefer_continuity=True)
        first = solve(arm, X, q0=q0)
        if not (near.success and first.success):
            continue
        d_near, d_first = np.max(np.abs(near.q - q0)), np.max(np.abs(first.q - q0))
        assert d_near <= d_first + 1e-12
        nearer += d_near < d_first - math.radians(1.0)
    assert nearer >= 10, nearer


def test_a_cold_start_in_a_pipe_keeps_the_straightest_shape():
    """The Table IV target (the curved pipe's last waypoint), solved cold: in a pipe the
    solver tries every attempt and keeps the converged shape of least |q|^2. Measured:
    0.37 rad^2 (Eq. 6 variance 2 deg^2 per joint); the first attempt to converge there
    leaves 2.75 rad^2. The same on the 12 copies of the target nudged by 1 um / 1 urad
    (tests/perturb.py): the verdict does not hinge on the last bits."""
    sc = load_scenario("curved_pipe")
    arm, pipe = sc.make_arm(), sc.make_pipe()
    X = np.linalg.inv(arm.X_WB) @ sc.make_targets()[-1]
    for name, D in nudges():
        res = solve(arm, D @ X, pipe=pipe, clearance_margin=MARGIN)
        assert res.success, name
        assert res.q @ res.q < 1.0, (name, res.q @ res.q)


def test_one_tracking_step_splits_a_long_move(monkeypatch):
    """tracking_step (Alg. 4's step, the controller's too) on its own: a 20 cm move along
    the bend fails as one local solve, and the move split into sub-steps succeeds; the
    extra solves it reports are the ones it made. Both verdicts hold on the 12 nudged
    copies of the move too (tests/perturb.py)."""
    from drake_snake.tracking import tracking_step

    sc = load_scenario("curved_pipe")
    arm, pipe = sc.make_arm(), sc.make_pipe()
    X_prev, X = centerline_poses(pipe, [1.6, 1.4])
    for name, D in nudges()[1:]:
        q0 = solve(arm, D @ X_prev, pipe=pipe, clearance_margin=MARGIN).q
        local = solve(arm, D @ X, q0=q0, pipe=pipe, clearance_margin=MARGIN, local_only=True)
        assert not local.success, name
        res, _ = tracking_step(arm, D @ X, q0, D @ X_prev, pipe=pipe, clearance_margin=MARGIN)
        assert res.success, name
    q0 = solve(arm, X_prev, pipe=pipe, clearance_margin=MARGIN).q
    local = solve(arm, X, q0=q0, pipe=pipe, clearance_margin=MARGIN, local_only=True)
    assert not local.success  # one local step is not enough
    calls = CountingSolve(monkeypatch)
    res, extra = tracking_step(arm, X, q0, X_prev, pipe=pipe, clearance_margin=MARGIN)
    assert extra == len(calls.targets) - 1 >= 2
    assert res.success
    pos, ori = task_errors(arm, res.q, X, "pose")
    assert pos <= TOL_P and ori <= TOL_O
    # the solves after the first are sub-steps on the way (fractions of the move)
    inner = [T for T in calls.targets[1:] if not np.allclose(T, X, atol=1e-12)]
    assert inner, "no sub-step target between the two waypoints"


def test_a_wedged_move_is_tracked_by_reshaping_the_body():
    """The curved pipe's fourth 6 cm move (1.42 -> 1.36 m along the bend): the arm rides
    the wall, and local sub-steps along the tool path stop short (a sub-step of 1/16 of
    the move still turns a joint by more than MAX_JOINT_STEP). The global answer
    nearest the arm is 39 deg away and the straight joint-space move there leaves the
    tool path. Reshaping towards it while the tool follows the path reaches the
    waypoint: every q of the dense path is within MAX_JOINT_STEP of the one before,
    clear of the wall by the margin (by dense sampling) and the tool on the straight
    line between the two waypoints, to the solver's tolerance.

    The verdict is a rate over the path and its 12 copies nudged by 1 um / 1 urad
    (tests/perturb.py): the move is wedged on every copy, and reshaping reaches the
    waypoint on most (measured: 12 of 13; turned by 1 urad about y the reshaping
    stops short, the waypoint is held); the dense path is checked on the first copy
    where it does."""
    from drake_snake import tracking

    sc = load_scenario("curved_pipe")
    arm, pipe = sc.make_arm(), sc.make_pipe()
    solver = tracking._solver(arm, "pose", pipe, "scfabrik", MARGIN, {})
    local = solver.with_options(solver.options.local_step())
    reshaped = 0
    for name, D in nudges():
        targets = np.array([D @ X for X in centerline_poses(pipe, CASES["curved_pipe"])])
        run = track(arm, targets, pipe=pipe, clearance_margin=MARGIN)
        assert run.tracked[:3] == (True,) * 3, (name, run.events)
        # the move in question: the sub-steps alone do not get there
        q_a = run.results[2].q
        last, _, _ = tracking._continued(local, targets[2], targets[3], q_a, None)
        assert last is None, name
        if run.events[3] != "subdivided":
            assert not run.tracked[3], name
            continue
        if not reshaped:  # the dense path of the first copy that reshapes
            _check_the_reshaped_move(arm, pipe, targets, run)
        reshaped += 1
    assert reshaped >= 10, reshaped


def _check_the_reshaped_move(arm, pipe, targets, run):
    """The dense path of the move 2 -> 3: bounded, clear, the tool on the segment
    between the waypoints."""
    rows = run.path[run.path_index[2] : run.path_index[3] + 1]
    assert run.tracked[3]
    assert len(rows) > 2
    assert np.max(np.abs(np.diff(rows, axis=0))) <= MAX_JOINT_STEP + 1e-12
    a, b = targets[2][:3, 3], targets[3][:3, 3]
    slack = TOL_P / np.linalg.norm(b - a)
    for q in rows:
        P, _ = chain(arm, q)
        per_link, step = sampled_pipe_clearance(P, arm.link_radii, pipe.vertices, pipe.radius)
        assert np.min(per_link) >= MARGIN - step - 1e-9
        p = P[-1]
        s = float(np.dot(p - a, b - a) / np.dot(b - a, b - a))
        assert -slack <= s <= 1.0 + slack
        assert np.linalg.norm(p - (a + s * (b - a))) <= TOL_P
