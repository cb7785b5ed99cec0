"""Alg. 2 (§3.1): the improved FABRIK, position and pointing in one layer."""

from __future__ import annotations

from drake_snake.solvers import MethodOutput
from drake_snake.solvers.fabrik import (
    ORIENT,
    POINT_NONE,
    POINT_ROTATE,
    kernel_args,
    reach_loop,
    reach_status,
)


def solve_improved(problem):
    """Position (Alg. 1) or position + pointing (Alg. 2) with limits and environment."""
    q, a, lo, hi, target, R_t, cons = kernel_args(problem)
    pointing = problem.options.get(
        "pointing", POINT_NONE if problem.mode == "position" else POINT_ROTATE
    )
    it, _, _ = reach_loop(
        q, a, lo, hi, target, R_t, pointing, ORIENT[problem.mode], cons,
        problem.max_iterations, problem.tol_position, problem.tol_orientation,
    )  # fmt: skip
    return MethodOutput(q=q, iterations=it, status=reach_status(problem))
