"""SCFABRIK (§3, Alg. 3): the full solver, position, pointing and pose with end roll."""

from __future__ import annotations

import numpy as np

from drake_snake.solvers import MethodOutput, Status, measured_clearance
from drake_snake.solvers._jit import jit
from drake_snake.solvers.fabrik import (
    ORIENT,
    POINT_FRAME,
    POINT_NONE,
    POINT_ROTATE,
    backward_reach,
    kernel_args,
    reach_loop,
    reach_status,
)
from drake_snake.solvers.refine import VIOLATION_TOL, config_violation, refine, straighten
from drake_snake.solvers.winding import winding_search

#: geometric sweeps per attempt before the local refinement takes over
GEOMETRIC_ITERATIONS = 6
#: refinement steps per attempt
REFINE_ITERATIONS = 40
#: null-space pull towards the straight arm during refinement (shape control)
SHAPE_GAIN = 0.8
#: at most this many null-space straightening steps after convergence
SHAPE_STEPS = 6
#: an attempt that starts from the arm wound around its virtual arm (Alg. 3)
WINDING = -1
#: warm starts first try the local refinement alone: the smallest change of shape
LOCAL = -2
#: in a pipe, a cold start first winds the arm around the centerline behind the tip
FOLLOW = -3
FOLLOW_OTHER_WAY = -4
#: last resorts: restarts from fixed, spread-out shapes (deterministic, no RNG state)
RESTART_1 = -5
RESTART_2 = -6
#: the shaping steps tried in turn (each attempt ends in refinement): for pose the
#: whole-frame rotation first (it converges most often alone), then the smooth
#: position-only shape, the Alg. 2 pointing rotation, and the virtual-arm winding
ATTEMPTS = {
    "position": (POINT_NONE,),
    "pointing": (POINT_NONE, POINT_ROTATE, POINT_FRAME),
    "pose": (POINT_FRAME, POINT_NONE, POINT_ROTATE, WINDING, RESTART_1, RESTART_2),
}
#: the winding search of §3.2: theta step and range (rad), prism radius (m)
WINDING_STEP = np.radians(90.0)
WINDING_MAX = np.radians(720.0)
WINDING_RADIUS = 0.07


@jit
def shape_and_refine(
    q, qref, a, lo, hi, target, R_t, pointing, orient, cons, geo, budget,
    tol_p, tol_o, shape_steps, shape_gain, constrained,
):  # fmt: skip
    """One attempt in one compiled call: the geometric shaping sweeps, the local
    refinement when the task (or, in an environment, the free space) is not met yet,
    and the null-space straightening once converged. q is updated in place.
    Returns (iterations, position error, orientation error)."""
    used, e_p, e_o = reach_loop(
        q, a, lo, hi, target, R_t, pointing, orient, cons, geo, tol_p, tol_o
    )
    viol = config_violation(q, a, cons) if constrained else 0.0
    if (e_p > tol_p or e_o > tol_o or viol > VIOLATION_TOL) and used < budget:
        n_ref = min(budget - used, REFINE_ITERATIONS)
        it, e_p, e_o = refine(q, a, lo, hi, target, R_t, orient, n_ref, tol_p, tol_o, 0.0, cons)
        used += it
    if e_p <= tol_p and e_o <= tol_o and shape_steps > 0:
        used += straighten(
            q, qref, a, lo, hi, target, R_t, orient, shape_steps, shape_gain, tol_p, tol_o, cons
        )
    return used, e_p, e_o


def solve_scfabrik(problem):
    """Position, pointing or pose: geometric shaping passes, then local refinement.

    Each attempt shapes the arm with the reaching passes (a pointing step of
    ATTEMPTS, the virtual-arm winding, in a pipe the arm wound around the centerline),
    refines locally, and straightens the converged shape in the null space; the
    attempts run in turn until one converges (and, with an environment, is clear) or
    the iteration budget is spent, and the best is returned.

    Options (keyword arguments of :func:`drake_snake.solve`): ``local_only`` (only the
    local refinement from q0: the tracking step), ``prefer_continuity`` (try every
    attempt, keep the converged answer nearest q0), ``best_shape`` (cold starts: try
    every attempt, keep the straightest; default on in a pipe), ``attempts`` (override
    the list), ``shape_steps`` / ``shape_gain`` (null-space straightening),
    ``geometric_iterations``, ``winding_radius`` (prism radius, m), ``pipe_attempts``,
    ``winding`` (default True; False leaves out the virtual-arm winding attempt).
    """
    q0, a, lo, hi, target, R_t, cons = kernel_args(problem)
    # shape control pulls towards the straight arm, or, when warm-started, towards the
    # start (continuity along a path)
    warm = bool(np.any(problem.q0 != 0.0))
    straighten_warm = problem.options.get("straighten_warm", 0.0)
    if warm:
        # a little of the straight arm mixed into the previous shape: continuity first,
        # but a wound or bent arm relaxes over a path instead of staying wound
        qref = np.ascontiguousarray((1.0 - straighten_warm) * problem.q0)
    else:
        qref = np.zeros_like(q0)
    mode = problem.mode
    orient = ORIENT[mode]
    tol_p, tol_o = problem.tol_position, problem.tol_orientation
    budget = problem.max_iterations
    shape_steps = problem.options.get("shape_steps", SHAPE_STEPS)
    shape_gain = problem.options.get("shape_gain", SHAPE_GAIN)
    # tracking's last resort: try every attempt, keep the converged one nearest q0
    continuity = bool(problem.options.get("prefer_continuity", False)) and warm
    # a cold start in a pipe tries every attempt and keeps the straightest converged
    # shape (the slack can be taken up by winding or by bending; the solver cannot tell
    # in advance which is gentler)
    best_shape = not warm and problem.options.get("best_shape", problem.pipe is not None)
    radius = problem.options.get("winding_radius", winding_radius(problem))
    used = 0
    # with an environment, the best configuration that stays clear wins over any
    # that does not (a clear start counts): an obstructed target still gets a clear q
    constrained = problem.pipe is not None or problem.obstacles is not None
    best = {True: (None, np.inf), False: (None, np.inf)}
    clearances = {}
    if problem.options.get("local_only", False):
        attempts = (LOCAL,)
    else:
        pipe_first = problem.options.get("pipe_attempts", (FOLLOW, FOLLOW_OTHER_WAY))
        in_pipe = tuple(pipe_first) if problem.pipe is not None else ()
        first = ((LOCAL,) if warm else ()) + in_pipe
        attempts = problem.options.get("attempts", first + ATTEMPTS[mode])
    if not problem.options.get("winding", True):
        attempts = tuple(a for a in attempts if a != WINDING)
    if reach_status(problem) is Status.UNREACHABLE:
        attempts = attempts[:1]  # beyond reach: the first attempt's stretch is the best effort
    for attempt in attempts:
        if used >= budget:
            break
        q = q0.copy()
        pointing = attempt
        geo = min(budget - used, problem.options.get("geometric_iterations", GEOMETRIC_ITERATIONS))
        if attempt == LOCAL:
            pointing, geo = POINT_NONE, 0
        elif attempt in (FOLLOW, FOLLOW_OTHER_WAY):
            q = centerline_start(problem, a, lo, hi, cons, 1.0 if attempt == FOLLOW else -1.0)
            pointing = POINT_NONE
        elif attempt in (RESTART_1, RESTART_2):
            k = np.arange(q0.size)
            phase = 1.3 if attempt == RESTART_1 else 2.9
            q = np.ascontiguousarray(np.clip(0.5 * hi * np.sin(phase * (k + 1)), lo, hi))
            pointing = POINT_FRAME
        elif attempt == WINDING:
            qw, _, _, evals = winding_search(
                WINDING_STEP, WINDING_MAX, radius, q0, a, lo, hi, target, R_t, cons
            )
            q = qw if qw is not None else q
            used += evals
            pointing = POINT_NONE
        it, e_p, e_o = shape_and_refine(
            q, qref, a, lo, hi, target, R_t, pointing, orient, cons, geo, budget - used,
            tol_p, tol_o, shape_steps, shape_gain, constrained,
        )  # fmt: skip
        used += it
        # the task error decides convergence; the exact clearance below decides "clear"
        score = max(e_p / tol_p, e_o / tol_o)
        clear = True
        if constrained:
            c = clearances[id(q)] = measured_clearance(problem, q)
            clear = c >= problem.clearance_margin - 1e-9
        if continuity and score <= 1.0:
            # among converged answers, the one that moves the joints least wins
            score = 1e-3 * (1.0 + float(np.max(np.abs(q - problem.q0))))
        elif best_shape and score <= 1.0:
            score = 1e-3 * (1.0 + float(np.dot(q, q)))
        if score < best[clear][1]:
            best[clear] = (q, score)
        if score <= 1.0 and clear and not (continuity or best_shape):
            break
    if best[True][0] is None and best[True][1] == np.inf and constrained:
        # no attempt stayed clear: fall back on the start if it is clear
        c = measured_clearance(problem, problem.q0)
        if c >= problem.clearance_margin - 1e-9:
            best[True] = (problem.q0.copy(), np.inf)
            clearances[id(best[True][0])] = c
    if best[True][0] is not None:
        best_q = best[True][0]
        status = reach_status(problem)
        if constrained and best[True][1] > 1.0 and best[False][1] <= 1.0:
            status = Status.OBSTRUCTED  # met only by configurations that cut the wall
    else:
        best_q = best[False][0] if best[False][0] is not None else q0
        status = reach_status(problem)
    return MethodOutput(
        q=best_q, iterations=max(used, 1), status=status, clearance=clearances.get(id(best_q))
    )


def _path_point(pipe, s):
    """Centerline point and tangent at arc length s, continued straight out of the mouth."""
    if s >= 0.0:
        return pipe.point_at(min(s, pipe.length))
    return pipe.entry_point + s * pipe.entry_normal, pipe.entry_normal.copy()


def centerline_start(problem, a, lo, hi, cons, sign=1.0):
    """§3.2 with the pipe as the prism: the arm wound around the centerline behind the tip.

    The base's distance along the path to the tool is shorter than the arm; the
    difference (the slack) is taken up by winding the arm in a helix around the
    centerline: each link advances a' along it (Eq. 4: a'^2 = a^2 - (2 R sin(alpha/2))^2,
    with R at most the free bore and alpha = theta / n, Eq. 5), the first and last links
    tapering onto the axis. With no slack this is follow-the-leader. One backward pass
    from the base makes it an exact configuration within the limits.
    """
    pipe = problem.pipe
    n = problem.arm.n_modules
    c_tip, s_tip, _ = pipe.closest_point(problem.p_target)
    # the base's place along the path: its distance before the mouth along the axis
    s_base = float(np.dot(-pipe.entry_point, pipe.entry_normal))
    s_base = min(0.0, s_base) if s_base > -1e9 else 0.0
    path = max(s_tip - s_base, 1e-6)
    scale = min(1.0, path / float(np.sum(a)))
    advance = a * scale
    chord = np.sqrt(np.maximum(a**2 - advance**2, 0.0))
    free = pipe.radius - float(np.max(problem.arm.link_radii)) - problem.clearance_margin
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
    P[n] = problem.p_target
    q = np.empty(2 * n)
    R = np.empty((3, 3))
    backward_reach(
        np.ascontiguousarray(P), a, lo, hi, q, R, cons, np.empty((6, 3)), np.empty((3, 3, 3))
    )
    return q


def winding_radius(problem):
    """§3.2: the prism is chosen clear of the environment, so in a pipe its radius is
    at most half the free bore; in free space WINDING_RADIUS."""
    if problem.pipe is None:
        return WINDING_RADIUS
    free = problem.pipe.radius - float(np.max(problem.arm.link_radii)) - problem.clearance_margin
    return float(min(WINDING_RADIUS, 0.5 * max(free, 0.0)))
