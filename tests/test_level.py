"""Shape where it matters (Eq. 6, §5.3): the null-space descent of the joint-angle
variance (``refine.level``) keeps the task, the margin and the limits, stays within
its box of the start, and lowers the variance of cold starts in gauntlet pipes."""

import math

import numpy as np
import pytest
from test_oracles import task_errors

from drake_snake import SnakeArm, Solver
from drake_snake.gauntlet import dense_clearance
from drake_snake.solvers import scfabrik as sc
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.kinematics import ORIENT, as_c
from drake_snake.solvers.refine import level

TOL_P, TOL_O = 1e-5, math.radians(0.01)
MARGIN = 0.005
#: certified pipes whose cold start the descent is checked on (families in turn)
PIPES = range(0, 10)


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


def _cold(arm, pipe, X, mode, monkeypatch=None, steps=None):
    if monkeypatch is not None:
        monkeypatch.setattr(sc, "LEVEL_STEPS_COLD", steps)
    return Solver(arm, mode=mode, pipe=pipe, clearance_margin=MARGIN).solve(X)


def _first_certified_waypoints(certified, mode):
    """(pipe, X_BT) of the first certified waypoint of each pipe in PIPES that has one."""
    for i in PIPES:
        feas = certified[mode]["feasible"][i]
        if certified["done"][i] and feas.any():
            gp = certified["pipes"][i]
            pipe = gp.pipe()
            yield pipe, gp.targets(pipe)[feas][0]


def _check(arm, pipe, X, mode, q):
    e_p, e_o = task_errors(arm, q, X, mode)
    assert e_p <= TOL_P * (1 + 1e-6) and e_o <= TOL_O * (1 + 1e-6)
    assert dense_clearance(arm, pipe, q) >= MARGIN - 1e-6
    assert np.all(q >= arm.q_lower) and np.all(q <= arm.q_upper)


@pytest.mark.parametrize("mode", ["pose", "pointing"])
def test_cold_starts_in_pipes_are_levelled(arm, certified, mode, monkeypatch):
    """The levelled cold start meets the task and the margin by independent measures,
    is never of more variance than the unlevelled one, and is of clearly less on some
    pipes."""
    drops = []
    for pipe, X in _first_certified_waypoints(certified, mode):
        with monkeypatch.context() as m:
            plain = _cold(arm, pipe, X, mode, m, 0)
        lev = _cold(arm, pipe, X, mode)
        assert lev.success
        _check(arm, pipe, X, mode, lev.q)
        if plain.success:
            assert np.var(lev.q) <= np.var(plain.q) * (1 + 1e-9)
            drops.append(np.var(lev.q) / np.var(plain.q))
    assert drops and min(drops) < 0.9


def test_level_keeps_its_box_the_task_and_the_margin(arm, certified):
    """From a converged clear q, the descent boxed to 1 deg about it moves no joint
    farther, keeps the task and the margin, and does not raise the variance."""
    mode = "pointing"
    box = math.radians(1.0)
    moved = 0
    for pipe, X in _first_certified_waypoints(certified, mode):
        with pytest.MonkeyPatch.context() as m:
            r = _cold(arm, pipe, X, mode, m, 0)
        if not r.success:
            continue
        q = r.q.copy()
        cons = pack_constraints(arm, pipe, None, MARGIN)
        _, c = level(
            q, r.q, box, r.clearance, as_c(arm.link_lengths), as_c(arm.q_lower), as_c(arm.q_upper),
            X[:3, 3].copy(), X[:3, :3].copy(), ORIENT[mode], 20, sc.LEVEL_GAIN, sc.LEVEL_MIN_DROP,
            TOL_P, TOL_O, cons, MARGIN, sc.LEVEL_HOLD_OFF,
        )  # fmt: skip
        assert np.max(np.abs(q - r.q)) <= box + 1e-12
        assert np.var(q) <= np.var(r.q) * (1 + 1e-9)
        _check(arm, pipe, X, mode, q)
        assert c >= MARGIN - 1e-9
        moved += bool(np.any(q != r.q))
    assert moved > 0
