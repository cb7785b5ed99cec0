"""Pipe-aware solving and trajectory tracking (§4.2, Alg. 4)."""

import numpy as np
import pytest

from drake_snake import SnakeArm, Status, solve
from drake_snake.pipe import Pipe
from drake_snake.solvers import Obstacles
from drake_snake.tracking import track

MARGIN = 0.002


def rolled(p, roll):
    c, s = np.cos(roll), np.sin(roll)
    X = np.eye(4)
    X[:3, :3] = [[1, 0, 0], [0, c, -s], [0, s, c]]
    X[:3, 3] = p
    return X


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


@pytest.fixture(scope="module")
def straight_pipe():
    """Entered at its mouth: the base sits on the entry plane."""
    return Pipe([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]], 0.14)


@pytest.fixture(scope="module")
def roll_run(arm, straight_pipe):
    """The roll-by-winding case: the tool held still 1.9 m deep, roll swept to +-30 deg."""
    rolls = np.radians(np.concatenate([np.linspace(0, 30, 31), np.linspace(30, -30, 61)]))
    targets = [rolled([1.9, 0.0, 0.0], r) for r in rolls]
    return targets, track(arm, targets, pipe=straight_pipe, clearance_margin=MARGIN)


def test_roll_in_a_straight_pipe_converges_every_step(arm, straight_pipe, roll_run):
    targets, run = roll_run
    assert run.success, [r.status for r in run.results]
    assert len(run.results) == len(targets)
    for X, res in zip(targets, run.results, strict=True):
        X_fk = arm.fk(res.q)
        assert np.linalg.norm(X_fk[:3, 3] - X[:3, 3]) <= 1e-5
        assert arm.within_limits(res.q)
        # the reported clearance is the exact one, and the arm is inside the bore
        assert res.clearance == pytest.approx(straight_pipe.clearance(arm, res.q)[1])
        assert res.clearance >= MARGIN - 1e-9
    assert run.min_clearance >= MARGIN - 1e-9
    assert run.max_joint_step <= np.radians(3.0)


def test_constrained_links_stay_in_the_bore_even_when_obstructed(arm, straight_pipe):
    """A tip target outside the free bore cannot be met; the answer stays inside."""
    X = rolled([1.5, 0.125, 0.0], 0.0)  # tool centre 12.5 cm off axis: links cut the wall
    start = solve(arm, rolled([1.9, 0.0, 0.0], 0.0), pipe=straight_pipe, clearance_margin=MARGIN)
    assert start.success
    q0 = start.q
    res = solve(arm, X, q0=q0, pipe=straight_pipe, clearance_margin=MARGIN)
    assert not res.success
    assert res.status in (Status.OBSTRUCTED, Status.MAX_ITERATIONS)
    assert straight_pipe.clearance(arm, res.q)[1] >= MARGIN - 1e-9


def test_bore_too_narrow_is_value_error(arm):
    narrow = Pipe([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]], 0.02)
    with pytest.raises(ValueError, match="narrow|radius"):
        solve(arm, rolled([1.9, 0.0, 0.0], 0.0), pipe=narrow)


def test_obstacle_half_space_reshapes_the_arm(arm):
    """A wall cutting through the free solution's bulge: the solve keeps every link clear."""
    X = arm.fk(np.tile([0.3, -0.25], arm.n_modules))
    for mode in ("position", "pose"):
        free = solve(arm, X, mode=mode)
        assert free.success
        P = arm.joint_points(free.q)
        chord = P[-1] / np.linalg.norm(P[-1])
        side = P - np.outer(P @ chord, chord)  # offsets from the base-tip line
        k = int(np.argmax(np.linalg.norm(side, axis=1)))
        d = side[k] / np.linalg.norm(side[k])
        h = 0.6 * float(side[k] @ d)
        assert h > 0.05  # the bulge is real, base and tip are far from the wall
        wall = Obstacles(points=[h * d], normals=[-d])
        assert np.min(wall.signed_distances(P, arm.link_radii)) < 0.0  # free arm collides
        res = solve(arm, X, mode=mode, obstacles=wall, clearance_margin=MARGIN)
        assert res.success, (mode, res.status, res.clearance)
        assert res.clearance >= MARGIN - 1e-9
        Pc = arm.joint_points(res.q)
        assert res.clearance == pytest.approx(
            float(np.min(wall.signed_distances(Pc, arm.link_radii)))
        )


def test_obstacle_rows_bind_only_their_link(arm):
    """A witness plane measured for one link binds that link only; bound to every link
    it would forbid the tool's own target, which lies beyond it."""
    X = arm.fk(np.tile([0.3, -0.25], arm.n_modules))
    free = solve(arm, X, mode="pose")
    P = arm.joint_points(free.q)
    k = 5  # a middle link, pushed 3 cm along -z from where the free solution has it
    mid = 0.5 * (P[k] + P[k + 1])
    point = mid + np.array([0.0, 0.0, 0.03 + arm.link_radii[k]])
    normal = [0.0, 0.0, -1.0]
    every = solve(arm, X, obstacles=Obstacles([point], [normal]), clearance_margin=MARGIN)
    one = Obstacles([point], [normal], links=[k])
    res = solve(arm, X, obstacles=one, clearance_margin=MARGIN)
    assert res.success, (res.status, res.clearance)
    d = one.signed_distances(arm.joint_points(res.q), arm.link_radii)
    assert d[k] >= MARGIN - 1e-9 and np.all(np.isinf(np.delete(d, k)))
    X_tip = X[:3, 3]
    assert X_tip[2] > point[2]  # the target is on the obstacle's side of the plane
    assert not every.success
    with pytest.raises(ValueError, match="links"):
        solve(arm, X, obstacles=Obstacles([point], [normal], links=[arm.n_modules]))


def test_track_bad_input(arm, straight_pipe):
    with pytest.raises(ValueError, match="X_BT_targets"):
        track(arm, np.zeros((3, 4)))
    with pytest.raises(ValueError, match="X_BT_targets"):
        track(arm, [])
    with pytest.raises(ValueError, match="q0"):
        track(arm, [np.eye(4)], q0=np.zeros(2))
