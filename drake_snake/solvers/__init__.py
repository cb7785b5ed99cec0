"""The solver API over numpy arrays (no Drake): Solver, solve, IkResult, Status, options.

``Solver`` is built once, ``solver.solve(X_BT) -> IkResult`` per target; :func:`solve`
is the one-shot convenience.

The modules follow the paper (see docs/ARCHITECTURE.md): types (problem and result),
options (per method), kinematics (§2.1), reaching (Alg. 1), pointing (Alg. 2),
virtual_arm (§3.2), scfabrik (Alg. 3), limits (§4.1), constraints (§4.2), refine (our
local refinement), solver (the Solver object), baselines/ (the methods compared).
"""

from drake_snake.solvers.kinematics import orientation_error
from drake_snake.solvers.options import (
    DlsOptions,
    DrakeIkLeanOptions,
    DrakeIkOptions,
    FabrikOptions,
    ImprovedOptions,
    ScfabrikOptions,
    TwoLayerOptions,
)
from drake_snake.solvers.solver import METHODS, Solver, solve, solver_for
from drake_snake.solvers.types import (
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_TOL_ORIENTATION,
    DEFAULT_TOL_POSITION,
    MODES,
    IkResult,
    MethodOutput,
    Obstacles,
    Problem,
    Status,
)

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_TOL_ORIENTATION",
    "DEFAULT_TOL_POSITION",
    "METHODS",
    "MODES",
    "DlsOptions",
    "DrakeIkLeanOptions",
    "DrakeIkOptions",
    "FabrikOptions",
    "IkResult",
    "ImprovedOptions",
    "MethodOutput",
    "Obstacles",
    "Problem",
    "ScfabrikOptions",
    "Solver",
    "Status",
    "TwoLayerOptions",
    "orientation_error",
    "solve",
    "solver_for",
]
