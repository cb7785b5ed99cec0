"""Joint-limit avoidance (§4.1, Fig. 8): clamp a Hooke joint, rotate the rest of the arm with it.

The rotation of the rest of the arm is handed to the pass as a rigid motion that it
applies to each point when it reaches it (:func:`compose_rotation_about`), so that a
pass stays linear in the number of modules however many joints it clamps.
"""

from __future__ import annotations

import math

from drake_snake._jit import jit
from drake_snake.solvers.kinematics import rotation_between


@jit
def clamp_joint_and_rotate_rest(R, d, lo_y, hi_y, lo_p, hi_p, dn, Rot):
    """Limit joint k (§4.1) of frame R, link direction d: clamp its yaw/pitch into the
    box; if it moved, Rot is the rotation (about the joint point) that turns the rest of
    the arm P[k+1:] rigidly with the link (Fig. 8), so that the distal shape is kept
    instead of one point being clipped, and d is the clamped direction. dn (3,) is
    scratch. Returns (yaw, pitch), their cosines and sines, and whether it clamped."""
    v0 = R[0, 0] * d[0] + R[1, 0] * d[1] + R[2, 0] * d[2]
    v1 = R[0, 1] * d[0] + R[1, 1] * d[1] + R[2, 1] * d[2]
    v2 = R[0, 2] * d[0] + R[1, 2] * d[1] + R[2, 2] * d[2]
    horiz = math.sqrt(v0 * v0 + v1 * v1)
    pitch = math.atan2(-v2, horiz)
    yaw = math.atan2(v1, v0) if horiz > 1e-15 else 0.0
    y = min(hi_y, max(lo_y, yaw))
    p = min(hi_p, max(lo_p, pitch))
    if y == yaw and p == pitch:
        # inside the box: the cosines and sines come from the direction itself
        nrm = math.sqrt(horiz * horiz + v2 * v2)
        if horiz > 1e-15:
            return yaw, pitch, v0 / horiz, v1 / horiz, horiz / nrm, -v2 / nrm, False
        return yaw, pitch, 1.0, 0.0, horiz / nrm, -v2 / nrm, False
    cy, sy, cp, sp = math.cos(y), math.sin(y), math.cos(p), math.sin(p)
    # the clamped direction in the parent frame, mapped to B
    ux, uy, uz = cy * cp, sy * cp, -sp
    for i in range(3):
        dn[i] = R[i, 0] * ux + R[i, 1] * uy + R[i, 2] * uz
    rotation_between(d, dn, Rot)
    for i in range(3):
        d[i] = dn[i]
    return y, p, cy, sy, cp, sp, True


@jit
def clamp_joint_reverse(F, u, lo_y, hi_y, lo_p, hi_p, un, Rot):
    """The forward-pass twin of :func:`clamp_joint_and_rotate_rest` for joint k+1, whose
    child frame F (link k+1) is known and whose parent link k has unit direction u.

    In the child frame the parent's direction is (cos p cos y, -sin y, sin p cos y);
    when the joint leaves its box, Rot is the rotation (about P[k+1]) that turns the
    proximal arm P[0:k+1] (not yet placed) rigidly with the clamped link (§4.1), and u
    the clamped direction. un (3,) is scratch. Returns (yaw, pitch), their cosines and
    sines, and whether it clamped."""
    w0 = F[0, 0] * u[0] + F[1, 0] * u[1] + F[2, 0] * u[2]
    w1 = F[0, 1] * u[0] + F[1, 1] * u[1] + F[2, 1] * u[2]
    w2 = F[0, 2] * u[0] + F[1, 2] * u[1] + F[2, 2] * u[2]
    w1 = min(1.0, max(-1.0, w1))
    yaw = -math.asin(w1)
    r = math.sqrt(w0 * w0 + w2 * w2)
    pitch = math.atan2(w2, w0) if r > 1e-15 else 0.0
    y = min(hi_y, max(lo_y, yaw))
    p = min(hi_p, max(lo_p, pitch))
    if y == yaw and p == pitch:
        nrm = math.sqrt(r * r + w1 * w1)
        if r > 1e-15:
            return yaw, pitch, r / nrm, -w1 / nrm, w0 / r, w2 / r, False
        return yaw, pitch, r / nrm, -w1 / nrm, 1.0, 0.0, False
    cy, sy, cp, sp = math.cos(y), math.sin(y), math.cos(p), math.sin(p)
    vx, vy, vz = cp * cy, -sy, sp * cy
    for i in range(3):
        un[i] = F[i, 0] * vx + F[i, 1] * vy + F[i, 2] * vz
    # u points from P[k] to P[k+1]; rotating the proximal points about P[k+1] by the
    # rotation taking u to un moves them with the clamped link
    rotation_between(u, un, Rot)
    for i in range(3):
        u[i] = un[i]
    return y, p, cy, sy, cp, sp, True


@jit
def reset_motion(M):
    """M (3, 4) = [R | t] <- the identity motion."""
    for i in range(3):
        for j in range(4):
            M[i, j] = 1.0 if i == j else 0.0


@jit
def compose_rotation_about(M, Rot, pivot):
    """M <- (x -> pivot + Rot (M(x) - pivot)): a rotation about pivot after M."""
    for j in range(4):
        c0, c1, c2 = M[0, j], M[1, j], M[2, j]
        if j == 3:
            c0, c1, c2 = c0 - pivot[0], c1 - pivot[1], c2 - pivot[2]
        for i in range(3):
            M[i, j] = Rot[i, 0] * c0 + Rot[i, 1] * c1 + Rot[i, 2] * c2
            if j == 3:
                M[i, j] += pivot[i]


@jit
def apply_motion(M, P, k):
    """P[k] <- M(P[k]), in place."""
    x, y, z = P[k, 0], P[k, 1], P[k, 2]
    for i in range(3):
        P[k, i] = M[i, 0] * x + M[i, 1] * y + M[i, 2] * z + M[i, 3]
