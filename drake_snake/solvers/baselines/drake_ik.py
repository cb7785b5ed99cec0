"""§1, Table I: the nonlinear-programming baseline, Drake InverseKinematics + SNOPT/IPOPT.

With drake_ik_lean.py, the solver modules that import Drake. The arm's MultibodyPlant comes from the
project's SDF generator (:func:`drake_snake.model.add_arm`) with its base welded at
the origin, so the program is posed in the arm's base frame B like every other
method; plants are cached per arm, the MathematicalProgram is built per solve.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

from drake_snake.arm import SnakeArm
from drake_snake.model import add_arm, joint_names
from drake_snake.solvers.kinematics import as_c, bend_straight, orientation_error
from drake_snake.solvers.options import DRAKE_IK_FORMULATIONS as FORMULATIONS
from drake_snake.solvers.types import MethodOutput, Problem

__all__ = [
    "FORMULATIONS",
    "SNOPT_OPTIONS",
    "arm_plant",
    "solve_drake_ik_ipopt",
    "solve_drake_ik_snopt",
]

#: FORMULATIONS (options.py): "constraint": the target as constraints (position
#: equality, orientation or pointing angle within a fraction of the tolerance); "cost":
#: the target as costs (position cost + orientation / angle-between-vectors cost);
#: "points": position equality plus the orientation as position constraints on points
#: fixed in the tool frame, expressed in the target frame (well conditioned, unlike a
#: trace bound). "a+b" solves a, then b warm-started from a's result. The default
#: ("cost+points", DrakeIkOptions) succeeded most on random reachable targets
#: (benchmarks/baselines_quick.py --formulations).
# DrakeIkOptions.regularization (1/rad^2) weighs the quadratic cost pulling q toward
# the start, which resolves the redundancy; small against the target costs so that it
# cannot hold the tip off. presolve_regularization is the same weight in the first
# phase of a two-phase formulation ("cost+points"): strong, so the cost phase is well
# conditioned and lands near q0, away from the limits; the constraint phase then
# removes its bias (measured on random pose targets: IPOPT's median solve drops from
# ~1.4 s to ~85 ms, SNOPT's halves).
#: weights of the target costs in the "cost" formulation (1/m^2 and dimensionless)
POSITION_COST = 1e4
ORIENTATION_COST = 1e2
#: constraint bounds as a fraction of the Problem's tolerance, leaving room for the
#: solver's own feasibility tolerance
TOLERANCE_FRACTION = 0.5
#: SNOPT's defaults let the first quasi-Newton step (identity Hessian, steep cost)
#: jump ~2 rad into a corner of the joint box, where it stalls with the tip far off;
#: a 0.2 step limit lifts pose success on random targets from ~94% to ~99.5%
SNOPT_OPTIONS = {"Major step limit": 0.2}


class ArmPlant:
    """A finalized MultibodyPlant of one arm, its tool frame, and the q permutation."""

    def __init__(self, arm: SnakeArm) -> None:
        plant = MultibodyPlant(time_step=0.0)
        # the base is welded at the origin: the IK is posed in B, whatever arm.X_WB is
        arm_B = SnakeArm(arm.n_modules, arm.link_lengths, arm.link_radii, arm.q_lower, arm.q_upper)
        instance = add_arm(plant, arm_B)
        plant.Finalize()
        self.plant = plant
        self.tool = plant.GetFrameByName("tool", instance)
        # plant position index of SnakeArm's joint i (they coincide today, but the
        # plant's ordering is Drake's business, so do not rely on it)
        self.index = np.array(
            [plant.GetJointByName(name, instance).position_start() for name in joint_names(arm)]
        )
        if plant.num_positions() != arm.nq or sorted(self.index) != list(range(arm.nq)):
            raise RuntimeError("the arm plant's positions do not match SnakeArm's joints")

    def to_plant(self, q: ArrayLike) -> np.ndarray:
        q_plant = np.empty(len(self.index))
        q_plant[self.index] = q
        return q_plant

    def from_plant(self, q_plant: ArrayLike) -> np.ndarray:
        return np.asarray(q_plant, dtype=float)[self.index]

    def X_BT(self, q: ArrayLike, context: Any = None) -> np.ndarray:
        """Tool pose (4x4) in B by the plant's kinematics, for checks against SnakeArm.fk."""
        context = self.plant.CreateDefaultContext() if context is None else context
        self.plant.SetPositions(context, self.to_plant(q))
        return self.tool.CalcPoseInWorld(context).GetAsMatrix4()


def _key(arm: SnakeArm) -> tuple[Any, ...]:
    """The plant cache's key: the arm parameters a plant is built from."""
    return (
        arm.n_modules,
        arm.link_lengths.tobytes(),
        arm.link_radii.tobytes(),
        arm.q_lower.tobytes(),
        arm.q_upper.tobytes(),
    )


#: the plant cache: arm parameters -> ArmPlant, a few entries (oldest dropped first)
_plants = {}
MAX_CACHED_PLANTS = 16


def arm_plant(arm: SnakeArm) -> ArmPlant:
    """The cached :class:`ArmPlant` of ``arm`` (keyed by its parameters, not identity)."""
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    key = _key(arm)
    if key not in _plants:
        if len(_plants) >= MAX_CACHED_PLANTS:
            _plants.pop(next(iter(_plants)))
        _plants[key] = ArmPlant(arm)
    return _plants[key]


def _start(problem: Problem) -> np.ndarray:
    # the straight arm is a singular point of the orientation constraints
    return bend_straight(as_c(problem.q0), as_c(problem.arm.q_lower), as_c(problem.arm.q_upper))


def _add_target(ik: InverseKinematics, ap: ArmPlant, problem: Problem, formulation: str) -> None:
    """Add the position and orientation terms of the target in the chosen formulation."""
    world = ap.plant.world_frame()
    p = problem.p_target
    R_t = problem.X_BT[:3, :3]
    zero = np.zeros(3)
    if formulation == "constraint":
        ik.AddPositionConstraint(ap.tool, zero, world, p, p)
        bound = TOLERANCE_FRACTION * problem.tol_orientation
        if problem.mode == "pose":
            R = RotationMatrix(R_t)
            ik.AddOrientationConstraint(world, R, ap.tool, RotationMatrix(), bound)
        elif problem.mode == "pointing":
            x = np.array([1.0, 0.0, 0.0])
            ik.AddAngleBetweenVectorsConstraint(world, R_t[:, 0], ap.tool, x, 0.0, bound)
    elif formulation == "points":
        ik.AddPositionConstraint(ap.tool, zero, world, p, p)
        if problem.mode == "position":
            return
        # tool-fixed points d*x_T (and d*y_T) seen from the target frame A: x_T along
        # x_A needs their y, z to vanish, the roll needs d*y_T's z to vanish; the other
        # coordinates are left free (bounded loosely), so no constraint is redundant
        d = float(np.mean(problem.arm.link_lengths))
        X_WA = RigidTransform(RotationMatrix(R_t), p)
        loose = 2.0 * d
        ik.AddPositionConstraint(
            ap.tool, [d, 0.0, 0.0], world, X_WA, [0.0, 0.0, 0.0], [loose, 0.0, 0.0]
        )
        if problem.mode == "pose":
            ik.AddPositionConstraint(
                ap.tool, [0.0, d, 0.0], world, X_WA, [-loose, 0.0, 0.0], [loose, loose, 0.0]
            )
    else:
        ik.AddPositionCost(world, p, ap.tool, zero, POSITION_COST * np.eye(3))
        if problem.mode == "pose":
            R = RotationMatrix(R_t)
            ik.AddOrientationCost(world, R, ap.tool, RotationMatrix(), ORIENTATION_COST)
        elif problem.mode == "pointing":
            x = np.array([1.0, 0.0, 0.0])
            ik.AddAngleBetweenVectorsCost(world, R_t[:, 0], ap.tool, x, ORIENTATION_COST)


def _merit(problem: Problem, q: np.ndarray) -> float:
    """The larger of the position and orientation errors, each over its tolerance."""
    X = problem.arm.fk(q)
    pos = float(np.linalg.norm(X[:3, 3] - problem.p_target))
    ori = orientation_error(problem.mode, X[:3, :3], problem.X_BT[:3, :3])
    return max(pos / problem.tol_position, ori / problem.tol_orientation)


def _solve_once(
    problem: Problem,
    solver: SnoptSolver | IpoptSolver,
    ap: ArmPlant,
    formulation: str,
    q_guess: np.ndarray,
    weight: float,
    options: SolverOptions,
) -> np.ndarray | None:
    ik = InverseKinematics(ap.plant, with_joint_limits=True)
    _add_target(ik, ap, problem, formulation)
    prog = ik.prog()
    q_vars = ik.q()
    if weight > 0.0:
        q_ref = ap.to_plant(problem.q0)
        prog.AddQuadraticErrorCost(weight * np.eye(len(q_ref)), q_ref, q_vars)
    prog.SetInitialGuess(q_vars, ap.to_plant(q_guess))
    result = solver.Solve(prog, None, options)
    q = ap.from_plant(result.GetSolution(q_vars))
    # a failed solve may hand back NaN, or a hair outside the limits (IPOPT relaxes them)
    return np.clip(q, problem.arm.q_lower, problem.arm.q_upper) if np.all(np.isfinite(q)) else None


def _solve(problem: Problem, solver: SnoptSolver | IpoptSolver) -> MethodOutput:
    opts = problem.options
    formulation = opts.formulation
    weight = float(opts.regularization)
    presolve_weight = float(opts.presolve_regularization)
    if not solver.available():
        raise RuntimeError(f"{solver.solver_id().name()} is not available in this pydrake build")
    solver_options = dict(opts.solver_options)
    defaults = SNOPT_OPTIONS if solver.solver_id() == SnoptSolver.id() else {}
    options = SolverOptions()
    for name, value in {**defaults, **solver_options}.items():
        options.SetOption(solver.solver_id(), name, value)
    ap = arm_plant(problem.arm)
    best_q = _start(problem)
    best = _merit(problem, best_q)
    solves = 0
    # a "+" formulation runs its phases in turn, each warm-started from the best so far;
    # the earlier phases pull hard toward q0, which keeps them off the joint limits
    phases = formulation.split("+")
    for i, phase in enumerate(phases):
        if best <= 1.0:
            break
        w = weight if i == len(phases) - 1 else presolve_weight
        q = _solve_once(problem, solver, ap, phase, best_q, w, options)
        solves += 1
        if q is not None and (m := _merit(problem, q)) < best:
            best_q, best = q, m
    return MethodOutput(q=best_q, iterations=solves)


def solve_drake_ik_snopt(problem: Problem) -> MethodOutput:
    """Drake ``InverseKinematics`` solved by SNOPT.

    Options: :class:`drake_snake.solvers.DrakeIkOptions` (solver_options over
    :data:`SNOPT_OPTIONS`).
    ``iterations`` counts the nonlinear programs solved (the solvers' details expose
    no iteration count); 0 when the start already meets the tolerances. The Problem's
    pipe and obstacles are ignored; ``finish`` reports OBSTRUCTED when the result
    violates them.
    """
    return _solve(problem, SnoptSolver())


def solve_drake_ik_ipopt(problem: Problem) -> MethodOutput:
    """Drake ``InverseKinematics`` solved by IPOPT; as :func:`solve_drake_ik_snopt`."""
    return _solve(problem, IpoptSolver())
