"""SCFABRIK (§3, Alg. 3): the full solver, position, pointing and pose with end roll."""

from __future__ import annotations

import numpy as np

from drake_snake.solvers import MethodOutput, Status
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
from drake_snake.solvers.refine import config_violation, refine, straighten
from drake_snake.solvers.winding import winding_search

#: geometric sweeps per attempt before the local refinement takes over
GEOMETRIC_ITERATIONS = 6
#: metres of wall penetration that weigh like one tolerance of task error
VIOLATION_SCALE = 1e-5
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
#: in a pipe, a cold start first lays the arm along the centerline behind the tip
FOLLOW = -3
#: the shaping steps tried in turn (each attempt ends in refinement): for pose the
#: whole-frame rotation first (it converges most often alone), then the smooth
#: position-only shape, the Alg. 2 pointing rotation, and the virtual-arm winding
ATTEMPTS = {
    "position": (POINT_NONE,),
    "pointing": (POINT_NONE, POINT_ROTATE, POINT_FRAME),
    "pose": (POINT_FRAME, POINT_NONE, POINT_ROTATE, WINDING),
}
#: the winding search of §3.2: theta step and range (rad), prism radius (m)
WINDING_STEP = np.radians(90.0)
WINDING_MAX = np.radians(720.0)
WINDING_RADIUS = 0.07


def solve_scfabrik(problem):
    """Position, pointing or pose: geometric shaping passes, then local refinement.

    Each attempt shapes the arm with the reaching passes (a pointing step of
    ATTEMPTS, or the virtual-arm winding), refines locally, and straightens the
    converged shape in the null space; the attempts run in turn until one converges
    or the iteration budget is spent, and the best is returned.
    """
    q0, a, lo, hi, target, R_t, cons = kernel_args(problem)
    # shape control pulls towards the straight arm, or, when warm-started, towards the
    # start (continuity along a path)
    warm = bool(np.any(problem.q0 != 0.0))
    qref = np.ascontiguousarray(problem.q0) if warm else np.zeros_like(q0)
    mode = problem.mode
    orient = ORIENT[mode]
    tol_p, tol_o = problem.tol_position, problem.tol_orientation
    budget = problem.max_iterations
    shape_steps = problem.options.get("shape_steps", SHAPE_STEPS)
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
        first = (LOCAL,) if warm else ((FOLLOW,) if problem.pipe is not None else ())
        attempts = problem.options.get("attempts", first + ATTEMPTS[mode])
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
        elif attempt == FOLLOW:
            q = centerline_start(problem, a, lo, hi, cons)
            pointing = POINT_NONE
        elif attempt == WINDING:
            qw, _, _, evals = winding_search(
                WINDING_STEP, WINDING_MAX, radius, q0, a, lo, hi, target, R_t, cons
            )
            q = qw if qw is not None else q
            used += evals
            pointing = POINT_NONE
        it, e_p, e_o = reach_loop(
            q, a, lo, hi, target, R_t, pointing, orient, cons, geo, tol_p, tol_o
        )
        used += it
        viol = config_violation(q, a, cons)
        if (e_p > tol_p or e_o > tol_o or viol > 0.0) and used < budget:
            n_ref = min(budget - used, REFINE_ITERATIONS)
            it, e_p, e_o = refine(q, a, lo, hi, target, R_t, orient, n_ref, tol_p, tol_o, 0.0, cons)
            used += it
            viol = config_violation(q, a, cons)
        # a configuration inside the wall never counts as converged
        score = max(e_p / tol_p, e_o / tol_o, (1.0 + viol / VIOLATION_SCALE) if viol > 0 else 0)
        if score <= 1.0 and shape_steps > 0:
            used += straighten(
                q,
                qref,
                a,
                lo,
                hi,
                target,
                R_t,
                orient,
                shape_steps,
                problem.options.get("shape_gain", SHAPE_GAIN),
                tol_p,
                tol_o,
                cons,
            )
        clear = True
        if constrained:
            c = clearances[id(q)] = _clearance(problem, q)
            clear = c >= problem.clearance_margin - 1e-9
        if score < best[clear][1]:
            best[clear] = (q, score)
        if score <= 1.0 and clear:
            break
    if best[True][0] is None and best[True][1] == np.inf and constrained:
        # no attempt stayed clear: fall back on the start if it is clear
        c = _clearance(problem, problem.q0)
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


def _clearance(problem, q):
    """Exact minimum clearance of the constrained links (pipe and obstacles)."""
    P = problem.arm.joint_points(q)
    radii = problem.arm.link_radii
    c = np.inf
    if problem.pipe is not None:
        c = problem.pipe.clearance_of_points(P, radii)[1]
    if problem.obstacles is not None and len(problem.obstacles):
        c = min(c, float(np.min(problem.obstacles.signed_distances(P, radii))))
    return float(c)


def centerline_start(problem, a, lo, hi, cons):
    """A pipe-shaped start (follow the leader): joint points stepped back from the tip
    along the centerline by link lengths (and straight out of the mouth), made an
    exact configuration by one backward pass from the base."""
    pipe = problem.pipe
    n = problem.arm.n_modules
    _, s_tip, _ = pipe.closest_point(problem.p_target)
    P = np.empty((n + 1, 3))
    P[n] = problem.p_target
    s = s_tip
    for i in range(n - 1, -1, -1):
        s -= a[i]
        if s >= 0.0:
            P[i] = pipe.point_at(s)[0]
        else:
            P[i] = pipe.entry_point + s * pipe.entry_normal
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
