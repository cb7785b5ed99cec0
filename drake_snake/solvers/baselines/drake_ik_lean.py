"""§1, Table I: Drake InverseKinematics + SNOPT as a Drake user writes it, built once.

One program per arm, mode and tolerance (:func:`program_for`, cached by the arm's
parameters): ``InverseKinematics`` on the arm's plant (:func:`drake_ik.arm_plant`,
base welded at the origin, so the program is posed in B), the joint limits as bounds,
a position constraint on the tool origin, and for pose an ``OrientationConstraint``
(for pointing an ``AngleBetweenVectorsConstraint`` on the tool x axis) within half the
orientation tolerance. No cost: a feasibility program. Per solve the position
constraint's bounds are set to the target (``set_bounds``); the orientation and angle
constraints take their target frame at construction and have no setter, so that one
binding is removed and added again. One SNOPT solve from q0 (the straight arm, with
the small bend every solver here adds to it, when cold).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions

from drake_snake.solvers.baselines.drake_ik import _key as _arm_key
from drake_snake.solvers.baselines.drake_ik import arm_plant
from drake_snake.solvers.kinematics import as_c, bend_straight
from drake_snake.solvers.types import MethodOutput, Problem

if TYPE_CHECKING:
    from drake_snake.arm import SnakeArm
    from drake_snake.solvers.options import DrakeIkLeanOptions

__all__ = ["LeanProgram", "program_for", "solve_drake_ik_lean"]

#: the orientation / angle bound as a fraction of the Problem's tolerance, leaving
#: room for the solver's own feasibility tolerance
TOLERANCE_FRACTION = 0.5
#: the tool's x axis, the pointing axis
X_AXIS = np.array([1.0, 0.0, 0.0])


class LeanProgram:
    """The InverseKinematics program of one arm and mode, built once; :meth:`solve`
    updates the target and runs one SNOPT solve."""

    def __init__(
        self, arm: SnakeArm, mode: str, tol_orientation: float, options: DrakeIkLeanOptions
    ) -> None:
        if not SnoptSolver().available():
            raise RuntimeError("SNOPT is not available in this pydrake build")
        self.arm = arm
        self.mode = mode
        self.ap = ap = arm_plant(arm)
        self.ik = ik = InverseKinematics(ap.plant, with_joint_limits=True)
        self.world = ap.plant.world_frame()
        zero = np.zeros(3)
        self.position = ik.AddPositionConstraint(ap.tool, zero, self.world, zero, zero)
        self.angle_bound = TOLERANCE_FRACTION * float(tol_orientation)
        self.orientation = None
        self.prog = ik.prog()
        self.q = ik.q()
        self.solver = SnoptSolver()
        self.options = SolverOptions()
        sid = self.solver.solver_id()
        self.options.SetOption(sid, "Major step limit", float(options.major_step_limit))
        self.options.SetOption(
            sid, "Major feasibility tolerance", float(options.major_feasibility_tolerance)
        )

    def set_target(self, X_BT: np.ndarray) -> None:
        """Point the program at the target pose X_BT (4x4, in B)."""
        p = np.ascontiguousarray(X_BT[:3, 3])
        self.position.evaluator().set_bounds(p, p)
        if self.mode == "position":
            return
        if self.orientation is not None:
            self.prog.RemoveConstraint(self.orientation)
        R = X_BT[:3, :3]
        if self.mode == "pose":
            self.orientation = self.ik.AddOrientationConstraint(
                self.world, RotationMatrix(R), self.ap.tool, RotationMatrix(), self.angle_bound
            )
        else:
            self.orientation = self.ik.AddAngleBetweenVectorsConstraint(
                self.world, R[:, 0].copy(), self.ap.tool, X_AXIS, 0.0, self.angle_bound
            )

    def solve(self, X_BT: np.ndarray, q_start: np.ndarray) -> np.ndarray | None:
        """One SNOPT solve toward X_BT from q_start; q within the limits, or None when
        SNOPT hands back no finite q."""
        self.set_target(X_BT)
        ap = self.ap
        self.prog.SetInitialGuess(self.q, ap.to_plant(q_start))
        result = self.solver.Solve(self.prog, None, self.options)
        q = ap.from_plant(result.GetSolution(self.q))
        if not np.all(np.isfinite(q)):
            return None
        return np.clip(q, self.arm.q_lower, self.arm.q_upper)


def _key(
    arm: SnakeArm, mode: str, tol_orientation: float, options: DrakeIkLeanOptions
) -> tuple[Any, ...]:
    """The program cache's key: the plant cache's arm key, then the program's settings."""
    return (*_arm_key(arm), mode, float(tol_orientation), options)


#: the program cache: (arm parameters, mode, tolerance, options) -> LeanProgram, a
#: few entries (oldest dropped first)
_programs: dict = {}
MAX_CACHED_PROGRAMS = 16


def program_for(
    arm: SnakeArm, mode: str, tol_orientation: float, options: DrakeIkLeanOptions
) -> LeanProgram:
    """The cached :class:`LeanProgram` of ``arm`` (keyed by its parameters) and mode."""
    key = _key(arm, mode, tol_orientation, options)
    prog = _programs.get(key)
    if prog is None:
        if len(_programs) >= MAX_CACHED_PROGRAMS:
            _programs.pop(next(iter(_programs)))
        prog = _programs[key] = LeanProgram(arm, mode, tol_orientation, options)
    return prog


def solve_drake_ik_lean(problem: Problem) -> MethodOutput:
    """Drake ``InverseKinematics`` + SNOPT, one feasibility solve on a program built
    once per arm and mode.

    Options: :class:`drake_snake.solvers.DrakeIkLeanOptions`. ``iterations`` is 1 (the
    one program solved; SNOPT's details expose no iteration count). The Problem's pipe
    and obstacles are ignored; ``finish`` reports OBSTRUCTED when the result violates
    them.
    """
    arm = problem.arm
    lean = program_for(arm, problem.mode, problem.tol_orientation, problem.options)
    # the exactly straight arm is a kinematic singularity (the tip cannot move along the
    # arm to first order): the same small bend as every solver here
    q_start = bend_straight(as_c(problem.q0), as_c(arm.q_lower), as_c(arm.q_upper))
    q = lean.solve(problem.X_BT, q_start)
    return MethodOutput(q=q_start if q is None else q, iterations=1)
