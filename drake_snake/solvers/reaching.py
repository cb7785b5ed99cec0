"""Alg. 1 (§2.2): the forward and backward reaching passes, shared by every FABRIK-family solver.

One forward and one backward routine serve all solvers; the extra steps (the
pointing step of Alg. 2, the limit avoidance of §4.1, the environment projection of
§4.2) are composed into them. The backward pass runs from the base with the joint
frames, so its output is always an exact forward kinematics of joint angles within
the limits (the paper's Shape2angle).
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit
from drake_snake.solvers.constraints import has_environment, project_joint_point
from drake_snake.solvers.kinematics import (
    advance_frame_cs,
    chain_from_q,
    retreat_frame_cs,
    rotation_between,
    task_errors,
)
from drake_snake.solvers.limits import (
    apply_motion,
    clamp_joint_and_rotate_rest,
    clamp_joint_reverse,
    compose_rotation_about,
    reset_motion,
)
from drake_snake.solvers.pointing import POINT_ALIGN, pointing_step

#: stop when the best error has not improved by this factor over STALL_WINDOW iterations
STALL_WINDOW = 25
STALL_FACTOR = 0.999


@jit
def forward_reach(P, a, lo, hi, target, R_t, pointing, F, cons, v3, m33):
    """Forward pass: tip on the target, every point pulled after it towards the base.

    F enters as the tool frame of the current arm and is carried down the chain
    with the links, so the joint limits of joints n-1..1 are enforced here too
    (the base joint is the backward pass's). The pointing step follows: none
    (Alg. 1), the rigid rotation about the tip of Alg. 2 (POINT_ROTATE), the whole
    tool frame (POINT_FRAME), or the traditional direct alignment (POINT_ALIGN).
    v3 (6, 3) and m33 (3, 3, 3) are scratch, so that the sweep allocates nothing.
    """
    n = a.shape[0]
    env = has_environment(cons)
    for i in range(3):
        P[n, i] = target[i]
    u, c, sc = v3[0], v3[1], v3[2]
    Rot, F_tip, G = m33[0], m33[1], m33[2]
    if pointing == POINT_ALIGN:
        for i in range(3):
            u[i] = R_t[i, 0]
    else:
        _tip_link_direction(P, n, F, u)
    _place_tip_link(P, n, a, u, F, F_tip, Rot, G)
    if pointing != POINT_ALIGN and n > 1:
        if env and project_joint_point(P[n - 1], n - 1, cons, sc):
            _tip_link_direction(P, n, F, u)
            _place_tip_link(P, n, a, u, F, F_tip, Rot, G)
    # the §4.1 rotations of the proximal arm not yet applied to P[0:k+1]
    M = np.empty((3, 4))
    reset_motion(M)
    moved = False
    for k in range(n - 2, -1, -1):
        if moved:
            apply_motion(M, P, k)
        for i in range(3):
            u[i] = P[k + 1, i] - P[k, i]
        _normalize_or(u, F[:, 0])
        if k > 0:
            for i in range(3):
                c[i] = P[k + 1, i] - a[k] * u[i]
            if env and project_joint_point(c, k, cons, sc):
                for i in range(3):
                    u[i] = P[k + 1, i] - c[i]
                _normalize_or(u, F[:, 0])
        _, _, cy, sy, cp, sp, clamped = clamp_joint_reverse(
            F, u, lo[2 * k + 2], hi[2 * k + 2], lo[2 * k + 3], hi[2 * k + 3], sc, Rot
        )
        if clamped:
            compose_rotation_about(M, Rot, P[k + 1])
            moved = True
        retreat_frame_cs(F, cy, sy, cp, sp)
        for i in range(3):
            P[k, i] = P[k + 1, i] - a[k] * F[i, 0]
    pointing_step(P, R_t, pointing, F_tip, u, Rot)


@jit
def _tip_link_direction(P, n, F, u):
    """u = the unit direction of the last link, from P[n - 1] to the tip P[n]."""
    for i in range(3):
        u[i] = P[n, i] - P[n - 1, i]
    _normalize_or(u, F[:, 0])


@jit
def _place_tip_link(P, n, a, u, F, F_tip, Rot, G):
    """Turn the tip frame F onto u (F_tip keeps it) and put joint point n - 1 one link
    length behind the tip along u."""
    rotation_between(F[:, 0], u, Rot)
    _premultiply(Rot, F, G)
    F_tip[:, :] = F
    for i in range(3):
        P[n - 1, i] = P[n, i] - a[n - 1] * u[i]


@jit
def _normalize_or(u, fallback):
    L = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])
    if L < 1e-12:
        for i in range(3):
            u[i] = fallback[i]
    else:
        for i in range(3):
            u[i] /= L


@jit
def _premultiply(Rot, F, G):
    """F <- Rot F, in place (G is scratch)."""
    G[:, :] = F
    for i in range(3):
        for j in range(3):
            F[i, j] = Rot[i, 0] * G[0, j] + Rot[i, 1] * G[1, j] + Rot[i, 2] * G[2, j]


@jit
def backward_reach(P, a, lo, hi, q, R, cons, v3, m33):
    """Backward pass from the base, with joint frames: each link is pointed at the next
    point, pushed into the free space, limited (§4.1), and its Hooke angles recorded.
    On return P is exactly the forward kinematics of q and R the tool rotation."""
    n = a.shape[0]
    env = has_environment(cons)
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
        P[0, i] = 0.0
    d, c, sc = v3[0], v3[1], v3[2]
    # the §4.1 rotations of the distal arm not yet applied to P[k+1:]
    M = np.empty((3, 4))
    reset_motion(M)
    moved = False
    for k in range(n):
        if moved:
            apply_motion(M, P, k + 1)
        for i in range(3):
            d[i] = P[k + 1, i] - P[k, i]
        L = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        if L < 1e-12:
            for i in range(3):
                d[i] = R[i, 0]
        else:
            for i in range(3):
                d[i] /= L
        if k + 1 < n:
            for i in range(3):
                c[i] = P[k, i] + a[k] * d[i]
            if env and project_joint_point(c, k + 1, cons, sc):
                for i in range(3):
                    d[i] = c[i] - P[k, i]
                L = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
                if L > 1e-12:
                    for i in range(3):
                        d[i] /= L
        yaw, pitch, cy, sy, cp, sp, clamped = clamp_joint_and_rotate_rest(
            R, d, lo[2 * k], hi[2 * k], lo[2 * k + 1], hi[2 * k + 1], v3[3], m33[0]
        )
        if clamped:
            compose_rotation_about(M, m33[0], P[k])
            moved = True
        advance_frame_cs(R, cy, sy, cp, sp)
        q[2 * k] = yaw
        q[2 * k + 1] = pitch
        for i in range(3):
            P[k + 1, i] = P[k, i] + a[k] * R[i, 0]


@jit
def reach_loop(q, a, lo, hi, target, R_t, pointing, orient, cons, max_iter, tol_p, tol_o):
    """Iterate forward + backward passes from q until the tip position and the
    orientation measure ``orient`` are within tolerance, the error stalls, or max_iter
    is reached. q is updated in place to the best configuration found.
    Returns (iterations, best position error, best orientation error)."""
    n = a.shape[0]
    P = np.empty((n + 1, 3))
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    qw = q.copy()
    v3 = np.empty((6, 3))
    m33 = np.empty((3, 3, 3))
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    best = max(e_p / tol_p, e_o / tol_o)
    best_p, best_o = e_p, e_o
    mark = best
    it = 0
    while it < max_iter and best > 1.0:
        it += 1
        forward_reach(P, a, lo, hi, target, R_t, pointing, R, cons, v3, m33)
        backward_reach(P, a, lo, hi, qw, R, cons, v3, m33)
        e_p, e_o = task_errors(P, R, target, R_t, orient)
        score = max(e_p / tol_p, e_o / tol_o)
        if score < best:
            best = score
            best_p, best_o = e_p, e_o
            q[:] = qw
        if it % STALL_WINDOW == 0:
            if best > STALL_FACTOR * mark:
                break
            mark = best
    return it, best_p, best_o
