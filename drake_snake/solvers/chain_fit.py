"""A SerialChain's body polyline fitted to given points (§3.2, §5.3 generalised): the
joint angles within the limits whose joint origins and tool origin lie nearest a
polyline of the same segment lengths, in the least-squares sense.

What a chain of single-axis joints with links between the axes needs wherever the
paper places the Hooke arm's joint points exactly (Shape2angle, Alg. 1 line 7): on
the swept path of a follow-the-leader insertion and on the wound points of the §3.2
winding. The chain's hinge pass (:func:`drake_snake.solvers.chain_ik.sweeps`' backward
pass) places the points one joint at a time; this fit moves every joint at once
(Levenberg-Marquardt on the analytic Jacobian of the points, each step clamped into
the limits), so the error is spread along the body instead of piling up at its tip.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit
from drake_snake.chain import chain_fk_into
from drake_snake.solvers.refine import _solve_spd

#: Levenberg-Marquardt steps of one fit
FIT_ITERATIONS = 30
#: a fit whose cost drops by less than this fraction in a step has converged
FIT_MIN_DROP = 1e-6


@jit
def _fit_cost(P, Pf, w, q, q_ref, w_ref, f):
    """sum_k w[k] |P[k] + f e_x - Pf[k]|^2 + w_ref |q - q_ref|^2."""
    s = 0.0
    for k in range(P.shape[0]):
        s += w[k] * ((P[k, 0] + f - Pf[k, 0]) ** 2 + (P[k, 1] - Pf[k, 1]) ** 2
                     + (P[k, 2] - Pf[k, 2]) ** 2)  # fmt: skip
    for j in range(q.shape[0]):
        s += w_ref * (q[j] - q_ref[j]) ** 2
    return s


@jit
def _normal_equations(P, W, Pf, w, q, q_ref, w_ref, f, free_f, H, g, ja):
    """The lower triangle of J^T W J into H and J^T W r + w_ref (q - q_ref) into g."""
    nq = q.shape[0]
    n1 = nq + 1
    nv = H.shape[0]
    # J^T J and J^T r of the points: dP_k/dq_j = W_j x (P_k - P_j) for j < k, and
    # dP_k/dfeed = e_x
    for a in range(nv):
        g[a] = w_ref * (q[a] - q_ref[a]) if a < nq else 0.0
        for b in range(nv):
            H[a, b] = 0.0
    for k in range(n1):
        wk = w[k]
        if wk == 0.0:
            continue
        r0, r1, r2 = P[k, 0] + f - Pf[k, 0], P[k, 1] - Pf[k, 1], P[k, 2] - Pf[k, 2]
        m = min(k, nq)
        for a in range(m):
            d0, d1, d2 = P[k, 0] - P[a, 0], P[k, 1] - P[a, 1], P[k, 2] - P[a, 2]
            ja[a, 0] = W[a, 1] * d2 - W[a, 2] * d1
            ja[a, 1] = W[a, 2] * d0 - W[a, 0] * d2
            ja[a, 2] = W[a, 0] * d1 - W[a, 1] * d0
        for a in range(m, nq):
            ja[a, 0], ja[a, 1], ja[a, 2] = 0.0, 0.0, 0.0
        if free_f:
            ja[nq, 0], ja[nq, 1], ja[nq, 2] = 1.0, 0.0, 0.0
        for a in range(nv):
            if a >= m and a < nq:
                continue
            g[a] += wk * (ja[a, 0] * r0 + ja[a, 1] * r1 + ja[a, 2] * r2)
            for b in range(a + 1):
                dot = ja[a, 0] * ja[b, 0] + ja[a, 1] * ja[b, 1] + ja[a, 2] * ja[b, 2]
                H[a, b] += wk * dot


@jit
def fit_points(q, kin, lo, hi, Pf, w, q_ref, w_ref, max_iter, feed, f_lo, f_hi):
    """Fit the chain's body polyline (joint origins, then the tool origin, in B) to Pf
    (n + 1, 3) from q (in place, within [lo, hi]) and the base feed ``feed[0]`` (in
    place, within [f_lo, f_hi]; equal bounds fix it): minimise sum_k w[k] |P_k(q) +
    feed e_x - Pf[k]|^2 + w_ref |q - q_ref|^2 (``w_ref`` > 0 keeps the fit near
    ``q_ref`` where the points do not decide it). ``kin`` is the chain as
    :mod:`drake_snake.solvers.chain_ik` takes it. Returns the root mean square distance
    (m) of the weighted points from their places."""
    nq = q.shape[0]
    n1 = nq + 1
    free_f = f_hi > f_lo
    nv = nq + 1 if free_f else nq
    P = np.empty((n1, 3))
    W = np.empty((nq, 3))
    R = np.empty((3, 3))
    H = np.empty((nv, nv))
    g = np.empty(nv)
    A = np.empty((nv, nv))
    rhs = np.empty(nv)
    qn = np.empty(nq)
    ja = np.empty((nv, 3))
    f = min(f_hi, max(f_lo, feed[0]))
    chain_fk_into(q, kin[0], kin[1], kin[2], P, W, R)
    cost = _fit_cost(P, Pf, w, q, q_ref, w_ref, f)
    lam = 1e-3
    for _ in range(max_iter):
        _normal_equations(P, W, Pf, w, q, q_ref, w_ref, f, free_f, H, g, ja)
        improved = False
        fn = f
        for _attempt in range(10):
            for a in range(nv):
                for b in range(a + 1):
                    A[a, b] = H[a, b]
                A[a, a] += (w_ref if a < nq else 0.0) + lam * (H[a, a] + 1e-9)
                rhs[a] = -g[a]
            step = _solve_spd(A, rhs)
            for j in range(nq):
                qn[j] = min(hi[j], max(lo[j], q[j] + step[j]))
            fn = min(f_hi, max(f_lo, f + step[nq])) if free_f else f
            chain_fk_into(qn, kin[0], kin[1], kin[2], P, W, R)
            cn = _fit_cost(P, Pf, w, qn, q_ref, w_ref, fn)
            if cn < cost:
                drop = cost - cn
                q[:] = qn
                f = fn
                old = cost
                cost = cn
                lam = max(lam / 3.0, 1e-12)
                improved = drop > FIT_MIN_DROP * old
                break
            lam *= 10.0
        if not improved:
            break
    feed[0] = f
    chain_fk_into(q, kin[0], kin[1], kin[2], P, W, R)
    s = 0.0
    total = 0.0
    for k in range(n1):
        if w[k] > 0.0:
            total += w[k]
            s += w[k] * ((P[k, 0] + f - Pf[k, 0]) ** 2 + (P[k, 1] - Pf[k, 1]) ** 2
                         + (P[k, 2] - Pf[k, 2]) ** 2)  # fmt: skip
    return math.sqrt(s / total) if total > 0.0 else 0.0
