"""§2.1: the chain kinematics of the kernels (Hooke joints, links) and the task errors.

The kernels that serve both arm models (the refinement, the straightening) take the
model as ``kin``: a SnakeArm's link lengths ``a`` (a 1-D array: Hooke modules, joints
2k and 2k+1 at joint point k) or a SerialChain's ``(X_PJ, axes, X_JT)`` (a tuple: one
joint per point). :func:`fk_points`, :func:`joint_axes`, :func:`joints_per_point` and
:func:`point_count` dispatch on that type when a kernel is compiled, so that each
model's kernel runs its own FK with no test at run time.
"""

from __future__ import annotations

import math

import numpy as np
from numba.core import types
from numba.extending import overload

from drake_snake._jit import jit
from drake_snake.chain import chain_fk_into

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
def hooke_axes(q, W):
    """The joint axes W (nq, 3) of a Hooke arm at q: joint 2k's (the yaw) is the z axis
    of the frame before module k, joint 2k+1's (the pitch) the y axis after the yaw."""
    F = np.eye(3)
    for k in range(q.shape[0] // 2):
        # one cosine and sine per joint: the frame turns by the yaw, then by the pitch
        cy, sy = math.cos(q[2 * k]), math.sin(q[2 * k])
        cp, sp = math.cos(q[2 * k + 1]), math.sin(q[2 * k + 1])
        W[2 * k, 0], W[2 * k, 1], W[2 * k, 2] = F[0, 2], F[1, 2], F[2, 2]
        advance_frame_cs(F, cy, sy, 1.0, 0.0)
        W[2 * k + 1, 0], W[2 * k + 1, 1], W[2 * k + 1, 2] = F[0, 1], F[1, 1], F[2, 1]
        advance_frame_cs(F, 1.0, 0.0, cp, sp)


def _is_chain(kin):
    """A SerialChain's kinematics (a tuple), not a Hooke arm's link lengths."""
    return isinstance(kin, (tuple, types.BaseTuple))


def fk_points(q, kin, P, W, R):
    """The joint points P (point_count, 3) and tool rotation R of configuration q of the
    arm model ``kin``; a SerialChain's FK also writes its joint axes W (nq, 3), a Hooke
    arm's leaves W to :func:`joint_axes`."""
    if _is_chain(kin):
        chain_fk_into(q, kin[0], kin[1], kin[2], P, W, R)
    else:
        chain_from_q(q, kin, P, R)


def joint_axes(q, kin, W):
    """The joint axes W (nq, 3) of configuration q, after :func:`fk_points` of q (which
    has written a SerialChain's already)."""
    if not _is_chain(kin):
        hooke_axes(q, W)


def joints_per_point(kin):
    """How many joints turn about each joint point: 2 (Hooke modules) or 1."""
    return 1 if _is_chain(kin) else 2


def point_count(kin, nq):
    """The number of points of the body polyline (the joint points and the tool)."""
    return nq + 1 if _is_chain(kin) else kin.shape[0] + 1


@overload(fk_points)
def _fk_points(q, kin, P, W, R):
    if _is_chain(kin):

        def impl(q, kin, P, W, R):
            chain_fk_into(q, kin[0], kin[1], kin[2], P, W, R)

    else:

        def impl(q, kin, P, W, R):
            chain_from_q(q, kin, P, R)

    return impl


@overload(joint_axes)
def _joint_axes(q, kin, W):
    if _is_chain(kin):

        def impl(q, kin, W):
            pass

    else:

        def impl(q, kin, W):
            hooke_axes(q, W)

    return impl


@overload(joints_per_point)
def _joints_per_point(kin):
    if _is_chain(kin):
        return lambda kin: 1
    return lambda kin: 2


@overload(point_count)
def _point_count(kin, nq):
    if _is_chain(kin):
        return lambda kin, nq: nq + 1
    return lambda kin, nq: kin.shape[0] + 1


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
def rotation_log(M, scale, out, at):
    """The rotation vector of the rotation M (its unit axis times its angle) times
    ``scale``, into out[at:at + 3]: the package's one axis-angle of a rotation matrix,
    in the robust form (the angle by atan2 of the skew part's norm and the trace,
    accurate near 0 and pi; a half turn's axis from M + I). Returns the angle (rad)."""
    w0 = 0.5 * (M[2, 1] - M[1, 2])
    w1 = 0.5 * (M[0, 2] - M[2, 0])
    w2 = 0.5 * (M[1, 0] - M[0, 1])
    s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)
    ang = math.atan2(s, c)
    for i in range(3):
        out[at + i] = 0.0
    if s > 1e-12:
        f = scale * ang / s
        out[at], out[at + 1], out[at + 2] = f * w0, f * w1, f * w2
    elif c < 0.0:
        # a half turn: any axis of M + I
        best = 0
        for i in range(3):
            if M[i, i] > M[best, best]:
                best = i
        v = np.empty(3)
        for i in range(3):
            v[i] = M[i, best] + (1.0 if i == best else 0.0)
        nv = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        for i in range(3):
            out[at + i] = scale * math.pi * v[i] / nv
    return ang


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
