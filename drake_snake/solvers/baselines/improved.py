"""Alg. 2 (§3.1): the paper's improved FABRIK iteration alone, without our refinement."""

from __future__ import annotations

from drake_snake.solvers.kinematics import ORIENT
from drake_snake.solvers.pointing import POINT_FRAME, POINT_NONE, POINT_ROTATE
from drake_snake.solvers.reaching import reach_loop
from drake_snake.solvers.types import MethodOutput, Problem

__all__ = ["solve_improved"]

#: the pointing step per mode: none (Alg. 1), the Alg. 2 rotation about the tip, and
#: for the pose its extension to the whole tool frame
POINTING = {"position": POINT_NONE, "pointing": POINT_ROTATE, "pose": POINT_FRAME}


def solve_improved(problem: Problem) -> MethodOutput:
    """Method "improved": the reaching passes with the pointing step of POINTING, the
    limits of §4.1 and the environment of §4.2, iterated to the tolerance or the cap.
    Shape2angle happens in the backward pass, which records each joint's yaw and pitch
    exactly as SnakeArm.angles_from_points decomposes the link directions."""
    q, a, lo, hi, target, R_t, cons = problem.kernel_args()
    it, _, _ = reach_loop(
        q, a, lo, hi, target, R_t, POINTING[problem.mode], ORIENT[problem.mode], cons,
        problem.max_iterations, problem.tol_position, problem.tol_orientation,
    )  # fmt: skip
    return MethodOutput(q=q, iterations=it, status=problem.reach_status())
