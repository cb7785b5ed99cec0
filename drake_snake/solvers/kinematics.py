"""§2.1: the chain kinematics of the kernels (Hooke joints, links) and the task errors."""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit

#: orientation measure per mode: 0 none, 1 pointing (tool x axis), 2 full rotation
ORIENT = {"position": 0, "pointing": 1, "pose": 2}
#: amplitude (rad) of the bend :func:`bend_straight` gives an exactly straight start
STRAIGHT_BEND = 0.02


def as_c(a):
    """A C-contiguous, writable float64 copy (the kernels index rows directly)."""
    return np.array(a, dtype=np.float64, order="C", copy=True)


@jit
def bend_straight(q0, lo, hi):
    """q0 with a small deterministic bend added when it is (nearly) straight, clipped
    into [lo, hi]: FABRIK's passes keep collinear points collinear, and the straight arm
    is singular for the roll. Every solver that starts from the straight arm uses it."""
    q = q0.copy()
    big = 0.0
    for j in range(q.shape[0]):
        big = max(big, abs(q[j]))
    if big < 1e-6:
        for k in range(q.shape[0] // 2):
            q[2 * k] += STRAIGHT_BEND * math.sin(1.0 + 1.7 * k)
            q[2 * k + 1] += STRAIGHT_BEND * math.cos(0.5 + 2.3 * k)
    for j in range(q.shape[0]):
        q[j] = min(hi[j], max(lo[j], q[j]))
    return q


@jit
def advance_frame_cs(R, cy, sy, cp, sp):
    """R <- R Rz(yaw) Ry(pitch), in place, from the cosines and sines of yaw and pitch."""
    for i in range(3):
        r0, r1, r2 = R[i, 0], R[i, 1], R[i, 2]
        # Rz(yaw): columns (c, s, 0), (-s, c, 0), (0, 0, 1)
        a0 = cy * r0 + sy * r1
        a1 = -sy * r0 + cy * r1
        # Ry(pitch): columns (c, 0, -s), (0, 1, 0), (s, 0, c)
        R[i, 0] = cp * a0 - sp * r2
        R[i, 1] = a1
        R[i, 2] = sp * a0 + cp * r2


@jit
def advance_frame(R, yaw, pitch):
    """R <- R Rz(yaw) Ry(pitch), in place: a Hooke joint's child frame from its parent."""
    advance_frame_cs(R, math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch))


@jit
def retreat_frame_cs(F, cy, sy, cp, sp):
    """F <- F Ry(-pitch) Rz(-yaw), in place: the parent frame of a Hooke joint from its
    child, from the cosines and sines of yaw and pitch."""
    for i in range(3):
        r0, r1, r2 = F[i, 0], F[i, 1], F[i, 2]
        # Ry(-pitch): columns (c, 0, s), (0, 1, 0), (-s, 0, c)
        b0 = cp * r0 + sp * r2
        b2 = -sp * r0 + cp * r2
        # Rz(-yaw): rows (c, s, 0), (-s, c, 0), (0, 0, 1)
        F[i, 0] = cy * b0 - sy * r1
        F[i, 1] = sy * b0 + cy * r1
        F[i, 2] = b2


@jit
def rotation_between(u, v, R):
    """R (3x3) = the smallest rotation taking unit u to unit v (any axis if antiparallel)."""
    w0 = u[1] * v[2] - u[2] * v[1]
    w1 = u[2] * v[0] - u[0] * v[2]
    w2 = u[0] * v[1] - u[1] * v[0]
    c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if s < 1e-12:
        if c > 0.0:
            for i in range(3):
                for j in range(3):
                    R[i, j] = 1.0 if i == j else 0.0
            return
        # antiparallel: half turn about any axis perpendicular to u
        if abs(u[0]) < 0.9:
            w0, w1, w2 = 0.0, -u[2], u[1]
        else:
            w0, w1, w2 = u[2], 0.0, -u[0]
        s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        w0 /= s
        w1 /= s
        w2 /= s
        s = 0.0
        c = -1.0
    else:
        w0 /= s
        w1 /= s
        w2 /= s
    t = 1.0 - c
    R[0, 0] = c + t * w0 * w0
    R[0, 1] = t * w0 * w1 - s * w2
    R[0, 2] = t * w0 * w2 + s * w1
    R[1, 0] = t * w0 * w1 + s * w2
    R[1, 1] = c + t * w1 * w1
    R[1, 2] = t * w1 * w2 - s * w0
    R[2, 0] = t * w0 * w2 - s * w1
    R[2, 1] = t * w1 * w2 + s * w0
    R[2, 2] = c + t * w2 * w2


@jit
def rotate_points_about(P, start, stop, pivot, R):
    """P[start:stop] <- pivot + R (P - pivot), in place."""
    for j in range(start, stop):
        x = P[j, 0] - pivot[0]
        y = P[j, 1] - pivot[1]
        z = P[j, 2] - pivot[2]
        P[j, 0] = pivot[0] + R[0, 0] * x + R[0, 1] * y + R[0, 2] * z
        P[j, 1] = pivot[1] + R[1, 0] * x + R[1, 1] * y + R[1, 2] * z
        P[j, 2] = pivot[2] + R[2, 0] * x + R[2, 1] * y + R[2, 2] * z


@jit
def chain_from_q(q, a, P, R):
    """Forward kinematics into preallocated arrays: joint points P and tool rotation R."""
    n = a.shape[0]
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
        P[0, i] = 0.0
    for k in range(n):
        advance_frame(R, q[2 * k], q[2 * k + 1])
        for i in range(3):
            P[k + 1, i] = P[k, i] + a[k] * R[i, 0]


@jit
def chain_frames(q, a, P, Fr):
    """Forward kinematics with every link frame: P (n+1, 3), Fr (n, 3, 3)."""
    n = a.shape[0]
    R = np.eye(3)
    for i in range(3):
        P[0, i] = 0.0
    for k in range(n):
        advance_frame(R, q[2 * k], q[2 * k + 1])
        Fr[k, :, :] = R
        for i in range(3):
            P[k + 1, i] = P[k, i] + a[k] * R[i, 0]


@jit
def pointing_angle(R, x_t):
    """Angle (rad) between R's x axis and the unit x_t."""
    c = R[0, 0] * x_t[0] + R[1, 0] * x_t[1] + R[2, 0] * x_t[2]
    w0 = R[1, 0] * x_t[2] - R[2, 0] * x_t[1]
    w1 = R[2, 0] * x_t[0] - R[0, 0] * x_t[2]
    w2 = R[0, 0] * x_t[1] - R[1, 0] * x_t[0]
    return math.atan2(math.sqrt(w0 * w0 + w1 * w1 + w2 * w2), c)


@jit
def rotation_angle(R, R_t):
    """Angle of the rotation R^T R_t, from its trace and skew part (accurate near 0 and pi)."""
    tr = 0.0
    for i in range(3):
        for j in range(3):
            tr += R[i, j] * R_t[i, j]
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    for i in range(3):
        w0 += R[i, 1] * R_t[i, 2] - R[i, 2] * R_t[i, 1]
        w1 += R[i, 2] * R_t[i, 0] - R[i, 0] * R_t[i, 2]
        w2 += R[i, 0] * R_t[i, 1] - R[i, 1] * R_t[i, 0]
    return math.atan2(0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2), 0.5 * (tr - 1.0))


@jit
def signed_roll(R, R_t):
    """Roll (rad) about the tool x axis still needed to turn R's y axis into R_t's."""
    yz = R_t[0, 1] * R[0, 2] + R_t[1, 1] * R[1, 2] + R_t[2, 1] * R[2, 2]
    yy = R_t[0, 1] * R[0, 1] + R_t[1, 1] * R[1, 1] + R_t[2, 1] * R[2, 1]
    return math.atan2(yz, yy)


@jit
def task_errors(P, R, target, R_t, orient):
    """Position error and orientation error (orient 0: none, 1: pointing, 2: rotation)."""
    n = P.shape[0] - 1
    e_p = math.sqrt(
        (P[n, 0] - target[0]) ** 2 + (P[n, 1] - target[1]) ** 2 + (P[n, 2] - target[2]) ** 2
    )
    if orient == 0:
        e_o = 0.0
    elif orient == 1:
        e_o = pointing_angle(R, R_t[:, 0])
    else:
        e_o = rotation_angle(R, R_t)
    return e_p, e_o


def orientation_error(mode: str, R_actual: np.ndarray, R_target: np.ndarray) -> float:
    """Orientation error (rad) for a mode: 0, pointing-axis angle, or full rotation angle."""
    if mode == "position":
        return 0.0
    if mode == "pointing":
        (a0, a1, a2), (b0, b1, b2) = R_actual[:, 0].tolist(), R_target[:, 0].tolist()
        c = a0 * b0 + a1 * b1 + a2 * b2
        s = math.sqrt(
            (a1 * b2 - a2 * b1) ** 2 + (a2 * b0 - a0 * b2) ** 2 + (a0 * b1 - a1 * b0) ** 2
        )
        return math.atan2(s, c)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (R_actual.T @ R_target).tolist()
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    s = 0.5 * math.sqrt((r21 - r12) ** 2 + (r02 - r20) ** 2 + (r10 - r01) ** 2)
    return math.atan2(s, c)
