"""Our addition to §3: damped Gauss-Newton refinement and null-space straightening.

The paper's geometric passes converge linearly and can stall on joint limits;
once they have set the arm's shape, a few minimum-norm steps
``dq = J^T (J J^T + lambda^2 I)^-1 e`` close the last residual while changing that
shape as little as possible. Joints at a limit leave the active set, so q never
leaves the limits. Environment constraints are re-imposed by the caller.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit, jit_leaf
from drake_snake.solvers.constraints import (
    VIOLATION_TOL,
    check_depth,
    check_point,
    exact_clearance,
    has_environment,
    held_off,
    violation,
)
from drake_snake.solvers.kinematics import (
    chain_from_q,
    fk_points,
    joint_axes,
    joints_per_point,
    point_count,
    rotation_log,
    task_errors,
)

#: metres per radian when orientation and position errors share one step
ORIENTATION_LENGTH = 0.2


@jit
def _task_jacobian(P, W, R, J, orient, per):
    """Geometric Jacobian of the tool (rows: linear xyz, angular xyz) into J (6, nq)
    from the joint points P and axes W (joint j turns about W[j] through P[j // per]),
    the roll about the tool axis removed in pointing mode (it is free there) and the
    angular rows scaled by ORIENTATION_LENGTH like the error."""
    nq = W.shape[0]
    tip = P[P.shape[0] - 1]
    for j in range(nq):
        o = j // per
        w0, w1, w2 = W[j, 0], W[j, 1], W[j, 2]
        r0, r1, r2 = tip[0] - P[o, 0], tip[1] - P[o, 1], tip[2] - P[o, 2]
        J[0, j] = w1 * r2 - w2 * r1
        J[1, j] = w2 * r0 - w0 * r2
        J[2, j] = w0 * r1 - w1 * r0
        J[3, j] = w0
        J[4, j] = w1
        J[5, j] = w2
    if orient == 1:
        x0, x1, x2 = R[0, 0], R[1, 0], R[2, 0]
        for j in range(nq):
            d = x0 * J[3, j] + x1 * J[4, j] + x2 * J[5, j]
            J[3, j] -= d * x0
            J[4, j] -= d * x1
            J[5, j] -= d * x2
    for i in range(3, 6):
        for j in range(nq):
            J[i, j] *= ORIENTATION_LENGTH


@jit_leaf
def _normal_row(P, W, mp, push, moving, per, Ja, row):
    """Ja[row] = push . dmp/dq: how fast each joint moves the check point mp along the
    unit push (0 for the joints of the points from ``moving`` on, which do not carry
    it), from the joint points P and axes W (joint j at P[j // per])."""
    for j in range(W.shape[0]):
        v = 0.0
        if j // per < moving:
            o = j // per
            r0, r1, r2 = mp[0] - P[o, 0], mp[1] - P[o, 1], mp[2] - P[o, 2]
            v0 = W[j, 1] * r2 - W[j, 2] * r1
            v1 = W[j, 2] * r0 - W[j, 0] * r2
            v2 = W[j, 0] * r1 - W[j, 1] * r0
            v = push[0] * v0 + push[1] * v1 + push[2] * v2
        Ja[row, j] = v


#: free check points within this distance (m) of the wall are watched by a step
NEAR_WALL = 0.05


@jit
def _env_rows(P, W, per, cons, Jx, ex, max_rows, q, qn, predicted):
    """Rows for the check points of the chain P (axes W), written into Jx, ex from row
    0; returns their number. ``predicted`` False: each violated point (too deep in the
    wall or an obstacle by depth d along the inward unit n) asked back into the free
    space, the row n . dp/dq with target d. ``predicted`` True: each free point near the
    wall that the linearised step q -> qn would take in, n . dp/dq dq = depth (<= 0), so
    that the step slides it along the wall instead of into it (the wall as an active
    inequality, as the joint limits are)."""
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
                    continue  # violated (a row already), far from the wall, or not bound
            elif not depth > 0.0:
                continue
            if rows >= max_rows:
                return rows
            _normal_row(P, W, m, push, moving, per, Jx, rows)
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
def _error(P, R, target, R_t, orient, e):
    """Task error e (6,): position, then orientation as a world rotation vector scaled
    by ORIENTATION_LENGTH (pointing: the minimal rotation of the x axis)."""
    n = P.shape[0] - 1
    for i in range(3):
        e[i] = target[i] - P[n, i]
        e[3 + i] = 0.0
    if orient == 1:
        x0, x1, x2 = R[0, 0], R[1, 0], R[2, 0]
        w0 = x1 * R_t[2, 0] - x2 * R_t[1, 0]
        w1 = x2 * R_t[0, 0] - x0 * R_t[2, 0]
        w2 = x0 * R_t[1, 0] - x1 * R_t[0, 0]
        s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        c = x0 * R_t[0, 0] + x1 * R_t[1, 0] + x2 * R_t[2, 0]
        ang = math.atan2(s, c)
        if s > 1e-15:
            f = ORIENTATION_LENGTH * ang / s
            e[3], e[4], e[5] = f * w0, f * w1, f * w2
    elif orient == 2:
        # log of R_t R^T (world frame)
        M = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                M[i, j] = R_t[i, 0] * R[j, 0] + R_t[i, 1] * R[j, 1] + R_t[i, 2] * R[j, 2]
        rotation_log(M, ORIENTATION_LENGTH, e, 3)


@jit
def _solve_spd(A, b):
    """Solve A y = b for a small symmetric positive definite A (Cholesky, in place)."""
    m = A.shape[0]
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = math.sqrt(max(s, 1e-300))
        A[j, j] = d
        for i in range(j + 1, m):
            t = A[i, j]
            for k in range(j):
                t -= A[i, k] * A[j, k]
            A[i, j] = t / d
    for i in range(m):
        t = b[i]
        for k in range(i):
            t -= A[i, k] * b[k]
        b[i] = t / A[i, i]
    for i in range(m - 1, -1, -1):
        t = b[i]
        for k in range(i + 1, m):
            t -= A[k, i] * b[k]
        b[i] = t / A[i, i]
    return b


#: at most this many environment rows join the task rows of one step
MAX_ENV_ROWS = 24


@jit
def _limited_step(Ja, ea, m, q, lo, hi, lam2, free, qn):
    """qn = q + Ja^T (Ja Ja^T + lam2 I)^-1 ea over the first m rows, within the joint
    limits: joints pushed past a limit are frozen there (``free`` False) and the step
    redone."""
    nq = q.shape[0]
    for _pass in range(4):
        A = np.zeros((m, m))
        for r in range(m):
            for c in range(r + 1):
                s = 0.0
                for j in range(nq):
                    if free[j]:
                        s += Ja[r, j] * Ja[c, j]
                A[r, c] = s
                A[c, r] = s
            A[r, r] += lam2
        y = _solve_spd(A, ea[:m].copy())
        hit = False
        for j in range(nq):
            if free[j]:
                s = 0.0
                for r in range(m):
                    s += Ja[r, j] * y[r]
                qn[j] = q[j] + s
                if qn[j] < lo[j] or qn[j] > hi[j]:
                    free[j] = False
                    hit = True
                    qn[j] = min(hi[j], max(lo[j], qn[j]))
            else:
                qn[j] = min(hi[j], max(lo[j], q[j]))
        if not hit:
            break
    for j in range(nq):
        qn[j] = min(hi[j], max(lo[j], qn[j]))


#: a refinement (with ``stall``) whose merit has not halved over this many steps has
#: stalled (a local minimum short of the target): it ends, leaving the budget to a
#: restart
STALL_STEPS = 12


@jit
def refine(q, kin, lo, hi, target, R_t, orient, max_iter, tol_p, tol_o, cons, stall=False):
    """Damped minimum-norm Gauss-Newton on q (in place) within the joint limits, on
    the arm model ``kin`` (kinematics.py); points that leave the free space add rows
    that push them back (the merit counts their depth), and a step that would take
    free points into the wall is redone with rows that hold them on it
    (:func:`_env_rows`). With ``stall``, a refinement whose merit has not halved in
    STALL_STEPS steps ends there.
    Returns (iterations, position error, orientation error) of the final q."""
    nq = q.shape[0]
    n_pts = point_count(kin, nq)
    per = joints_per_point(kin)
    P = np.empty((n_pts, 3))
    R = np.empty((3, 3))
    W = np.empty((nq, 3))
    L2 = ORIENTATION_LENGTH * ORIENTATION_LENGTH
    fk_points(q, kin, P, W, R)
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    viol = violation(P, cons)
    env = has_environment(cons)
    # the chain before a step (for the predicted wall rows; free space has none)
    Pq = np.empty((n_pts, 3)) if env else P
    Wq = np.empty((nq, 3)) if env else W
    m_task = 3 if orient == 0 else 6
    # the rows of a step: the task's (the tool Jacobian and error are written here,
    # rows 0..5), then the environment's from row m_task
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
        joint_axes(q, kin, W)
        _task_jacobian(P, W, R, Ja, orient, per)
        _error(P, R, target, R_t, orient, ea)
        n_env = 0
        if viol > 0.0:
            n_env = _env_rows(P, W, per, cons, Ja[m_task:], ea[m_task:], MAX_ENV_ROWS, q, q, False)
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
                # the step runs free points into the wall: hold them on it and redo it
                watched = True
                extra = _env_rows(Pq, Wq, per, cons, Ja[m:], ea[m:], Ja.shape[0] - m, q, qn, True)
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
            break
        # P, R (and a SerialChain's W) hold the chain of the accepted step, now q
    return it, e_p, e_o


@jit
def _nullspace_step(q, qref, kin, lo, hi, target, R_t, orient, gain, qn):
    """qn = q - gain * (I - J+ J) (q - qref) + J+ e: move the shape towards qref without
    (to first order) moving the tool, and close the task error e left so far in the same
    linear solve, within the joint limits."""
    nq = q.shape[0]
    P = np.empty((point_count(kin, nq), 3))
    R = np.empty((3, 3))
    W = np.empty((nq, 3))
    J = np.empty((6, nq))
    e = np.empty(6)
    fk_points(q, kin, P, W, R)
    joint_axes(q, kin, W)
    _task_jacobian(P, W, R, J, orient, joints_per_point(kin))
    _error(P, R, target, R_t, orient, e)
    m = 3 if orient == 0 else 6
    A = np.zeros((m, m))
    rhs = np.zeros(m)
    # J J^T (its lower triangle, all _solve_spd reads) and J (q - qref), summed joint
    # by joint: each entry adds its terms in joint order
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
def straighten(q, qref, kin, lo, hi, target, R_t, orient, steps, gain, min_drop, tol_p, tol_o,
               cons):  # fmt: skip
    """Shape control after convergence: null-space steps towards the reference shape
    qref (the straight arm for a cold start, the previous solution when tracking), each
    re-converged by :func:`refine`; a step is kept only if the task stays within
    tolerance, the arm stays clear and |q - qref|^2 drops by at least the fraction
    min_drop. On either arm model ``kin``. Returns the iterations used."""
    qn = q.copy()
    used = 0
    P = np.empty((point_count(kin, q.shape[0]), 3))
    R = np.empty((3, 3))
    W = np.empty((q.shape[0], 3))
    env = has_environment(cons)
    if env:
        fk_points(q, kin, P, W, R)
    viol0 = violation(P, cons)  # (0 in free space, where P is not read)
    norm0 = 0.0
    for j in range(q.shape[0]):
        norm0 += (q[j] - qref[j]) ** 2
    for _ in range(steps):
        _nullspace_step(q, qref, kin, lo, hi, target, R_t, orient, gain, qn)
        if not env:
            # free space: a step that does not cut |q - qref|^2 by min_drop even to
            # first order is not worth its refinement
            pred = 0.0
            for j in range(q.shape[0]):
                pred += (qn[j] - qref[j]) ** 2
            if pred >= norm0 * (1.0 - min_drop):
                used += 1
                break
        it, e_p, e_o = refine(qn, kin, lo, hi, target, R_t, orient, 4, tol_p, tol_o, cons)
        used += it + 1
        norm1 = 0.0
        for j in range(q.shape[0]):
            norm1 += (qn[j] - qref[j]) ** 2
        if env:
            fk_points(qn, kin, P, W, R)  # (free space: nothing to violate)
        if (
            e_p > tol_p
            or e_o > tol_o
            or norm1 >= norm0 * (1.0 - min_drop)
            or violation(P, cons) > viol0 + 1e-12
        ):
            break
        q[:] = qn
        norm0 = norm1
    return used


@jit
def _spread(q):
    """sum (q_i - mean)^2: n times the joint-angle sample variance of Eq. 6."""
    nq = q.shape[0]
    mean = 0.0
    for j in range(nq):
        mean += q[j] / nq
    s = 0.0
    for j in range(nq):
        s += (q[j] - mean) ** 2
    return s


@jit
def level(q, q0, box, clearance, a, lo, hi, target, R_t, orient, steps, gain, min_drop, tol_p,
          tol_o, cons, margin, hold_off):  # fmt: skip
    """Shape control by Eq. 6 (§5.3): null-space descent of the joint-angle variance of
    a converged q (of exact clearance ``clearance``), each step towards the mean of its
    joints (recomputed per step) and re-converged by :func:`refine`, within the joint
    limits and, for box > 0, within box (rad) of q0 in every joint. A step is kept if
    the task stays within tolerance, the check points, held hold_off (m) inside the
    margin, stay clear (or no deeper than in q) and the variance drops by at least the
    fraction min_drop; otherwise it is retried at half the gain (the descent ends after
    three halvings or ``steps`` trials). The last kept q whose exact clearance is at
    least min(margin, clearance) is the answer. q is updated in place. Returns
    (iterations used, the exact clearance of q)."""
    nq = q.shape[0]
    n = a.shape[0]
    lo2 = lo.copy()
    hi2 = hi.copy()
    if box > 0.0:
        for j in range(nq):
            lo2[j] = max(lo[j], q0[j] - box)
            hi2[j] = min(hi[j], q0[j] + box)
            if q[j] < lo2[j] or q[j] > hi2[j]:
                return 0, clearance  # already farther from q0 than the box
    # the check points held hold_off nearer the centerline (and obstacles) than the
    # margin asks, so that the links between them keep the margin
    tight = held_off(cons, hold_off)
    P = np.empty((n + 1, 3))
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    viol_max = max(violation(P, tight), VIOLATION_TOL)
    var0 = _spread(q)
    kept = np.empty((steps + 1, nq))
    kept[0] = q
    n_kept = 1
    qn = q.copy()
    qref = np.empty(nq)
    used = 0
    g = gain
    halvings = 0
    for _ in range(steps):
        qk = kept[n_kept - 1]
        mean = 0.0
        for j in range(nq):
            mean += qk[j] / nq
        for j in range(nq):
            qref[j] = mean
        _nullspace_step(qk, qref, a, lo2, hi2, target, R_t, orient, g, qn)
        it, e_p, e_o = refine(qn, a, lo2, hi2, target, R_t, orient, 4, tol_p, tol_o, tight)
        used += it + 1
        var1 = _spread(qn)
        ok = e_p <= tol_p and e_o <= tol_o and var1 < var0 * (1.0 - min_drop)
        if ok:
            chain_from_q(qn, a, P, R)
            ok = violation(P, tight) <= viol_max
        if ok:
            kept[n_kept] = qn
            n_kept += 1
            var0 = var1
        else:
            halvings += 1
            if halvings > 3:
                break
            g *= 0.5
    floor = min(margin, clearance)
    for k in range(n_kept - 1, 0, -1):
        chain_from_q(kept[k], a, P, R)
        c1 = exact_clearance(P, cons)
        if c1 >= floor:
            q[:] = kept[k]
            return used, c1
    return used, clearance
