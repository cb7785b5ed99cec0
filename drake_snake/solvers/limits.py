"""Joint-limit avoidance (§4.1, Fig. 8): clamp a Hooke joint, rotate the rest of the arm with it."""

from __future__ import annotations

import math

from drake_snake._jit import jit
from drake_snake.solvers.kinematics import rotate_points_about, rotation_between


@jit
def clamp_joint_and_rotate_rest(P, k, R, d, lo_y, hi_y, lo_p, hi_p, dn, Rot):
    """Limit joint k (§4.1): clamp its yaw/pitch into the box and, if it moved, rotate
    the rest of the arm P[k+1:] rigidly about P[k] with the link (Fig. 8), so that the
    distal shape is kept instead of one point being clipped. dn (3,) and Rot (3, 3) are
    scratch. Returns (yaw, pitch) and their cosines and sines."""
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
            return yaw, pitch, v0 / horiz, v1 / horiz, horiz / nrm, -v2 / nrm
        return yaw, pitch, 1.0, 0.0, horiz / nrm, -v2 / nrm
    cy, sy, cp, sp = math.cos(y), math.sin(y), math.cos(p), math.sin(p)
    # the clamped direction in the parent frame, mapped to B
    ux, uy, uz = cy * cp, sy * cp, -sp
    for i in range(3):
        dn[i] = R[i, 0] * ux + R[i, 1] * uy + R[i, 2] * uz
    rotation_between(d, dn, Rot)
    rotate_points_about(P, k + 1, P.shape[0], P[k], Rot)
    for i in range(3):
        d[i] = dn[i]
    return y, p, cy, sy, cp, sp


@jit
def clamp_joint_reverse(P, k, F, u, lo_y, hi_y, lo_p, hi_p, un, Rot):
    """The forward-pass twin of :func:`clamp_joint_and_rotate_rest` for joint k+1, whose
    child frame F (link k+1) is known and whose parent link k has unit direction u.

    In the child frame the parent's direction is (cos p cos y, -sin y, sin p cos y);
    when the joint leaves its box, the proximal arm P[0:k+1] (not yet placed) is
    rotated rigidly about P[k+1] with the clamped link (§4.1). un (3,) and Rot (3, 3)
    are scratch. Returns (yaw, pitch) and their cosines and sines."""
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
            return yaw, pitch, r / nrm, -w1 / nrm, w0 / r, w2 / r
        return yaw, pitch, r / nrm, -w1 / nrm, 1.0, 0.0
    cy, sy, cp, sp = math.cos(y), math.sin(y), math.cos(p), math.sin(p)
    vx, vy, vz = cp * cy, -sy, sp * cy
    for i in range(3):
        un[i] = F[i, 0] * vx + F[i, 1] * vy + F[i, 2] * vz
    rotation_between(u, un, Rot)
    # u points from P[k] to P[k+1]; rotating the proximal points about P[k+1] by the
    # rotation taking u to un moves them with the clamped link
    rotate_points_about(P, 0, k + 1, P[k + 1], Rot)
    for i in range(3):
        u[i] = un[i]
    return y, p, cy, sy, cp, sp
