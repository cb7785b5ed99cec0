"""Alg. 1-3 on a general serial chain (§2.2, §3.1, §4.1-4.2): SCFABRIK on any snake.

The chain is :class:`drake_snake.chain.SerialChain`: revolute joints with their own
axes and fixed transforms between them. The FABRIK passes work on the body polyline
(the joint origins and the tool): the forward pass drags the points from the target
back to the base (with the Alg. 2 pointing placement of the last segment and the §4.2
projection into the free space), the backward pass rebuilds an exact configuration
from the base with each joint as a local hinge: the angle about its own axis that
brings the next point that it moves (looking ahead past coincident axes) nearest the
forward-reached one, clamped into its limits, the rest of the chain carried with it
(§4.1). The local refinement and the straightening are SCFABRIK's own kernels
(refine.py) on the chain's forward kinematics (:func:`drake_snake.chain.chain_fk_into`,
through :func:`drake_snake.solvers.kinematics.fk_points`), the status its decision.

The kinematics reach the kernels as the tuple ``kin = (X_PJ, axes, X_JT)`` with the
tool's x axis along its pointing axis (``SerialChain.kernel_tool_pose``, as a (1, 4, 4)
array).
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit
from drake_snake.chain import _advance, _axis_in, _rotate_about
from drake_snake.solvers.constraints import (
    exact_clearance,
    has_environment,
    held_off,
    project_joint_point,
    violation,
)
from drake_snake.solvers.kinematics import fk_points, rotation_between, task_errors
from drake_snake.solvers.refine import ORIENTATION_LENGTH, refine, straighten
from drake_snake.solvers.scfabrik import (
    CLEARANCE_SLACK,
    FREE_SHAPE_GAIN,
    HOLD_OFF,
    NO_STATUS,
    SHAPE_GAIN,
    SHAPE_MIN_DROP,
    SHAPE_STEPS,
    decide_status,
)

#: FABRIK sweeps per attempt (forward + hinge backward pass each), by orientation
#: measure (position, pointing, pose), with a pipe or obstacles ...
SWEEPS = (8, 8, 10)
#: ... and in free space, where the refinement settles the shape after fewer
SWEEPS_FREE = (2, 3, 6)
#: refinement steps per attempt
REFINE_ITERATIONS = 60
#: at most this many restarts from spread-out shapes after the straight start
#: (deterministic); the iteration budget usually ends them first
RESTARTS = 200
#: a lever arm shorter than this (m) cannot place a point: the hinge looks further on
LEVER_EPS = 1e-9
#: the default iteration budget of a SerialChain solve, by mode: restarts are what a
#: chain with few redundant joints needs on the hardest targets (on a 7-joint chain
#: with unequal links and twisted axes, pose: 95.5 % of FK-random targets within 400,
#: 99 % within 3000), and a solve that converges early uses none of the rest
DEFAULT_MAX_ITERATIONS = {"position": 400, "pointing": 800, "pose": 3000}


@jit
def _hinge_angle(u, v, w):
    """The angle about the unit u that turns v nearest w (all in one frame), and the
    lever |v_perp| |w_perp| (0: the angle does not move v towards w)."""
    uv = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    uw = u[0] * w[0] + u[1] * w[1] + u[2] * w[2]
    a0, a1, a2 = v[0] - uv * u[0], v[1] - uv * u[1], v[2] - uv * u[2]
    b0, b1, b2 = w[0] - uw * u[0], w[1] - uw * u[1], w[2] - uw * u[2]
    c = a0 * b0 + a1 * b1 + a2 * b2
    x0 = a1 * b2 - a2 * b1
    x1 = a2 * b0 - a0 * b2
    x2 = a0 * b1 - a1 * b0
    s = u[0] * x0 + u[1] * x1 + u[2] * x2
    lever = math.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2))
    return math.atan2(s, c), lever


@jit
def _roll_angle(u, A):
    """The angle about the unit u maximising tr(R(u, angle) A): the joint angle that
    best turns a rotation onto another (A = R_rest R_target^T M)."""
    uAu = 0.0
    for i in range(3):
        for j in range(3):
            uAu += u[i] * A[i, j] * u[j]
    alpha = A[0, 0] + A[1, 1] + A[2, 2] - uAu
    beta = u[0] * (A[1, 2] - A[2, 1]) + u[1] * (A[2, 0] - A[0, 2]) + u[2] * (A[0, 1] - A[1, 0])
    return math.atan2(beta, alpha)


@jit
def _forward_pass(P, R, target, R_t, orient, seg, X_JT, cons, Pf):
    """FABRIK's forward pass on the body polyline: the tool on the target, in pointing
    and pose modes the last segment placed by the target's frame (pose) or turned about
    the tip by the smallest rotation onto the pointing (Alg. 2), then each point pulled
    towards its old place at its segment's length, projected into the free space."""
    n = P.shape[0] - 1
    push = np.empty(3)
    for i in range(3):
        Pf[n, i] = target[i]
    j0 = n - 1
    if orient == 2:
        # p_last = p_T - R_t R_JT^T t_JT (the last joint frame is fixed by the pose)
        for i in range(3):
            s = 0.0
            for a in range(3):
                ra = 0.0
                for b in range(3):
                    ra += R_t[i, b] * X_JT[0, a, b]
                s += ra * X_JT[0, a, 3]
            Pf[n - 1, i] = target[i] - s
        j0 = n - 2
    elif orient == 1:
        Rm = np.empty((3, 3))
        rotation_between(R[:, 0].copy(), R_t[:, 0].copy(), Rm)
        for i in range(3):
            s = 0.0
            for b in range(3):
                s += Rm[i, b] * (P[n - 1, b] - P[n, b])
            Pf[n - 1, i] = target[i] + s
        j0 = n - 2
    for j in range(j0, -1, -1):
        d0 = P[j, 0] - Pf[j + 1, 0]
        d1 = P[j, 1] - Pf[j + 1, 1]
        d2 = P[j, 2] - Pf[j + 1, 2]
        nd = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        if nd < 1e-15:
            for i in range(3):
                Pf[j, i] = Pf[j + 1, i]
        else:
            f = seg[j] / nd
            Pf[j, 0] = Pf[j + 1, 0] + f * d0
            Pf[j, 1] = Pf[j + 1, 1] + f * d1
            Pf[j, 2] = Pf[j + 1, 2] + f * d2
        if j >= 1:
            project_joint_point(Pf[j], j, cons, push)


@jit
def _backward_pass(q, kin, lo, hi, Pf, R_t, orient):
    """The hinge backward pass: from the base, each joint's angle about its own axis
    that brings the next point it moves nearest its forward-reached place (looking past
    points it cannot move, with the later joints at their angles in q), clamped into
    its limits (§4.1: the rest of the chain turns with it); where no point is moved
    (an axis through every later point), the angle that best turns the tool onto the
    target's frame. q is updated in place."""
    X_PJ, axes, X_JT = kin
    n = q.shape[0]
    M = np.eye(3)
    p = np.zeros(3)
    w = np.empty(3)
    v = np.empty(3)
    t = np.empty(3)
    Ml = np.empty((3, 3))
    pl = np.empty(3)
    wl = np.empty(3)
    u = np.empty(3)
    for j in range(n):
        _advance(M, p, X_PJ, j)
        _axis_in(M, axes, j, w)
        for i in range(3):
            u[i] = axes[j, i]
        # look ahead in joint j's frame: the later points at the later joints' angles
        for a in range(3):
            for b in range(3):
                Ml[a, b] = 1.0 if a == b else 0.0
            pl[a] = 0.0
        theta = q[j]
        placed = False
        for k in range(j + 1, n + 1):
            if k == n:
                _advance(Ml, pl, X_JT, 0)
            else:
                _advance(Ml, pl, X_PJ, k)
            # the forward-reached point k in joint j's frame (before its rotation)
            for a in range(3):
                t[a] = 0.0
                for b in range(3):
                    t[a] += M[b, a] * (Pf[k, b] - p[b])
            for a in range(3):
                v[a] = pl[a]
            ang, lever = _hinge_angle(u, v, t)
            if lever > LEVER_EPS:
                theta = ang
                placed = True
                break
            if k < n:
                _axis_in(Ml, axes, k, wl)
                _rotate_about(Ml, wl, axes, k, math.cos(q[k]), math.sin(q[k]))
        if not placed and orient > 0:
            # A = Ml R_t^T M, with Ml the rest of the chain to the tool (in joint j's
            # rotated frame at angle 0)
            A = np.empty((3, 3))
            for a in range(3):
                for b in range(3):
                    s = 0.0
                    for c in range(3):
                        rc = 0.0
                        for d in range(3):
                            rc += R_t[d, c] * M[d, b]
                        s += Ml[a, c] * rc
                    A[a, b] = s
            theta = _roll_angle(u, A)
        theta = min(hi[j], max(lo[j], theta))
        q[j] = theta
        _rotate_about(M, w, axes, j, math.cos(theta), math.sin(theta))


@jit
def sweeps(q, kin, lo, hi, seg, target, R_t, orient, cons, n_sweeps):
    """FABRIK sweeps on the chain from q (in place): forward pass on the points, hinge
    backward pass to an exact configuration; the best sweep (by task error and
    violation) is kept. Returns the sweeps used."""
    nq = q.shape[0]
    P = np.empty((nq + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    Pf = np.empty((nq + 1, 3))
    L2 = ORIENTATION_LENGTH * ORIENTATION_LENGTH
    fk_points(q, kin, P, W, R)
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    best = e_p * e_p + L2 * e_o * e_o + violation(P, cons) ** 2
    qb = q.copy()
    for _ in range(n_sweeps):
        _forward_pass(P, R, target, R_t, orient, seg, kin[2], cons, Pf)
        _backward_pass(q, kin, lo, hi, Pf, R_t, orient)
        fk_points(q, kin, P, W, R)
        e_p, e_o = task_errors(P, R, target, R_t, orient)
        score = e_p * e_p + L2 * e_o * e_o + violation(P, cons) ** 2
        if score < best:
            best = score
            qb[:] = q
    q[:] = qb
    return n_sweeps


@jit
def clearance_of(q, kin, cons):
    """The exact clearance (m) of configuration q of the chain (+inf in free space)."""
    nq = q.shape[0]
    P = np.empty((nq + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    fk_points(q, kin, P, W, R)
    return exact_clearance(P, cons)


@jit
def measure(q, kin, target, R_t, orient):
    """Position and orientation errors of q by the chain's forward kinematics."""
    nq = q.shape[0]
    P = np.empty((nq + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    fk_points(q, kin, P, W, R)
    return task_errors(P, R, target, R_t, orient)


@jit
def _off_the_wall(q, kin, lo, hi, target, R_t, orient, cons, c, margin, budget, tol_p, tol_o):
    """A converged q whose links cut the margin between the check points: refined again
    with the check points held off by the shortfall, kept when it converges clearer.
    Returns (iterations, exact clearance)."""
    used = 0
    qt = q.copy()
    for _ in range(2):
        if c >= margin - CLEARANCE_SLACK or used >= budget:
            break
        tight = held_off(cons, margin - c + HOLD_OFF)
        qt[:] = q
        it, tp, to = refine(
            qt, kin, lo, hi, target, R_t, orient, min(budget - used, REFINE_ITERATIONS),
            tol_p, tol_o, tight, False,
        )  # fmt: skip
        used += it
        if tp > tol_p or to > tol_o:
            break
        ct = clearance_of(qt, kin, cons)
        if ct <= c:
            break
        q[:] = qt
        c = ct
    return used, c


@jit
def _restart(q, lo, hi, k):
    """Restart k: a spread-out deterministic shape within the limits, point k of the
    R_d quasi-random sequence in joint space (Kronecker with alpha_j = g^-(j+1), g the
    positive root of x^(d+1) = x + 1: the joints' coordinates independent, unlike a
    shifted copy of one sequence per joint), scaled to 30, 60 or 90 % of each joint's
    range about its middle in turn."""
    nq = q.shape[0]
    g = 2.0
    for _ in range(60):
        gd = g**nq
        g -= (gd * g - g - 1.0) / ((nq + 1) * gd - 1.0)
    scale = 0.3 * (1 + k % 3)
    a = 1.0
    for j in range(nq):
        a /= g
        f = (0.5 + (k + 1) * a) % 1.0
        mid = 0.5 * (lo[j] + hi[j])
        half = 0.5 * (hi[j] - lo[j])
        q[j] = mid + scale * half * (2.0 * f - 1.0)


@jit
def _bent_start(q0, lo, hi, q):
    """q0 with a small deterministic bend when it is (nearly) straight (FABRIK keeps
    collinear points collinear), within the limits."""
    nq = q0.shape[0]
    big = 0.0
    for j in range(nq):
        big = max(big, abs(q0[j]))
    for j in range(nq):
        q[j] = q0[j]
        if big < 1e-6:
            q[j] += 0.02 * math.sin(1.0 + 1.7 * j)
        q[j] = min(hi[j], max(lo[j], q[j]))


@jit
def solve_chain(q0, warm, kin, lo, hi, seg, X, cons, orient, budget, tol_p, tol_o, margin,
                reach, q_out):  # fmt: skip
    """SCFABRIK on the chain, in one call: attempts (the warm start refined alone, then
    FABRIK sweeps + refinement from the start, from the straight chain, then from
    spread-out restarts) until one converges clear; that one straightened towards the
    start (warm) or the straight chain (cold). The best clear attempt (else the best)
    is measured by FK and exact clearance. Writes q_out; returns (iterations, position
    error, orientation error, clearance, status code)."""
    nq = q0.shape[0]
    target = X[:3, 3].copy()
    R_t = X[:3, :3].copy()
    L2 = ORIENTATION_LENGTH * ORIENTATION_LENGTH
    env = has_environment(cons)
    q = np.empty(nq)
    qref = np.zeros(nq)
    if warm:
        qref[:] = q0
    best_q = q0.copy()
    for j in range(nq):
        best_q[j] = min(hi[j], max(lo[j], best_q[j]))
    e_p, e_o = measure(best_q, kin, target, R_t, orient)
    best_c = clearance_of(best_q, kin, cons) if env else math.inf
    best_clear = best_c >= margin - CLEARANCE_SLACK
    best_score = e_p * e_p + L2 * e_o * e_o
    used = 0
    n_att = 3 + RESTARTS
    done = False
    for att in range(n_att):
        if used >= budget or done:
            break
        if att == 0:
            if not warm:
                continue
            for j in range(nq):
                q[j] = min(hi[j], max(lo[j], q0[j]))
        elif att == 1:
            if not warm:
                continue
            _bent_start(q0, lo, hi, q)
        elif att == 2:
            _bent_start(np.zeros(nq), lo, hi, q)
        else:
            _restart(q, lo, hi, att - 3)
        if att > 0:
            n_sw = SWEEPS[orient] if env else SWEEPS_FREE[orient]
            used += sweeps(q, kin, lo, hi, seg, target, R_t, orient, cons, n_sw)
        n_ref = min(budget - used, REFINE_ITERATIONS)
        if n_ref <= 0:
            break
        it, tp, to = refine(q, kin, lo, hi, target, R_t, orient, n_ref, tol_p, tol_o, cons, True)
        used += it
        met = tp <= tol_p and to <= tol_o
        c = clearance_of(q, kin, cons) if env else math.inf
        if met and env and c < margin - CLEARANCE_SLACK and used < budget:
            extra, c = _off_the_wall(
                q, kin, lo, hi, target, R_t, orient, cons, c, margin, budget - used, tol_p, tol_o
            )
            used += extra
            tp, to = measure(q, kin, target, R_t, orient)
            met = tp <= tol_p and to <= tol_o
        clear = c >= margin - CLEARANCE_SLACK
        if met and clear:
            gain = SHAPE_GAIN if env else FREE_SHAPE_GAIN
            used += straighten(
                q, qref, kin, lo, hi, target, R_t, orient, SHAPE_STEPS, gain, SHAPE_MIN_DROP,
                tol_p, tol_o, cons,
            )  # fmt: skip
            done = True
        score = tp * tp + L2 * to * to
        if (clear and not best_clear) or (clear == best_clear and score < best_score) or done:
            best_q[:] = q
            best_score = score
            best_clear = clear
    q_out[:] = best_q
    e_p, e_o = measure(best_q, kin, target, R_t, orient)
    c = clearance_of(best_q, kin, cons) if env else math.inf
    unreachable = math.sqrt(target[0] ** 2 + target[1] ** 2 + target[2] ** 2) > reach
    status = decide_status(e_p, e_o, c, tol_p, tol_o, margin, NO_STATUS, unreachable)
    return used, e_p, e_o, c, status
