"""The Solver object: validated once; each solve checks only the target and q0.

See docs/ARCHITECTURE.md ("One solve") for the data flow.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from typing import Any, cast

import numpy as np

from drake_snake._jit import announce_compile, jit
from drake_snake.arm import SnakeArm, check_finite_array
from drake_snake.chain import SerialChain
from drake_snake.pipe import Pipe
from drake_snake.solvers import chain_ik as _chain
from drake_snake.solvers import obstacle_retry as _retry
from drake_snake.solvers import scfabrik as _sc
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.kinematics import ORIENT, as_c
from drake_snake.solvers.options import MethodOptions, ScfabrikOptions, options_for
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
from drake_snake.solvers.virtual_arm import centerline_start, winding_radius

__all__ = ["METHODS", "SOLVERS_PER_ARM", "Solver", "arm_cache", "finish", "solve", "solver_for"]

#: method name -> "module:function"; the baselines are imported on first use, so that
#: only the Drake IK ones pull in Drake
METHODS = {
    "scfabrik": "drake_snake.solvers.scfabrik:scfabrik",
    "fabrik": "drake_snake.solvers.baselines.fabrik:solve_fabrik",
    "improved": "drake_snake.solvers.baselines.improved:solve_improved",
    "two_layer": "drake_snake.solvers.baselines.two_layer:solve_two_layer",
    "dls": "drake_snake.solvers.baselines.dls:solve_dls",
    "drake_ik_snopt": "drake_snake.solvers.baselines.drake_ik:solve_drake_ik_snopt",
    "drake_ik_ipopt": "drake_snake.solvers.baselines.drake_ik:solve_drake_ik_ipopt",
    "drake_ik_lean": "drake_snake.solvers.baselines.drake_ik_lean:solve_drake_ik_lean",
}

#: the methods that serve a SerialChain (the others are written for Hooke modules):
#: SCFABRIK on the chain's own FK, and damped least squares on its Jacobian
CHAIN_METHODS = ("scfabrik", "dls")
_LAST_ROW = (0.0, 0.0, 0.0, 1.0)
#: the kernel statuses after which a solve with obstacles is retried (obstacle_retry)
_RETRIED: tuple[int, ...] = (_sc.MAX_ITERATIONS, _sc.OBSTRUCTED)
#: tolerance of the target's orthonormality and last row
POSE_TOL = 1e-6
#: target check codes of :func:`check_target`
_TARGET_ERRORS = {
    1: "{} contains NaN or inf",
    2: "{} last row must be [0, 0, 0, 1]",
    3: "{} rotation is not orthonormal (tolerance 1e-06)",
    4: "{} pointing axis (rotation column 0) is zero",
}


@jit
def check_target(X: np.ndarray, orient: int, out: np.ndarray) -> int:
    """Validate a 4x4 target for the orientation measure ``orient`` into out: 0 when
    valid, else the code of _TARGET_ERRORS. Position (0): finite, only the translation
    kept. Pointing (1): a non-zero x axis, the frame re-orthonormalised about it (the
    roll is free). Pose (2): last row [0, 0, 0, 1], rotation orthonormal, det > 0."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(X[i, j]):
                return 1
            out[i, j] = X[i, j]
    if orient == 0:
        for i in range(3):
            for j in range(3):
                out[i, j] = 1.0 if i == j else 0.0
        for j in range(3):
            out[3, j] = 0.0
        out[3, 3] = 1.0
        return 0
    if orient == 1:
        x0, x1, x2 = X[0, 0], X[1, 0], X[2, 0]
        nx = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        if nx < 1e-9:
            return 4
        x0, x1, x2 = x0 / nx, x1 / nx, x2 / nx
        y0, y1, y2 = X[0, 1], X[1, 1], X[2, 1]
        d = y0 * x0 + y1 * x1 + y2 * x2
        y0, y1, y2 = y0 - d * x0, y1 - d * x1, y2 - d * x2
        ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        if ny < 1e-9:
            # any y normal to x
            if abs(x2) < 0.9:
                y0, y1, y2 = -x2 * x0, -x2 * x1, 1.0 - x2 * x2
            else:
                y0, y1, y2 = -x1 * x0, 1.0 - x1 * x1, -x1 * x2
            ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
        y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
        out[0, 0], out[1, 0], out[2, 0] = x0, x1, x2
        out[0, 1], out[1, 1], out[2, 1] = y0, y1, y2
        out[0, 2], out[1, 2], out[2, 2] = x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0
    for j in range(4):
        if abs(out[3, j] - (1.0 if j == 3 else 0.0)) > POSE_TOL:
            return 2
    for i in range(3):
        for j in range(3):
            s = out[0, i] * out[0, j] + out[1, i] * out[1, j] + out[2, i] * out[2, j]
            if abs(s - (1.0 if i == j else 0.0)) > POSE_TOL:
                return 3
    det = (
        out[0, 0] * (out[1, 1] * out[2, 2] - out[1, 2] * out[2, 1])
        - out[0, 1] * (out[1, 0] * out[2, 2] - out[1, 2] * out[2, 0])
        + out[0, 2] * (out[1, 0] * out[2, 1] - out[1, 1] * out[2, 0])
    )
    if det < 0.0:
        return 3
    return 0


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _obstacles(arm: SnakeArm | SerialChain, obstacles: Any) -> Obstacles | None:
    if obstacles is None or isinstance(obstacles, Obstacles):
        obs = obstacles
    else:
        try:
            points, normals = obstacles
        except (TypeError, ValueError):
            raise ValueError("obstacles must be an Obstacles or a (points, normals) pair") from None
        obs = Obstacles(points, normals)
    n_links = len(arm.link_radii)
    if obs is not None and len(obs) and np.max(cast(np.ndarray, obs.links)) >= n_links:
        raise ValueError(f"obstacles.links must name links 0..{n_links - 1} (or -1)")
    return obs


def _check_arm(arm: Any) -> None:
    if not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")


def _aligned(X: np.ndarray, align: np.ndarray) -> np.ndarray:
    """X @ align where X is finite (else X itself: check_target names the NaN)."""
    if not np.all(np.isfinite(X)):
        return X
    return X @ align


_LOADED: dict[str, Any] = {}


def _load_method(method: str) -> Any:
    fn = _LOADED.get(method)
    if fn is None:
        module_name, fn_name = METHODS[method].split(":")
        fn = _LOADED[method] = getattr(importlib.import_module(module_name), fn_name)
    return fn


class Solver:
    """Inverse kinematics of one arm for one mode and method, validated once.

    ``mode``: "position" (tip point), "pointing" (+ tool x axis) or "pose" (+ roll).
    ``method``: one of :data:`METHODS`; ``options``: that method's options dataclass
    (ScfabrikOptions for SCFABRIK), None for its defaults. ``pipe`` (a
    :class:`drake_snake.Pipe` in the base frame B) constrains the links, with
    ``clearance_margin`` metres to spare. Bad arguments are a ValueError naming them.
    :meth:`solve` then checks only the target and q0.
    """

    def __init__(
        self,
        arm: SnakeArm | SerialChain,
        *,
        mode: str = "pose",
        method: str = "scfabrik",
        pipe: Pipe | None = None,
        options: MethodOptions | None = None,
        tol_position: float = DEFAULT_TOL_POSITION,
        tol_orientation: float = DEFAULT_TOL_ORIENTATION,
        clearance_margin: float = 0.0,
        max_iterations: int | None = None,
    ) -> None:
        _check_arm(arm)
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if not isinstance(method, str) or method not in METHODS:
            raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
        self._general = isinstance(arm, SerialChain)
        if self._general and method not in CHAIN_METHODS:
            raise ValueError(
                f"method {method!r} serves SnakeArm's Hooke modules only; a SerialChain is "
                f"solved by the methods {list(CHAIN_METHODS)}"
            )
        self._options = options_for(method, options)
        tol_p = _positive("tol_position", tol_position)
        tol_o = _positive("tol_orientation", tol_orientation)
        if max_iterations is None:
            budgets = _chain.DEFAULT_MAX_ITERATIONS if self._general else DEFAULT_MAX_ITERATIONS
            max_iterations = budgets[mode]
        if (
            isinstance(max_iterations, bool)
            or not isinstance(max_iterations, (int, float, np.integer, np.floating))
            or not math.isfinite(max_iterations)
            or int(max_iterations) != max_iterations
            or max_iterations < 1
        ):
            raise ValueError(f"max_iterations must be a positive integer, got {max_iterations!r}")
        if (
            isinstance(clearance_margin, bool)
            or not isinstance(clearance_margin, (int, float, np.integer, np.floating))
            or not math.isfinite(clearance_margin)
            or clearance_margin < 0.0
        ):
            raise ValueError(f"clearance_margin must be finite and >= 0, got {clearance_margin!r}")
        if pipe is not None:
            if not isinstance(pipe, Pipe):
                raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
            pipe.check_arm(arm, clearance_margin)
        self._arm = arm
        self._mode = mode
        self._method = method
        self._pipe = pipe
        self._tol_p = tol_p
        self._tol_o = tol_o
        self._margin = float(clearance_margin)
        self._max_iterations = int(max_iterations)
        self._orient = ORIENT[mode]
        self._lo = as_c(arm.q_lower)
        self._hi = as_c(arm.q_upper)
        self._cons = pack_constraints(arm, pipe, None, self._margin)
        self._variants: dict[MethodOptions, Solver] = {}
        #: the cold start, shared by every call (the kernels copy their start, never
        #: write it; a read-only array would be a kernel signature of its own)
        self._zeros = np.zeros(arm.nq)
        #: a SerialChain's tool turned so that its x axis is the pointing axis (None:
        #: the tool's own x axis already is)
        self._align: np.ndarray | None = None
        if self._general:
            chain = cast(SerialChain, arm)
            self._kin = (
                as_c(chain.joint_poses), as_c(chain.axes), as_c(chain.kernel_tool_pose[None])
            )  # fmt: skip
            self._seg = as_c(chain.segment_lengths)
            if not np.array_equal(chain.tool_alignment, np.eye(3)):
                self._align = np.eye(4)
                self._align[:3, :3] = chain.tool_alignment
            return
        self._a = as_c(cast(SnakeArm, arm).link_lengths)
        if method == "scfabrik":
            opts = cast(ScfabrikOptions, self._options)
            # the warm list; the kernel skips its leading LOCAL on a cold start
            self._attempts = _sc.attempt_list(
                mode, True, pipe is not None, opts.local_only, opts.winding
            )
            fp = np.zeros(6)
            fp[_sc.F_TOL_P], fp[_sc.F_TOL_O], fp[_sc.F_MARGIN] = tol_p, tol_o, self._margin
            fp[_sc.F_RADIUS] = winding_radius(arm, pipe, self._margin)
            fp[_sc.F_SHAPE_GAIN], fp[_sc.F_SHAPE_DROP] = _sc.SHAPE_GAIN, _sc.SHAPE_MIN_DROP
            self._fp = fp
            self._fp_free = fp.copy()
            self._fp_free[_sc.F_SHAPE_GAIN] = _sc.FREE_SHAPE_GAIN
            ip = np.zeros(9, dtype=np.int64)
            ip[_sc.I_SHAPE_STEPS] = _sc.SHAPE_STEPS
            ip[_sc.I_LEVEL_WARM] = _sc.LEVEL_STEPS_WARM
            ip[_sc.I_LEVEL_COLD] = _sc.LEVEL_STEPS_COLD
            ip[_sc.I_GEO] = _sc.GEOMETRIC_ITERATIONS[self._orient]
            ip[_sc.I_BUDGET] = self._max_iterations
            ip[_sc.I_ORIENT] = self._orient
            ip[_sc.I_CONTINUITY] = int(opts.prefer_continuity)
            ip[_sc.I_BEST_SHAPE] = int(pipe is not None)
            self._ip_free = ip.copy()
            self._ip_free[_sc.I_GEO] = _sc.FREE_GEOMETRIC_ITERATIONS[self._orient]
            ip[_sc.I_CONSTRAINED] = 1
            self._ip_env = ip
            self._no_seeds = np.zeros((0, arm.nq))

    # ------------------------------------------------------------------ properties
    @property
    def arm(self) -> SnakeArm | SerialChain:
        return self._arm

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def method(self) -> str:
        return self._method

    @property
    def options(self) -> MethodOptions:
        """The method's options dataclass."""
        return self._options

    @property
    def pipe(self) -> Pipe | None:
        return self._pipe

    @property
    def clearance_margin(self) -> float:
        return self._margin

    @property
    def tol_position(self) -> float:
        return self._tol_p

    @property
    def tol_orientation(self) -> float:
        return self._tol_o

    @property
    def max_iterations(self) -> int:
        return self._max_iterations

    def clearance_measure(
        self, obstacles: Obstacles | None = None
    ) -> Callable[[np.ndarray], float]:
        """q -> the exact clearance (m) of configuration q to the pipe wall and the
        half-space ``obstacles`` by the arm's own FK (+inf with neither)."""
        obs = _obstacles(self._arm, obstacles) if obstacles is not None else None
        if self._pipe is None and (obs is None or not len(obs)):
            return lambda q: math.inf
        cons = self._cons if obs is None else pack_constraints(
            self._arm, self._pipe, obs, self._margin
        )  # fmt: skip
        if self._general:
            kin = self._kin
            return lambda q: float(_chain.clearance_of(as_c(q), kin, cons))
        a = self._a
        return lambda q: float(_sc.clearance_of(as_c(q), a, cons))

    def with_options(self, options: MethodOptions) -> Solver:
        """The same solver with other options of its method (kept, so that tracking
        asks for its local and last-resort variants once)."""
        if options == self._options:
            return self
        hit = self._variants.get(options)
        if hit is None:
            hit = self._variants[options] = Solver(
                self._arm,
                mode=self._mode,
                method=self._method,
                pipe=self._pipe,
                options=options,
                tol_position=self._tol_p,
                tol_orientation=self._tol_o,
                clearance_margin=self._margin,
                max_iterations=self._max_iterations,
            )
        return hit

    # ------------------------------------------------------------------ the hot path
    def solve(
        self, X_BT: Any, *, q0: np.ndarray | None = None, obstacles: Obstacles | None = None
    ) -> IkResult:
        """Solve for the tool target X_BT (4x4 or RigidTransform; a 3-vector in position
        mode) in the base frame B, from q0 (None: the straight arm), with the
        half-space ``obstacles`` of this moment (an Obstacles or a (points, normals)
        pair). Returns an :class:`IkResult`; a bad target or q0 is a ValueError."""
        return self._solve(X_BT, q0, obstacles, "X_BT")

    def _solve(self, X_BT: Any, q0: Any, obstacles: Any, name: str) -> IkResult:
        X = self._target(X_BT, name)
        nq = self._arm.nq
        if q0 is None:
            q = self._zeros
        else:
            q = q0
            if type(q) is not np.ndarray or q.dtype != np.float64:
                q = check_finite_array("q0", q)
            if q.shape != (nq,):
                raise ValueError(f"q0 must have shape ({nq},), got {q.shape}")
            if not math.isfinite(float(q.sum())) and not np.all(np.isfinite(q)):
                raise ValueError("q0 contains NaN or inf")
        obs = _obstacles(self._arm, obstacles) if obstacles is not None else None
        if self._general and self._method == "scfabrik":
            return self._solve_chain(X, q, q0 is not None, obs)
        if self._method != "scfabrik":
            return self._solve_baseline(X, np.clip(q, self._lo, self._hi), obs)
        cons = self._cons
        ip = self._ip_free
        if obs is not None:
            cons = pack_constraints(self._arm, self._pipe, obs, self._margin)
            ip = self._ip_env
        elif self._pipe is not None:
            ip = self._ip_env
        attempts = self._attempts
        seeds = self._no_seeds
        if self._pipe is not None and not cast(ScfabrikOptions, self._options).local_only:
            seeds = self._centerline_seeds(X[:3, 3], cons)
        q_out = np.empty(nq)
        if ip is self._ip_free:
            # free space: the kernel makes its own (empty) constraint arrays
            announce_compile(_sc.scfabrik_free, "SCFABRIK solver")
            used, e_p, e_o, clearance, status = _sc.scfabrik_free(
                q, self._a, self._lo, self._hi, X, attempts, self._fp_free, ip, q_out
            )
        else:
            announce_compile(_sc.scfabrik, "SCFABRIK solver")
            used, e_p, e_o, clearance, status = _sc.scfabrik(
                q, self._a, self._lo, self._hi, X, cons, attempts, seeds, self._fp, ip, q_out,
            )  # fmt: skip
            if (
                obs is not None
                and status in _RETRIED
                and self._pipe is None
                and used < self._max_iterations
                and len(obs)
                and not cast(ScfabrikOptions, self._options).local_only
            ):
                # the attempts ended short of a clear answer with iterations left:
                # other starts within what is left (solvers/obstacle_retry.py)
                q_r, e_pr, e_or, c_r, st_r, more = _retry.retry(
                    self, X, cons, self._max_iterations - used
                )
                used += more
                if q_r is not None:
                    q_out, e_p, e_o, clearance, status = q_r, e_pr, e_or, c_r, st_r
        return self._result(q_out, status, e_p, e_o, used, clearance)

    def _result(
        self, q_out: np.ndarray, status: int, e_p: float, e_o: float, used: int, clearance: float
    ) -> IkResult:
        """The IkResult of a compiled SCFABRIK call (q_raw: the kernel's own answer; it
        clips nothing afterwards)."""
        return _sc.ik_result(
            q_out, status, e_p, e_o, used, self._mode, "scfabrik", clearance, q_out.copy()
        )

    def _solve_chain(
        self, X: np.ndarray, q: np.ndarray, warm: bool, obs: Obstacles | None
    ) -> IkResult:
        """SCFABRIK on a SerialChain (:func:`drake_snake.solvers.chain_ik.solve_chain`)."""
        cons = self._cons
        if obs is not None:
            cons = pack_constraints(self._arm, self._pipe, obs, self._margin)
        q_out = np.empty(self._arm.nq)
        announce_compile(_chain.solve_chain, "serial-chain SCFABRIK solver")
        used, e_p, e_o, clearance, status = _chain.solve_chain(
            q, warm, self._kin, self._lo, self._hi, self._seg, X, cons, self._orient,
            self._max_iterations, self._tol_p, self._tol_o, self._margin, self._arm.length,
            q_out,
        )  # fmt: skip
        return self._result(q_out, status, e_p, e_o, used, clearance)

    def _centerline_seeds(self, p_BT: np.ndarray, cons: tuple[Any, ...]) -> np.ndarray:
        """The starts of the FOLLOW and FOLLOW_OTHER_WAY attempts for a tool at p_BT: the
        arm wound along the centerline behind it, one way and the other (a (2, nq)
        array for the kernel)."""
        return np.array(
            [
                centerline_start(
                    self._arm, self._pipe, self._margin, p_BT, self._a, self._lo, self._hi, cons, s
                )
                for s in (1.0, -1.0)
            ]
        )

    def _target(self, X_BT: Any, name: str) -> np.ndarray:
        if type(X_BT) is np.ndarray and X_BT.dtype == np.float64 and X_BT.shape == (4, 4):
            X = np.empty((4, 4))  # the common case first: a float 4x4 array
            if self._align is not None:
                X_BT = _aligned(X_BT, self._align)
            code = check_target(X_BT, self._orient, X)
            if code:
                raise ValueError(_TARGET_ERRORS[code].format(name))
            return X
        if hasattr(X_BT, "GetAsMatrix4"):
            X_BT = X_BT.GetAsMatrix4()
        if type(X_BT) is not np.ndarray or X_BT.dtype != np.float64:
            if isinstance(X_BT, str):
                raise ValueError(f"{name} must be a 4x4 matrix, got a string")
            X_BT = check_finite_array(name, X_BT)
        if X_BT.shape == (3,) and self._orient == 0:
            if not np.all(np.isfinite(X_BT)):
                raise ValueError(f"{name} contains NaN or inf")
            X = np.eye(4)
            X[:3, 3] = X_BT
            return X
        if X_BT.shape != (4, 4):
            if self._orient == 0:
                raise ValueError(
                    f"{name} must be a 3-vector, a 4x4 matrix or a RigidTransform in position "
                    f"mode, got shape {X_BT.shape}"
                )
            raise ValueError(f"{name} must have shape (4, 4), got {X_BT.shape}")
        X = np.empty((4, 4))
        if self._align is not None:
            X_BT = _aligned(X_BT, self._align)
        code = check_target(X_BT, self._orient, X)
        if code:
            raise ValueError(_TARGET_ERRORS[code].format(name))
        return X

    def _solve_baseline(self, X: np.ndarray, q0: np.ndarray, obs: Obstacles | None) -> IkResult:
        cons = (
            self._cons
            if obs is None
            else pack_constraints(self._arm, self._pipe, obs, self._margin)
        )
        problem = Problem(
            arm=cast(SnakeArm, self._arm),  # a SerialChain is refused for the baselines
            X_BT=X,
            mode=self._mode,
            q0=q0,
            tol_position=self._tol_p,
            tol_orientation=self._tol_o,
            max_iterations=self._max_iterations,
            pipe=self._pipe,
            clearance_margin=self._margin,
            obstacles=obs,
            options=self._options,
            cons=cons,
        )
        return finish(problem, _load_method(self._method)(problem), self._method)


def finish(problem: Problem, out: MethodOutput, method: str) -> IkResult:
    """Measure a baseline's output by FK and decide its status (as SCFABRIK's kernel
    does for itself): the q returned is finite and clipped into the limits."""
    arm = problem.arm
    q = np.asarray(out.q, dtype=float).reshape(-1)
    if q.shape != (arm.nq,) or not np.all(np.isfinite(q)):
        # a method must never hand back NaN; fall back to the start rather than leak it
        q = problem.q0.copy()
    q_raw = q.copy()
    q = np.clip(q, arm.q_lower, arm.q_upper)
    orient = ORIENT[problem.mode]
    target, R_t = problem.X_BT[:3, 3].copy(), problem.X_BT[:3, :3].copy()
    constrained = problem.pipe is not None or problem.obstacles is not None
    if isinstance(arm, SerialChain):
        # by the chain's own FK (the target's frame is the kernels' tool frame)
        kin = (as_c(arm.joint_poses), as_c(arm.axes), as_c(arm.kernel_tool_pose[None]))
        e_p, e_o = _chain.measure(q, kin, target, R_t, orient)
        clearance = _chain.clearance_of(q, kin, problem.cons) if constrained else math.inf
    else:
        a = as_c(arm.link_lengths)
        e_p, e_o = _sc.measure(q, a, target, R_t, orient)
        clearance = _sc.clearance_of(q, a, problem.cons) if constrained else math.inf
    known: dict[Status | None, int] = {
        Status.UNREACHABLE: _sc.UNREACHABLE,
        Status.OBSTRUCTED: _sc.OBSTRUCTED,
    }
    method_status = known.get(out.status, _sc.NO_STATUS)
    unreachable = math.hypot(*target.tolist()) > arm.length  # scaled: no overflow
    return cast(
        IkResult,
        _sc.decided_result(
            q, e_p, e_o, clearance, problem.tol_position, problem.tol_orientation,
            problem.clearance_margin, method_status, unreachable, int(out.iterations),
            problem.mode, method, q_raw,
        ),
    )  # fmt: skip


def solve(
    arm: SnakeArm | SerialChain,
    X_BT_target: Any,
    *,
    mode: str = "pose",
    q0: np.ndarray | None = None,
    method: str = "scfabrik",
    tol_position: float = DEFAULT_TOL_POSITION,
    tol_orientation: float = DEFAULT_TOL_ORIENTATION,
    max_iterations: int | None = None,
    pipe: Pipe | None = None,
    clearance_margin: float = 0.0,
    obstacles: Obstacles | None = None,
    **options: Any,
) -> IkResult:
    """Solve the inverse kinematics of ``arm`` for a tool target in the base frame, once.

    The :class:`Solver` of these arguments, built on the first such call and kept by
    the arm (:func:`solver_for`), so a repeated call costs about what
    ``Solver.solve`` does. ``**options`` are the fields of the method's options dataclass
    (e.g. ScfabrikOptions); an unknown one is a ValueError naming it.
    """
    _check_arm(arm)
    try:
        # the hit first, inline (solver_for's key; a miss or an unhashable argument
        # goes the long way, which validates)
        solver = arm.__dict__[_SOLVERS][
            (
                mode, method, pipe, tuple(sorted(options.items())) if options else (),
                type(tol_position), tol_position, type(tol_orientation), tol_orientation,
                type(clearance_margin), clearance_margin, type(max_iterations), max_iterations,
            )
        ]  # fmt: skip
    except (KeyError, TypeError, AttributeError):
        solver = None
    if solver is not None:
        return solver._solve(X_BT_target, q0, obstacles, "X_BT_target")
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    solver = solver_for(
        arm,
        mode=mode,
        method=method,
        pipe=pipe,
        tol_position=tol_position,
        tol_orientation=tol_orientation,
        clearance_margin=clearance_margin,
        max_iterations=max_iterations,
        **options,
    )
    return solver._solve(X_BT_target, q0, obstacles, "X_BT_target")


#: the most solvers an arm keeps (the oldest is dropped first)
SOLVERS_PER_ARM = 32


class _ArmCache(dict):
    """What is kept on an arm; pickled and copied empty (a worker process or a deep
    copy of the arm builds its own)."""

    def __reduce__(self) -> tuple[type[_ArmCache], tuple[()]]:
        return (_ArmCache, ())


def arm_cache(arm: SnakeArm | SerialChain, name: str) -> dict | None:
    """The dict ``name`` kept on the arm object itself (an immutable object: what is
    derived from it alone may be kept with it, and goes with it), created empty on
    first use; None for an arm that takes no attributes."""
    try:
        return arm.__dict__[_CACHE_PREFIX + name]
    except KeyError:
        cache = arm.__dict__[_CACHE_PREFIX + name] = _ArmCache()
        return cache
    except AttributeError:
        return None


_CACHE_PREFIX = "_kept_"
#: the attribute of an arm that holds its solvers (arm_cache(arm, "solvers"))
_SOLVERS = _CACHE_PREFIX + "solvers"


def solver_for(
    arm: SnakeArm | SerialChain,
    *,
    mode: str = "pose",
    method: str = "scfabrik",
    pipe: Pipe | None = None,
    tol_position: float = DEFAULT_TOL_POSITION,
    tol_orientation: float = DEFAULT_TOL_ORIENTATION,
    clearance_margin: float = 0.0,
    max_iterations: int | None = None,
    **options: Any,
) -> Solver:
    """The :class:`Solver` of these arguments, built once per arm: kept on the arm itself
    (an immutable object; its last SOLVERS_PER_ARM solvers, keyed by the arguments'
    values and types, the pipe by identity), so that repeated one-call solves validate
    and pack nothing twice. Unhashable arguments build a solver for the call alone.
    ``**options`` are the fields of the method's options dataclass."""
    # the types too: 1, 1.0 and True are equal keys, and only some of them are valid
    key = (
        mode, method, pipe, tuple(sorted(options.items())) if options else (),
        type(tol_position), tol_position, type(tol_orientation), tol_orientation,
        type(clearance_margin), clearance_margin, type(max_iterations), max_iterations,
    )  # fmt: skip
    cache = arm_cache(arm, "solvers")
    try:
        hit = cache.get(key) if cache is not None else None
    except TypeError:  # an unhashable argument (the constructor below names it)
        cache = hit = None
    if hit is not None:
        return hit
    solver = Solver(
        arm,
        mode=mode,
        method=method,
        pipe=pipe,
        options=options_for(method, None, **options),
        tol_position=tol_position,
        tol_orientation=tol_orientation,
        clearance_margin=clearance_margin,
        max_iterations=max_iterations,
    )
    if cache is not None:
        if len(cache) >= SOLVERS_PER_ARM:
            del cache[next(iter(cache))]
        cache[key] = solver
    return solver
