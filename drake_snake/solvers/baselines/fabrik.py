"""§2.2: traditional FABRIK (for pointing, the last link aligned directly, as §5.1 says)."""

from __future__ import annotations

from drake_snake.solvers.kinematics import ORIENT
from drake_snake.solvers.pointing import POINT_ALIGN, POINT_NONE
from drake_snake.solvers.reaching import reach_loop
from drake_snake.solvers.types import MethodOutput, Problem

__all__ = ["solve_fabrik"]


def solve_fabrik(problem: Problem) -> MethodOutput:
    """The traditional FABRIK baseline: the shared reaching passes (Alg. 1, with the
    §4.1 limits and §4.2 environment), the last link aligned directly for pointing."""
    q, a, lo, hi, target, R_t, cons = problem.kernel_args()
    pointing = POINT_NONE if problem.mode == "position" else POINT_ALIGN
    it, _, _ = reach_loop(
        q, a, lo, hi, target, R_t, pointing, ORIENT[problem.mode], cons,
        problem.max_iterations, problem.tol_position, problem.tol_orientation,
    )  # fmt: skip
    return MethodOutput(q=q, iterations=it, status=problem.reach_status())
