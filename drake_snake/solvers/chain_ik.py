"""Alg. 1-3 on a general serial chain (§2.2, §3.1, §4.1-4.2): SCFABRIK on any snake.

The chain is :class:`drake_snake.chain.SerialChain`: revolute joints with their own
axes and fixed transforms between them. The FABRIK passes work on the body polyline
(the joint origins and the tool): the forward pass drags the points from the target
back to the base (with the Alg. 2 pointing placement of the last segment and the §4.2
projection into the free space), the backward pass rebuilds an exact configuration
from the base with each joint as a local hinge: the angle about its own axis that
brings the next point that it moves (looking ahead past coincident axes) nearest the
forward-reached one, clamped into its limits, the rest of the chain carried with it
(§4.1). The local refinement, the straightening and the status are SCFABRIK's, on
the chain's own forward kinematics (:func:`drake_snake.chain.chain_fk_into`).

The kinematics reach the kernels as the tuple ``kin = (X_PJ, axes, X_JT)`` with the
tool's x axis along its pointing axis (``SerialChain.kernel_tool_pose``, as a (1, 4, 4)
array).
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit, jit_leaf
from drake_snake.chain import _advance, _axis_in, _rotate_about, chain_fk_into
from drake_snake.solvers.constraints import (
    VIOLATION_TOL,
    check_depth,
    check_point,
    exact_clearance,
    has_environment,
    held_off,
    project_joint_point,
    violation,
)
from drake_snake.solvers.kinematics import rotation_between, task_errors
from drake_snake.solvers.refine import (
    MAX_ENV_ROWS,
    NEAR_WALL,
    ORIENTATION_LENGTH,
    _error,
    _limited_step,
    _solve_spd,
)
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
#: a refinement whose merit has not halved over this many steps has stalled (a local
#: minimum short of the target): its attempt ends, leaving the budget to a restart
STALL_STEPS = 12
#: a lever arm shorter than this (m) cannot place a point: the hinge looks further on
LEVER_EPS = 1e-9
#: the default iteration budget of a SerialChain solve, by mode: restarts are what a
#: chain with few redundant joints needs on the hardest targets (on a 7-joint chain
#: with unequal links and twisted axes, pose: 95.5 % of FK-random targets within 400,
#: 99 % within 3000), and a solve that converges early uses none of the rest
DEFAULT_MAX_ITERATIONS = {"position": 400, "pointing": 800, "pose": 3000}


@jit
def fk_points(q, kin, P, W, R):
    """The chain's joint origins and tool origin P, joint axes W and tool rotation R."""
    chain_fk_into(q, kin[0], kin[1], kin[2], P, W, R)


@jit
def _task_jacobian(P, W, R, J, orient):
    """Geometric Jacobian of the tool (linear rows, then angular) into J (6, n), the roll
    about the tool x axis removed in pointing mode, the angular rows scaled by
    ORIENTATION_LENGTH like the error."""
    n = W.shape[0]
    tip = P[n]
    for j in range(n):
        w0, w1, w2 = W[j, 0], W[j, 1], W[j, 2]
        r0, r1, r2 = tip[0] - P[j, 0], tip[1] - P[j, 1], tip[2] - P[j, 2]
        J[0, j] = w1 * r2 - w2 * r1
        J[1, j] = w2 * r0 - w0 * r2
        J[2, j] = w0 * r1 - w1 * r0
        J[3, j] = w0
        J[4, j] = w1
        J[5, j] = w2
    if orient == 1:
        x0, x1, x2 = R[0, 0], R[1, 0], R[2, 0]
        for j in range(n):
            d = x0 * J[3, j] + x1 * J[4, j] + x2 * J[5, j]
            J[3, j] -= d * x0
            J[4, j] -= d * x1
            J[5, j] -= d * x2
    for i in range(3, 6):
        for j in range(n):
            J[i, j] *= ORIENTATION_LENGTH


@jit_leaf
def _normal_row(P, W, mp, push, moving, Ja, row):
    """Ja[row] = push . dmp/dq for the check point mp, moved by the joints before
    ``moving`` (joint j turns about W[j] through P[j])."""
    for j in range(W.shape[0]):
        v = 0.0
        if j < moving:
            r0, r1, r2 = mp[0] - P[j, 0], mp[1] - P[j, 1], mp[2] - P[j, 2]
            v0 = W[j, 1] * r2 - W[j, 2] * r1
            v1 = W[j, 2] * r0 - W[j, 0] * r2
            v2 = W[j, 0] * r1 - W[j, 1] * r0
            v = push[0] * v0 + push[1] * v1 + push[2] * v2
        Ja[row, j] = v


@jit
def _env_rows(P, W, cons, Jx, ex, max_rows, q, qn, predicted):
    """Rows for the check points: violated ones asked back into the free space by their
    depth (``predicted`` False), or free ones near the wall that the linearised step
    q -> qn would take in, held on it (``predicted`` True; the wall as an active
    inequality). Returns the number of rows written."""
    hs_link = cons.hs_link
    n = P.shape[0] - 1
    nq = W.shape[0]
    rows = 0
    push = np.empty(3)
    m = np.empty(3)
    for k in range(1, 2 * n + 1):
        lim, off, moving = check_point(P, k, cons, m)
        for which in range(1 + hs_link.shape[0]):
            depth = check_depth(m, k, which, lim, off, cons, push)
            if predicted:
                if depth > 0.0 or depth < -NEAR_WALL:
                    continue
            elif not depth > 0.0:
                continue
            if rows >= max_rows:
                return rows
            _normal_row(P, W, m, push, moving, Jx, rows)
            if predicted:
                pred = depth
                for j in range(nq):
                    pred -= Jx[rows, j] * (qn[j] - q[j])
                if not pred > 0.0:
                    continue
            ex[rows] = depth
            rows += 1
    return rows


@jit
def refine(q, kin, lo, hi, target, R_t, orient, max_iter, tol_p, tol_o, cons, stall):
    """Damped minimum-norm Gauss-Newton on q (in place) within the joint limits, the
    environment as rows (violated check points pushed out, free ones held on the wall
    when a step would take them in). Returns (iterations, position error, orientation
    error). With ``stall``, a refinement whose merit has not halved in STALL_STEPS steps
    ends there."""
    nq = q.shape[0]
    n = nq
    P = np.empty((n + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    Pq = np.empty((n + 1, 3))
    Wq = np.empty((nq, 3))
    L2 = ORIENTATION_LENGTH * ORIENTATION_LENGTH
    fk_points(q, kin, P, W, R)
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    viol = violation(P, cons)
    env = has_environment(cons)
    m_task = 3 if orient == 0 else 6
    Ja = np.empty((max(6, m_task + 2 * MAX_ENV_ROWS), nq))
    ea = np.empty(Ja.shape[0])
    lam2 = 1e-4
    qn = q.copy()
    free = np.ones(nq, dtype=np.bool_)
    it = 0
    merit_then = e_p * e_p + L2 * e_o * e_o + viol * viol
    while it < max_iter and (e_p > tol_p or e_o > tol_o or viol > VIOLATION_TOL):
        if stall and it > 0 and it % STALL_STEPS == 0:
            merit = e_p * e_p + L2 * e_o * e_o + viol * viol
            if merit > 0.5 * merit_then:
                break
            merit_then = merit
        it += 1
        _task_jacobian(P, W, R, Ja, orient)
        _error(P, R, target, R_t, orient, ea)
        n_env = 0
        if viol > 0.0:
            n_env = _env_rows(P, W, cons, Ja[m_task:], ea[m_task:], MAX_ENV_ROWS, q, q, False)
        m = m_task + n_env
        if env:
            Pq[:, :] = P
            Wq[:, :] = W
        for j in range(nq):
            free[j] = True
        watched = not env
        accepted = False
        for _attempt in range(8):
            _limited_step(Ja, ea, m, q, lo, hi, lam2, free, qn)
            fk_points(qn, kin, P, W, R)
            vn = violation(P, cons)
            if not watched and vn > viol + VIOLATION_TOL:
                watched = True
                extra = _env_rows(Pq, Wq, cons, Ja[m:], ea[m:], Ja.shape[0] - m, q, qn, True)
                if extra > 0:
                    m += extra
                    _limited_step(Ja, ea, m, q, lo, hi, lam2, free, qn)
                    fk_points(qn, kin, P, W, R)
                    vn = violation(P, cons)
            np_, no_ = task_errors(P, R, target, R_t, orient)
            if np_ * np_ + L2 * no_ * no_ + vn * vn < e_p * e_p + L2 * e_o * e_o + viol * viol:
                q[:] = qn
                e_p, e_o, viol = np_, no_, vn
                lam2 = max(1e-12, lam2 * 0.1)
                accepted = True
                break
            lam2 *= 10.0
        if not accepted:
            fk_points(q, kin, P, W, R)
            break
    return it, e_p, e_o


@jit
def _nullspace_step(q, qref, kin, lo, hi, target, R_t, orient, gain, qn):
    """qn = q - gain (I - J+ J)(q - qref) + J+ e within the limits: the shape moved
    towards qref without (to first order) moving the tool, the task error closed."""
    nq = q.shape[0]
    P = np.empty((nq + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    J = np.empty((6, nq))
    e = np.empty(6)
    fk_points(q, kin, P, W, R)
    _task_jacobian(P, W, R, J, orient)
    _error(P, R, target, R_t, orient, e)
    m = 3 if orient == 0 else 6
    A = np.zeros((m, m))
    rhs = np.zeros(m)
    for j in range(nq):
        d = q[j] - qref[j]
        for r in range(m):
            v = J[r, j]
            rhs[r] += v * d
            for c in range(r + 1):
                A[r, c] += v * J[c, j]
    for r in range(m):
        A[r, r] += 1e-10
        rhs[r] = gain * rhs[r] + e[r]
    y = _solve_spd(A, rhs)
    for j in range(nq):
        s = 0.0
        for r in range(m):
            s += J[r, j] * y[r]
        qn[j] = min(hi[j], max(lo[j], q[j] - gain * (q[j] - qref[j]) + s))


@jit
def straighten(q, qref, kin, lo, hi, target, R_t, orient, tol_p, tol_o, cons):
    """Shape control after convergence (as SCFABRIK's): null-space steps towards qref,
    each re-converged by :func:`refine` and kept only while the task holds, the chain
    stays clear and |q - qref|^2 drops. Returns the iterations used."""
    nq = q.shape[0]
    qn = q.copy()
    P = np.empty((nq + 1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    fk_points(q, kin, P, W, R)
    viol0 = violation(P, cons)
    norm0 = 0.0
    for j in range(nq):
        norm0 += (q[j] - qref[j]) ** 2
    used = 0
    env = has_environment(cons)
    for _ in range(SHAPE_STEPS):
        gain = SHAPE_GAIN if env else FREE_SHAPE_GAIN
        _nullspace_step(q, qref, kin, lo, hi, target, R_t, orient, gain, qn)
        if not env:
            # free space: a step that does not cut |q - qref|^2 enough even to first
            # order is not worth its refinement
            pred = 0.0
            for j in range(nq):
                pred += (qn[j] - qref[j]) ** 2
            if pred >= norm0 * (1.0 - SHAPE_MIN_DROP):
                used += 1
                break
        it, e_p, e_o = refine(qn, kin, lo, hi, target, R_t, orient, 4, tol_p, tol_o, cons, False)
        used += it + 1
        norm1 = 0.0
        for j in range(nq):
            norm1 += (qn[j] - qref[j]) ** 2
        fk_points(qn, kin, P, W, R)
        if (
            e_p > tol_p
            or e_o > tol_o
            or norm1 >= norm0 * (1.0 - SHAPE_MIN_DROP)
            or violation(P, cons) > viol0 + 1e-12
        ):
            break
        q[:] = qn
        norm0 = norm1
    return used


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
            used += straighten(q, qref, kin, lo, hi, target, R_t, orient, tol_p, tol_o, cons)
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
