"""Alg. 3 in a pipe from a cold start (§5.3): every attempt is run, and of the attempts
that converge clear of the wall the one of least |q|^2 is kept (the slack of a pipe
can be taken up by winding or by bending, and which is gentler cannot be told before
trying). Only then is the kept answer levelled by the Eq. 6 descent.

The kernel is called once with the full attempt list and the levelling switched off,
and once per attempt alone; the full call must return exactly the answer of the
single attempt of least |q|^2 among those that converge clear. Each attempt starts
from the same shape whatever ran before it, and the iteration budget here is large
enough that no attempt is cut short, so the attempts alone are the same computations.
The targets are certified gauntlet waypoints, on which several attempts converge clear
with different shapes.
"""

import numpy as np
import pytest
from test_oracles import chain, sampled_pipe_clearance, task_errors

from drake_snake import SnakeArm, Solver
from drake_snake.solvers import scfabrik as sc

#: an iteration budget no attempt of these solves comes near (so none is cut short)
BUDGET = 1_000_000
#: waypoints per pipe and pipes tried (the first pipes of the certified set)
WAYPOINTS = (2, 6, 10)
PIPES = 12


def _kernel_call(solver, X, attempts, ip):
    """SCFABRIK's kernel on X from the straight arm, with the solver's own arrays."""
    arm, a, lo, hi, cons = solver.arm, solver._a, solver._lo, solver._hi, solver._cons
    seeds = solver._centerline_seeds(X[:3, 3], cons)
    q_out = np.empty(arm.nq)
    _, e_p, e_o, clearance, status = sc.scfabrik(
        np.zeros(arm.nq), a, lo, hi, X, cons, np.asarray(attempts, np.int64), seeds,
        solver._fp, ip, q_out,
    )  # fmt: skip
    return q_out, sc.STATUS_OF_CODE[status], e_p, e_o, clearance


@pytest.fixture(scope="module")
def cases(certified):
    """(solver, X_BT, full answer, [(attempt, q, status), ...]) per certified waypoint."""
    arm = SnakeArm.paper()
    margin = certified["margin"]
    out = []
    for i, gp in enumerate(certified["pipes"][:PIPES]):
        pipe = gp.pipe()
        solver = Solver(arm, mode="pose", pipe=pipe, clearance_margin=margin)
        ip = solver._ip_env.copy()
        ip[sc.I_LEVEL_COLD] = 0
        ip[sc.I_BUDGET] = BUDGET
        # the cold list: the kernel skips the warm list's leading LOCAL itself
        cold = [t for t in solver._attempts if t != sc.Attempt.LOCAL]
        X_all = gp.targets(pipe)
        for w in WAYPOINTS:
            if not certified["pose"]["feasible"][i][w]:
                continue
            X = X_all[w]
            full = _kernel_call(solver, X, cold, ip)
            alone = [(t, *_kernel_call(solver, X, [t], ip)[:2]) for t in cold]
            out.append((gp.name, solver, X, full, alone))
    return out


def test_a_cold_start_in_a_pipe_keeps_the_clear_attempt_of_least_q_squared(cases, certified):
    margin = certified["margin"]
    chosen_later = 0  # targets where the kept attempt is not the first converged one
    compared = 0
    for name, solver, X, full, alone in cases:
        q_full, status_full = full[:2]
        good = [(float(q @ q), t, q) for t, q, s in alone if s.name == "CONVERGED"]
        if not good:
            assert status_full.name != "CONVERGED", name
            continue
        compared += 1
        assert status_full.name == "CONVERGED", name
        least = min(good, key=lambda g: g[0])
        np.testing.assert_array_equal(q_full, least[2], err_msg=name)
        if least[1] != good[0][1] and good[0][0] > least[0] * (1.0 + 1e-9):
            chosen_later += 1
        # the kept answer, measured independently: on the target and clear of the wall
        e_p, e_o = task_errors(solver.arm, q_full, X, "pose")
        assert e_p <= solver.tol_position and e_o <= solver.tol_orientation, name
        P, _ = chain(solver.arm, q_full)
        pipe = solver.pipe
        per_link, _ = sampled_pipe_clearance(P, solver.arm.link_radii, pipe.vertices, pipe.radius)
        assert per_link.min() >= margin - 1e-6, name
    assert compared >= 20
    # on these targets the first attempt that converges clear is mostly not the
    # straightest (measured: on 35 of the 36), so keeping the first would show
    assert chosen_later >= 20


def test_the_levelled_answer_is_no_less_level_than_the_kept_attempt(cases):
    """The public solve (its own iteration budget, the Eq. 6 levelling on) against the
    same kernel call with the levelling off: the levelled answer is converged and has
    no more joint-angle variance (Eq. 6) than the attempt it started from, and on some
    targets clearly less."""
    lowered = 0
    for name, solver, X, _, _ in cases:
        ip = solver._ip_env.copy()
        ip[sc.I_LEVEL_COLD] = 0
        cold = [t for t in solver._attempts if t != sc.Attempt.LOCAL]
        q_kept, status_kept = _kernel_call(solver, X, cold, ip)[:2]
        res = solver.solve(X)
        assert res.status is status_kept, name
        if status_kept.name != "CONVERGED":
            continue
        e_p, e_o = task_errors(solver.arm, res.q, X, "pose")
        assert e_p <= solver.tol_position and e_o <= solver.tol_orientation, name
        assert np.var(res.q) <= np.var(q_kept) + 1e-12, name
        lowered += bool(np.var(res.q) < 0.95 * np.var(q_kept))
    assert lowered >= 5
