"""Alg. 2 (§3.1, Fig. 4(b)): the pointing step, a rigid rotation of the arm about its tip."""

from __future__ import annotations

from drake_snake._jit import jit
from drake_snake.solvers.kinematics import rotate_points_about, rotation_between

#: pointing step of the forward pass
POINT_NONE = 0  # position only (Alg. 1)
POINT_ROTATE = 1  # Alg. 2: rotate the whole forward-reached arm about the tip
POINT_ALIGN = 2  # traditional/segmented: place the last link along the pointing directly
POINT_FRAME = 3  # rotate the whole forward-reached arm so its tool frame is the target's


@jit
def rotate_to_pointing(P, R_t, F_tip, u, Rot):
    """Alg. 2, lines 4-6: rotate the arm P[0:n] rigidly about the tip P[n] so that its
    last link lies along the target's pointing (R_t's x axis). u (3,) and Rot (3, 3)
    are scratch; F_tip is the tool frame (its x axis the fallback of a zero link)."""
    n = P.shape[0] - 1
    for i in range(3):
        u[i] = P[n, i] - P[n - 1, i]
    L = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) ** 0.5
    if L < 1e-12:
        for i in range(3):
            u[i] = F_tip[i, 0]
    else:
        for i in range(3):
            u[i] /= L
    rotation_between(u, R_t[:, 0], Rot)
    rotate_points_about(P, 0, n, P[n], Rot)


@jit
def rotate_to_frame(P, R_t, F_tip, Rot):
    """Our extension of Alg. 2 to the full pose: rotate the arm P[0:n] rigidly about the
    tip so that its tool frame F_tip becomes the target frame R_t (Rot = R_t F_tip^T)."""
    n = P.shape[0] - 1
    for i in range(3):
        for j in range(3):
            Rot[i, j] = R_t[i, 0] * F_tip[j, 0] + R_t[i, 1] * F_tip[j, 1] + R_t[i, 2] * F_tip[j, 2]
    pivot = P[n].copy()
    rotate_points_about(P, 0, n, pivot, Rot)


@jit
def pointing_step(P, R_t, pointing, F_tip, u, Rot):
    """The pointing step that closes a forward pass (POINT_ROTATE or POINT_FRAME)."""
    if pointing == POINT_ROTATE:
        rotate_to_pointing(P, R_t, F_tip, u, Rot)
    elif pointing == POINT_FRAME:
        rotate_to_frame(P, R_t, F_tip, Rot)
