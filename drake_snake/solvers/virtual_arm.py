"""SCFABRIK (§3, Alg. 3): the full solver, position, pointing and pose with end roll."""

from __future__ import annotations

import numpy as np

from drake_snake.solvers import MethodOutput
from drake_snake.solvers.fabrik import (
    ORIENT,
    POINT_FRAME,
    POINT_NONE,
    POINT_ROTATE,
    kernel_args,
    reach_loop,
    reach_status,
)
from drake_snake.solvers.refine import refine, straighten
from drake_snake.solvers.winding import winding_search

#: geometric sweeps per attempt before the local refinement takes over
GEOMETRIC_ITERATIONS = 15
#: refinement steps per attempt
REFINE_ITERATIONS = 40
#: null-space pull towards the straight arm during refinement (shape control)
SHAPE_GAIN = 0.5
#: at most this many null-space straightening steps after convergence
SHAPE_STEPS = 6
#: an attempt that starts from the arm wound around its virtual arm (Alg. 3)
WINDING = -1
#: the pointing steps tried in turn: the smooth position-only shape first, then
#: the whole-frame rotation and the Alg. 2 pointing rotation as alternative shapes
ATTEMPTS = {
    "position": (POINT_NONE,),
    "pointing": (POINT_NONE, POINT_ROTATE, POINT_FRAME),
    "pose": (POINT_NONE, WINDING, POINT_FRAME, POINT_ROTATE),
}
#: the winding search of §3.2: theta step and range (rad), prism radius (m)
WINDING_STEP = np.radians(90.0)
WINDING_MAX = np.radians(720.0)
WINDING_RADIUS = 0.07


def solve_scfabrik(problem):
    q0, a, lo, hi, target, R_t, cons = kernel_args(problem)
    mode = problem.mode
    orient = ORIENT[mode]
    tol_p, tol_o = problem.tol_position, problem.tol_orientation
    budget = problem.max_iterations
    best_q, best_score, used = q0.copy(), np.inf, 0
    for pointing in problem.options.get("attempts", ATTEMPTS[mode]):
        if used >= budget:
            break
        q = q0.copy()
        if pointing == WINDING:
            qw, _, _, evals = winding_search(
                WINDING_STEP, WINDING_MAX, problem.options.get("winding_radius", WINDING_RADIUS),
                q0, a, lo, hi, target, R_t, cons,
            )  # fmt: skip
            q = qw if qw is not None else q
            used += evals
            pointing = POINT_NONE
        geo = min(budget - used, GEOMETRIC_ITERATIONS)
        it, e_p, e_o = reach_loop(
            q, a, lo, hi, target, R_t, pointing, orient, cons, geo, tol_p, tol_o
        )
        used += it
        if (e_p > tol_p or e_o > tol_o) and used < budget:
            it, e_p, e_o = refine(
                q,
                a,
                lo,
                hi,
                target,
                R_t,
                orient,
                min(budget - used, REFINE_ITERATIONS),
                tol_p,
                tol_o,
                0.0,
            )
            used += it
        score = max(e_p / tol_p, e_o / tol_o)
        steps = problem.options.get("shape_steps", SHAPE_STEPS)
        if score <= 1.0 and steps > 0:
            used += straighten(q, a, lo, hi, target, R_t, orient, steps, SHAPE_GAIN, tol_p, tol_o)
        if score < best_score:
            best_q, best_score = q, score
        if score <= 1.0:
            break
    return MethodOutput(q=best_q, iterations=max(used, 1), status=reach_status(problem))
