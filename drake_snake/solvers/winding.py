"""§3.2, Eq. 2-5, Figs. 5-7: the real arm wound around a prism whose axis is the virtual arm."""

from __future__ import annotations

import math

import numpy as np

from drake_snake.solvers._jit import jit
from drake_snake.solvers.fabrik import POINT_NONE, backward_reach, chain_frames, reach_loop
from drake_snake.solvers.refine import refine


@jit
def winding_profile(a, radius, theta, rho, phi, a_virtual):
    """Eq. 4-5 with tapered ends. Joint i sits at radius rho[i] from the prism axis at
    angle phi[i] = i * alpha, alpha = theta / n (Eq. 5). The base joint and the last
    link lie on the axis (rho = 0), so the real arm starts at the base and its last
    link is the virtual arm's last link (same tip and pointing). Each virtual link
    is the real link shortened by its chord in the cross-section (Eq. 4:
    a' = sqrt(a^2 - c^2), c = 2 R sin(alpha / 2) where both ends are on the prism)."""
    n = a.shape[0]
    alpha = theta / n
    for i in range(n + 1):
        rho[i] = radius if 0 < i < n - 1 else 0.0
        phi[i] = i * alpha
    for k in range(n):
        c2 = rho[k] ** 2 + rho[k + 1] ** 2 - 2.0 * rho[k] * rho[k + 1] * math.cos(alpha)
        a_virtual[k] = math.sqrt(max(a[k] * a[k] - c2, 1e-6 * a[k] * a[k]))


@jit
def wound_points(V, Fv, rho, phi, N):
    """Figs. 5-6: real joint i = virtual joint i + rho_i (cos phi_i y_i + sin phi_i z_i),
    with (y_i, z_i) the cross-section axes of the virtual link leaving joint i."""
    n = V.shape[0] - 1
    for i in range(n + 1):
        k = min(i, n - 1)
        c, s = math.cos(phi[i]), math.sin(phi[i])
        for j in range(3):
            N[i, j] = V[i, j] + rho[i] * (c * Fv[k, j, 1] + s * Fv[k, j, 2])


@jit
def merge_joints(N, a):
    """Fig. 7: a joint whose two links no longer meet at their lengths is moved, in the
    plane of its neighbours, onto the perpendicular bisector of N[i-1] N[i+1] at link
    length from N[i-1], on the side where the wound point was."""
    n = N.shape[0] - 1
    for i in range(1, n):
        L = 0.5 * (a[i - 1] + a[i])
        mx = 0.5 * (N[i - 1, 0] + N[i + 1, 0])
        my = 0.5 * (N[i - 1, 1] + N[i + 1, 1])
        mz = 0.5 * (N[i - 1, 2] + N[i + 1, 2])
        bx, by, bz = N[i + 1, 0] - N[i - 1, 0], N[i + 1, 1] - N[i - 1, 1], N[i + 1, 2] - N[i - 1, 2]
        half = 0.5 * math.sqrt(bx * bx + by * by + bz * bz)
        if half >= L or half < 1e-12:
            continue
        # the direction from the midpoint O2 towards the wound point, normal to the base
        ox, oy, oz = N[i, 0] - mx, N[i, 1] - my, N[i, 2] - mz
        t = (ox * bx + oy * by + oz * bz) / (4.0 * half * half)
        ox, oy, oz = ox - t * bx, oy - t * by, oz - t * bz
        no = math.sqrt(ox * ox + oy * oy + oz * oz)
        if no < 1e-12:
            continue
        h = math.sqrt(L * L - half * half)
        N[i, 0] = mx + h * ox / no
        N[i, 1] = my + h * oy / no
        N[i, 2] = mz + h * oz / no


@jit
def signed_roll(R, R_t):
    """Roll (rad) about the tool x axis still needed to turn R's y axis into R_t's."""
    yz = R_t[0, 1] * R[0, 2] + R_t[1, 1] * R[1, 2] + R_t[2, 1] * R[2, 2]
    yy = R_t[0, 1] * R[0, 1] + R_t[1, 1] * R[1, 1] + R_t[2, 1] * R[2, 1]
    return math.atan2(yz, yy)


@jit
def wind(theta, radius, qv, a, lo, hi, target, R_t, cons, q_out, virtual_iterations):
    """One evaluation of Alg. 3 for a winding angle theta: solve the virtual arm for
    the tip position and pointing (warm from qv, updated in place), wind the real arm
    around it, merge the joints, and make it an exact, limited configuration q_out
    with one backward pass. Returns the roll still missing (rad)."""
    n = a.shape[0]
    rho = np.empty(n + 1)
    phi = np.empty(n + 1)
    av = np.empty(n)
    winding_profile(a, radius, theta, rho, phi, av)
    # the virtual arm is not limited by the real arm's joints
    wide_lo = np.full(2 * n, -0.5 * math.pi)
    wide_hi = np.full(2 * n, 0.5 * math.pi)
    reach_loop(qv, av, wide_lo, wide_hi, target, R_t, POINT_NONE, 1, cons, 6, 1e-6, 1e-5)
    refine(qv, av, wide_lo, wide_hi, target, R_t, 1, virtual_iterations, 1e-7, 1e-6, 0.0, cons)
    V = np.empty((n + 1, 3))
    Fv = np.empty((n, 3, 3))
    chain_frames(qv, av, V, Fv)
    N = np.empty((n + 1, 3))
    wound_points(V, Fv, rho, phi, N)
    merge_joints(N, a)
    R = np.empty((3, 3))
    backward_reach(N, a, lo, hi, q_out, R, cons, np.empty((6, 3)), np.empty((3, 3, 3)))
    return signed_roll(R, R_t)


def winding_search(
    theta_step, theta_max, radius, q_start, a, lo, hi, target, R_t, cons, secant_steps=4
):
    """Drive the winding angle by the measured roll error (Eq. 2-3): walk theta out from
    0 in both directions, warm-starting the virtual arm, until the roll error changes
    sign; then close the bracket with regula falsi (Illinois). Returns (q, theta,
    |roll error|, evaluations) of the best wound configuration found."""
    n = a.shape[0]
    best = (None, 0.0, np.inf)
    evals = 0
    q_out = np.empty(2 * n)
    for sign in (1.0, -1.0):
        qv = q_start.copy()
        prev_theta, prev_err = None, None
        theta = 0.0
        while abs(theta) <= theta_max + 1e-12:
            err = wind(theta, radius, qv, a, lo, hi, target, R_t, cons, q_out, 20)
            evals += 1
            if abs(err) < best[2]:
                best = (q_out.copy(), theta, abs(err))
            if (
                prev_err is not None
                and np.sign(err) != np.sign(prev_err)
                and abs(err - prev_err) < np.pi
            ):
                # bracketed: Illinois regula falsi on [prev_theta, theta]
                lo_t, lo_e, hi_t, hi_e = prev_theta, prev_err, theta, err
                qv_b = qv.copy()
                side = 0
                for _ in range(secant_steps):
                    mid = hi_t - hi_e * (hi_t - lo_t) / (hi_e - lo_e)
                    e_mid = wind(mid, radius, qv_b, a, lo, hi, target, R_t, cons, q_out, 20)
                    evals += 1
                    if abs(e_mid) < best[2]:
                        best = (q_out.copy(), mid, abs(e_mid))
                    if np.sign(e_mid) == np.sign(hi_e):
                        hi_t, hi_e = mid, e_mid
                        if side == 1:
                            lo_e *= 0.5
                        side = 1
                    else:
                        lo_t, lo_e = mid, e_mid
                        if side == -1:
                            hi_e *= 0.5
                        side = -1
                break
            prev_theta, prev_err = theta, err
            theta += sign * theta_step
    return best[0], best[1], best[2], evals
