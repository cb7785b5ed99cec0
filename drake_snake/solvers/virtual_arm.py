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
from drake_snake.solvers.refine import refine

#: geometric sweeps per attempt before the local refinement takes over
GEOMETRIC_ITERATIONS = 15
#: refinement steps per attempt
REFINE_ITERATIONS = 40
#: the pointing steps tried in turn: the smooth position-only shape first, then
#: the whole-frame rotation and the Alg. 2 pointing rotation as alternative shapes
ATTEMPTS = {
    "position": (POINT_NONE,),
    "pointing": (POINT_NONE, POINT_ROTATE, POINT_FRAME),
    "pose": (POINT_NONE, POINT_FRAME, POINT_ROTATE),
}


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
        geo = min(budget - used, GEOMETRIC_ITERATIONS)
        it, e_p, e_o = reach_loop(q, a, lo, hi, target, R_t, pointing, orient, cons, geo, tol_p, tol_o)
        used += it
        if (e_p > tol_p or e_o > tol_o) and used < budget:
            it, e_p, e_o = refine(
                q, a, lo, hi, target, R_t, orient, min(budget - used, REFINE_ITERATIONS), tol_p, tol_o
            )
            used += it
        score = max(e_p / tol_p, e_o / tol_o)
        if score < best_score:
            best_q, best_score = q, score
        if score <= 1.0:
            break
    return MethodOutput(q=best_q, iterations=max(used, 1), status=reach_status(problem))
