"""Alg. 2 (§3.1): the improved FABRIK, position and pointing in one layer."""

from __future__ import annotations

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


def solve_improved(problem):
    """The paper's geometric iteration alone, method "improved": position (Alg. 1),
    pointing (Alg. 2, the rotation of Fig. 4(b)), pose with the whole-frame rotation,
    with limits (§4.1) and environment; no local refinement. Shape2angle happens in
    the backward pass, which records each joint's yaw and pitch exactly as
    SnakeArm.angles_from_points decomposes the link directions."""
    q, a, lo, hi, target, R_t, cons = kernel_args(problem)
    default = {"position": POINT_NONE, "pointing": POINT_ROTATE, "pose": POINT_FRAME}[problem.mode]
    pointing = problem.options.get("pointing", default)
    it, _, _ = reach_loop(
        q, a, lo, hi, target, R_t, pointing, ORIENT[problem.mode], cons,
        problem.max_iterations, problem.tol_position, problem.tol_orientation,
    )  # fmt: skip
    return MethodOutput(q=q, iterations=it, status=reach_status(problem))
