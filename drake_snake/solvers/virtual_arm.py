"""§3.2, Eq. 2-5, Figs. 5-7: the virtual arm and the winding that turns the end roll.

The real arm is wound around a prism about the virtual arm; with the pipe as the
prism, the same winding gives the centerline start.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit
from drake_snake.solvers.kinematics import chain_frames, signed_roll
from drake_snake.solvers.pointing import POINT_NONE
from drake_snake.solvers.reaching import backward_reach, reach_loop
from drake_snake.solvers.refine import refine

#: the winding search: theta step and range (rad), prism radius in free space (m)
WINDING_STEP = math.radians(90.0)
WINDING_MAX = math.radians(720.0)
WINDING_RADIUS = 0.07
#: refinement steps of the virtual arm per winding evaluation
VIRTUAL_ITERATIONS = 20
#: regula falsi steps once the roll error is bracketed
SECANT_STEPS = 4
#: the most evaluations winding_search may spend (each counted as one iteration): per
#: direction the walk from 0 to WINDING_MAX and one bracket's secant steps
WINDING_EVALS_MAX = 2 * (int(round(WINDING_MAX / WINDING_STEP)) + 1 + SECANT_STEPS)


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
    refine(qv, av, wide_lo, wide_hi, target, R_t, 1, virtual_iterations, 1e-7, 1e-6, cons)
    V = np.empty((n + 1, 3))
    Fv = np.empty((n, 3, 3))
    chain_frames(qv, av, V, Fv)
    N = np.empty((n + 1, 3))
    wound_points(V, Fv, rho, phi, N)
    merge_joints(N, a)
    R = np.empty((3, 3))
    backward_reach(N, a, lo, hi, q_out, R, cons, np.empty((6, 3)), np.empty((3, 3, 3)))
    return signed_roll(R, R_t)


@jit
def winding_search(theta_step, theta_max, radius, q_start, a, lo, hi, target, R_t, cons, q_best):
    """Drive the winding angle by the measured roll error (Eq. 2-3): walk theta out from
    0 in both directions, warm-starting the virtual arm, until the roll error changes
    sign; then close the bracket with regula falsi (Illinois). The best wound
    configuration goes into q_best. Returns (found, theta, |roll error|, evaluations)."""
    n = a.shape[0]
    found = False
    best_theta = 0.0
    best_err = np.inf
    evals = 0
    q_out = np.empty(2 * n)
    for sign in (1.0, -1.0):
        qv = q_start.copy()
        have_prev = False
        prev_theta = 0.0
        prev_err = 0.0
        theta = 0.0
        while abs(theta) <= theta_max + 1e-12:
            err = wind(theta, radius, qv, a, lo, hi, target, R_t, cons, q_out, VIRTUAL_ITERATIONS)
            evals += 1
            if abs(err) < best_err:
                found, best_theta, best_err = True, theta, abs(err)
                q_best[:] = q_out
            if have_prev and np.sign(err) != np.sign(prev_err) and abs(err - prev_err) < np.pi:
                # bracketed: Illinois regula falsi on [prev_theta, theta]
                lo_t, lo_e, hi_t, hi_e = prev_theta, prev_err, theta, err
                qv_b = qv.copy()
                side = 0
                for _ in range(SECANT_STEPS):
                    mid = hi_t - hi_e * (hi_t - lo_t) / (hi_e - lo_e)
                    e_mid = wind(
                        mid, radius, qv_b, a, lo, hi, target, R_t, cons, q_out, VIRTUAL_ITERATIONS
                    )
                    evals += 1
                    if abs(e_mid) < best_err:
                        found, best_theta, best_err = True, mid, abs(e_mid)
                        q_best[:] = q_out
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
            have_prev = True
            prev_theta, prev_err = theta, err
            theta += sign * theta_step
    return found, best_theta, best_err, evals


def winding_radius(arm, pipe, margin):
    """§3.2: the prism is chosen clear of the environment, so in a pipe its radius is
    at most half the free bore; in free space WINDING_RADIUS."""
    if pipe is None:
        return WINDING_RADIUS
    free = pipe.radius - float(np.max(arm.link_radii)) - margin
    return float(min(WINDING_RADIUS, 0.5 * max(free, 0.0)))


def _path_point(pipe, s):
    """Centerline point and tangent at arc length s, continued straight out of the mouth."""
    if s >= 0.0:
        return pipe.point_at(min(s, pipe.length))
    return pipe.entry_point + s * pipe.entry_normal, pipe.entry_normal.copy()


def centerline_start(arm, pipe, margin, p_target, a, lo, hi, cons, sign=1.0):
    """§3.2 with the pipe as the prism: the arm wound around the centerline behind the tip.

    The base's distance along the path to the tool is shorter than the arm; the
    difference (the slack) is taken up by winding the arm in a helix around the
    centerline: each link advances a' along it (Eq. 4: a'^2 = a^2 - (2 R sin(alpha/2))^2,
    with R at most the free bore and alpha = theta / n, Eq. 5), the first and last links
    tapering onto the axis. With no slack this is follow-the-leader. One backward pass
    from the base makes it an exact configuration within the limits.
    """
    n = arm.n_modules
    _, s_tip, _ = pipe.closest_point(p_target)
    # the base's place along the path: its distance before the mouth along the axis
    s_base = float(np.dot(-pipe.entry_point, pipe.entry_normal))
    s_base = min(0.0, s_base) if s_base > -1e9 else 0.0
    path = max(s_tip - s_base, 1e-6)
    scale = min(1.0, path / float(np.sum(a)))
    advance = a * scale
    chord = np.sqrt(np.maximum(a**2 - advance**2, 0.0))
    free = pipe.radius - float(np.max(arm.link_radii)) - margin
    # the thinnest prism that takes up the slack at a quarter turn per link, so the arm
    # keeps room to move inside the bore; at most most of the free bore
    inner = chord[1:-2]
    need = float(np.max(inner)) if inner.size else 0.0
    radius = max(0.0, min(0.8 * free, need / (2.0 * np.sin(0.5 * WINDING_STEP))))
    rho = np.full(n + 1, radius)
    rho[0] = rho[-1] = rho[-2] = 0.0
    # the azimuth step that makes each interior chord (both ends on the helix) fit
    if radius > 0 and inner.size:
        alpha = 2.0 * np.arcsin(np.clip(need / (2.0 * radius), 0.0, 1.0))
    else:
        alpha = 0.0
    alpha *= sign
    s_i = s_tip - np.concatenate([[0.0], np.cumsum(advance[::-1])])[::-1]
    P = np.empty((n + 1, 3))
    y_hint = np.array([0.0, 0.0, 1.0])
    for i in range(n + 1):
        c, t = _path_point(pipe, s_i[i])
        e1 = y_hint - np.dot(y_hint, t) * t
        if np.linalg.norm(e1) < 1e-6:
            e1 = np.array([0.0, 1.0, 0.0]) - t[1] * t
        e1 /= np.linalg.norm(e1)
        y_hint = e1  # carried along the path: no twist from one joint to the next
        e2 = np.cross(t, e1)
        P[i] = c + rho[i] * (np.cos(i * alpha) * e1 + np.sin(i * alpha) * e2)
    P[n] = p_target
    q = np.empty(2 * n)
    R = np.empty((3, 3))
    backward_reach(P, a, lo, hi, q, R, cons, np.empty((6, 3)), np.empty((3, 3, 3)))
    return q
