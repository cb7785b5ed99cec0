"""The controllers' commands without Drake (paper Alg. 4): what one update decides.

Each Drake controller (:mod:`drake_snake.controller`) reads its ports, calls its step
object here once and writes the answer into its state, as Drake's
``DifferentialInverseKinematicsIntegrator`` calls its free function:

- :class:`ScfabrikCommand` (``ScfabrikController``): the tracking step of Alg. 4
  towards the target, then the command moved towards that solution at the joint speed
  limit, keeping the clearance (:func:`rate_limited_step`), else towards the solutions
  of targets nearer the commanded tool pose (:data:`PATH_BISECTIONS` halvings), else
  slid along the wall (:meth:`ScfabrikCommand.slide`), else held;
- :class:`InsertionCommand` (``InsertionController``): the follow-the-leader plan of
  the depth the command moves to (:class:`drake_snake.insertion.DepthPlanner`), the
  depth step shrunk until the plan is clear and within the rate limits
  (:data:`DEPTH_BISECTIONS`), else a straight step towards a plan.

Each controller's parameters live here beside its step, typed, with only the fields
it uses (:class:`ScfabrikParams`, :class:`InsertionParams`); :class:`ControllerParams`
is the scenario's ``controller:`` block, either controller's fields, turned into the
one or the other by :meth:`ControllerParams.scfabrik` / :meth:`ControllerParams.insertion`.
"""

# no `from __future__ import annotations`: yaml_load_typed reads ControllerParams'
# field types at runtime

import dataclasses
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, TypeVar, cast

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.chain import SerialChain
from drake_snake.pipe import Pipe
from drake_snake.solvers import IkResult, Obstacles, Solver, Status, orientation_error
from drake_snake.solvers.options import ScfabrikOptions
from drake_snake.tracking import interpolate_pose, solver_step
from drake_snake.validation import check_angle
from drake_snake.validation import is_real as _real

__all__ = [
    "DEPTH_BISECTIONS",
    "HELD",
    "MOTION_CODES",
    "MOVING",
    "ON_TARGET",
    "PATH_BISECTIONS",
    "PLANS_KEPT",
    "POSE_TOLERANCE",
    "SAME_TARGET_TOLERANCE",
    "SLIDE_FRACTIONS",
    "ControllerParams",
    "InsertionCommand",
    "InsertionParams",
    "InsertionUpdate",
    "ScfabrikCommand",
    "ScfabrikParams",
    "ScfabrikUpdate",
    "configuration_clearance",
    "is_rigid_transform",
    "rate_limited_step",
]

Arm = SnakeArm | SerialChain

#: ``motion`` values, in order.
MOTION_CODES = ("on_target", "moving", "held")
ON_TARGET, MOVING, HELD = range(3)
#: How often a blocked straight step is retried towards a nearer intermediate target.
PATH_BISECTIONS = 3
#: The fractions of the rate-limited step that :meth:`ScfabrikCommand.slide` tries, in
#: order, when the straight step and the bisections are not clear.
SLIDE_FRACTIONS = (1.0, 0.5, 0.25)
#: A target whose entries (position in m, rotation matrix entries) all lie within this
#: of the last solved target's is that target: a trajectory held after a knot differs
#: from its value at the knot by round-off only, and is not solved again.
SAME_TARGET_TOLERANCE = 1e-12
#: largest deviation of a target's rotation from orthonormal (and of its last row from
#: [0, 0, 0, 1]) that the controller solves for; the solver's own check uses the same
POSE_TOLERANCE = 1e-6
#: How often a rate-limited depth step is shrunk before the command is moved straight
#: towards the plan instead (see :class:`InsertionCommand`).
DEPTH_BISECTIONS = 6
#: how many depths' plans an InsertionCommand keeps
PLANS_KEPT = 16


# ---------------------------------------------------------------------- parameters
def _check_positive(prefix: str, params: Any, names: tuple[str, ...]) -> None:
    for name in names:
        value = getattr(params, name)
        if not _real(value) or not math.isfinite(value) or value <= 0.0:
            raise ValueError(f"{prefix}.{name} must be a positive finite number, got {value!r}")


def _check_margin(prefix: str, m: Any) -> None:
    if not _real(m) or not math.isfinite(m) or m < 0.0:
        raise ValueError(f"{prefix}.clearance_margin must be finite and >= 0, got {m!r}")


def _check_solver_fields(prefix: str, p: Any) -> None:
    """The fields of the solve: method, mode, tolerances, iterations, the flags."""
    from drake_snake.solvers import METHODS, MODES

    if not isinstance(p.method, str) or p.method not in METHODS:
        raise ValueError(f"{prefix}.method must be one of {sorted(METHODS)}, got {p.method!r}")
    if not isinstance(p.mode, str) or p.mode not in MODES:
        raise ValueError(f"{prefix}.mode must be one of {MODES}, got {p.mode!r}")


def _check_rest(prefix: str, p: Any, solver: bool) -> None:
    if solver:
        check_angle(
            f"{prefix}.tol_orientation",
            p.tol_orientation,
            math.pi,
            0.0,
            deg_field=prefix == "controller",
        )
    _check_margin(prefix, p.clearance_margin)
    if not solver:
        return
    it = p.max_iterations
    if isinstance(it, bool) or not isinstance(it, numbers.Integral) or it < 1:
        raise ValueError(f"{prefix}.max_iterations must be a positive integer, got {it!r}")
    for name in ("use_q_measured", "use_pipe"):
        if not isinstance(getattr(p, name), bool):
            raise ValueError(f"{prefix}.{name} must be a bool, got {getattr(p, name)!r}")


@dataclass
class _ScfabrikFields:
    """The fields of :class:`ScfabrikParams`, which :class:`ControllerParams` shares."""

    method: str = "scfabrik"
    mode: str = "pose"
    tol_position: float = 1e-5
    tol_orientation: float = 1.7453292519943296e-4
    max_iterations: int = 400
    clearance_margin: float = 0.005
    influence_distance: float = 0.05
    use_q_measured: bool = False
    use_pipe: bool = True
    max_joint_speed: float = 1.0


@dataclass
class ScfabrikParams(_ScfabrikFields):
    """Parameters of :class:`ScfabrikCommand` (the ``ScfabrikController``): the
    :func:`drake_snake.solve` arguments it uses, the SceneGraph obstacle query distance
    (m), whether it warm-starts from the measured q (``use_q_measured``; drake#9773: by
    default from its own command) and hands the analytic pipe to the solver
    (``use_pipe``), and the joint speed limit of its command (rad/s: each update moves
    every joint by at most ``max_joint_speed * time_step``)."""

    def validate(self, prefix: str = "params") -> None:
        """ValueError naming the first bad parameter as ``prefix.name``."""
        _check_solver_fields(prefix, self)
        _check_positive(
            prefix,
            self,
            ("tol_position", "tol_orientation", "influence_distance", "max_joint_speed"),
        )
        _check_rest(prefix, self, solver=True)


@dataclass
class InsertionParams:
    """Parameters of :class:`InsertionCommand` (the ``InsertionController``): the pipe
    clearance its plans keep (m), the SceneGraph distance within which it measures the
    clearance (m), and the speed limits of its command: the joints (rad/s) and the base
    feed (m/s); the tool's mode and roll are the controller's own arguments."""

    clearance_margin: float = 0.005
    influence_distance: float = 0.05
    max_joint_speed: float = 1.0
    max_feed_speed: float = 0.1

    def validate(self, prefix: str = "params") -> None:
        """ValueError naming the first bad parameter as ``prefix.name``."""
        _check_positive(prefix, self, ("influence_distance", "max_joint_speed", "max_feed_speed"))
        _check_rest(prefix, self, solver=False)


_P = TypeVar("_P", ScfabrikParams, InsertionParams)


@dataclass
class ControllerParams(_ScfabrikFields):
    """The scenario's ``controller:`` block: the fields of either controller's
    parameters (:class:`ScfabrikParams` and, for an arm with a base feed,
    :class:`InsertionParams`: ``max_feed_speed``, m/s). ``tol_orientation`` is at most
    pi (no rotation is farther); a scenario may give it and the joint speed in degrees
    (``tol_orientation_deg``, ``max_joint_speed_deg`` in deg/s). Either controller
    takes it and keeps its own fields (:meth:`scfabrik`, :meth:`insertion`); a field
    the controller does not use, set away from its default, is a ValueError.

    The controller validates and copies them when it is built; to change them, build a
    new controller."""

    max_feed_speed: float = 0.1

    def validate(self, prefix: str = "controller") -> None:
        """ValueError naming the first bad parameter as ``prefix.name`` (the scenario's
        ``controller.tol_position``; the controllers say ``params.tol_position``).
        numpy scalars count as numbers."""
        _check_solver_fields(prefix, self)
        _check_positive(
            prefix,
            self,
            (
                "tol_position",
                "tol_orientation",
                "influence_distance",
                "max_joint_speed",
                "max_feed_speed",
            ),
        )
        _check_rest(prefix, self, solver=True)

    def _only(self, cls: type[_P], user: str) -> _P:
        default = ControllerParams()
        own = {f.name for f in dataclasses.fields(cls)}
        unused = [
            f.name
            for f in dataclasses.fields(self)
            if f.name not in own and getattr(self, f.name) != getattr(default, f.name)
        ]
        if unused:
            raise ValueError(
                f"params.{unused[0]} is not used by {user}: give it "
                f"{cls.__name__} ({', '.join(sorted(own))})"
            )
        return cls(**{name: getattr(self, name) for name in own})

    def scfabrik(self) -> ScfabrikParams:
        """The :class:`ScfabrikParams` of these fields (ValueError when
        ``max_feed_speed`` is set: that controller drives no feed)."""
        return self._only(ScfabrikParams, "ScfabrikController")

    def insertion(self) -> InsertionParams:
        """The :class:`InsertionParams` of these fields (ValueError when a field of the
        solve is set: the insertion controller plans with :func:`drake_snake.insert`)."""
        return self._only(InsertionParams, "InsertionController")


def _params(params: Any, cls: type[_P]) -> _P:
    """``params`` (None, a ``cls`` or a :class:`ControllerParams`) validated, as a
    fresh ``cls``."""
    if params is None:
        params = cls()
    if isinstance(params, ControllerParams):
        params.validate("params")
        own = params.scfabrik() if cls is ScfabrikParams else params.insertion()
        assert isinstance(own, cls)
        return own
    if not isinstance(params, cls):
        raise ValueError(
            f"params must be a {cls.__name__} or a ControllerParams, got {type(params).__name__}"
        )
    params.validate("params")
    return dataclasses.replace(params)


def _time_step(time_step: Any) -> float:
    if isinstance(time_step, bool) or not isinstance(time_step, (int, float, np.floating)):
        raise ValueError(f"time_step must be a number, got {time_step!r}")
    if not math.isfinite(time_step) or time_step <= 0.0:
        raise ValueError(f"time_step must be positive and finite, got {time_step!r}")
    return float(time_step)


# ---------------------------------------------------------------------- the motion
def configuration_clearance(
    arm: Arm, q: np.ndarray, pipe: Pipe | None = None, obstacles: Obstacles | None = None
) -> float:
    """Minimum clearance (m) of configuration q to the analytic ``pipe`` and the
    ``obstacles`` half-spaces (both in the base frame); +inf with neither."""
    if pipe is None and (obstacles is None or not len(obstacles)):
        return math.inf
    P = arm.joint_points(q)
    c = math.inf
    if pipe is not None:
        c = float(pipe.clearance_of_points(P, arm.link_radii)[1])
    if obstacles is not None and len(obstacles):
        c = min(c, float(np.min(obstacles.signed_distances(P, arm.link_radii))))
    return c


def is_rigid_transform(X: np.ndarray) -> bool:
    """True when the 4x4 ``X`` is finite with an orthonormal, right-handed rotation and
    last row [0, 0, 0, 1], each within POSE_TOLERANCE."""
    if not np.all(np.isfinite(X)):
        return False
    R = X[:3, :3]
    return bool(
        np.max(np.abs(X[3] - (0.0, 0.0, 0.0, 1.0))) <= POSE_TOLERANCE
        and np.max(np.abs(R.T @ R - np.eye(3))) <= POSE_TOLERANCE
        and np.linalg.det(R) > 0.0
    )


def _step_towards(q_from: np.ndarray, q_to: np.ndarray, max_step: float) -> tuple[np.ndarray, bool]:
    d = q_to - q_from
    m = float(np.max(np.abs(d))) if d.size else 0.0
    if m <= max_step:
        return q_to.copy(), True
    return q_from + d * (max_step / m), False


def rate_limited_step(
    arm: Arm,
    q_from: np.ndarray,
    q_to: np.ndarray,
    max_step: float,
    pipe: Pipe | None = None,
    obstacles: Obstacles | None = None,
    margin: float = 0.0,
) -> tuple[np.ndarray, int]:
    """One rate-limited move of the command from ``q_from`` towards ``q_to``.

    Returns (q, motion): ``q_to`` itself with motion ON_TARGET (0) when every joint is
    within ``max_step`` of it; otherwise the straight joint-space step of length
    ``max_step`` in the largest joint (MOVING, 1), provided that configuration keeps
    the clearance to ``pipe`` / ``obstacles`` at least ``min(margin, clearance of
    q_from)``; else ``q_from`` unchanged (HELD, 2). The caller retries towards nearer
    solutions (:meth:`ScfabrikCommand.move`).
    """
    q, reached = _step_towards(q_from, q_to, max_step)
    if reached:
        return q, ON_TARGET
    q = arm.clip(q)
    if pipe is None and (obstacles is None or not len(obstacles)):
        return q, MOVING
    need = min(margin, configuration_clearance(arm, q_from, pipe, obstacles))
    if configuration_clearance(arm, q, pipe, obstacles) >= need - 1e-12:
        return q, MOVING
    return q_from.copy(), HELD


class ScfabrikUpdate(NamedTuple):
    """What one update of :class:`ScfabrikCommand` decided: the next command ``q``, its
    ``motion`` (:data:`MOTION_CODES`), the solver's ``result`` (None: nothing solved,
    the target was rejected or met already), whether the target was a rigid transform,
    the target in the base frame, and the errors by FK against the target of the
    command and of the solution (inf when nothing was solved)."""

    q: np.ndarray
    motion: int
    result: IkResult | None
    target_valid: bool
    X_BT: np.ndarray | None = None
    position_error: float = math.inf
    orientation_error: float = math.inf
    solution_position_error: float = math.inf
    solution_orientation_error: float = math.inf


class ScfabrikCommand:
    """One update of the ``ScfabrikController`` (paper Alg. 4), without Drake: the
    tracking step from the command towards the target, the rate-limited move, the
    retries towards nearer targets, the slide along the wall; the
    :class:`drake_snake.Solver` built once."""

    def __init__(
        self, arm: Arm, params: Any, pipe: Pipe | None = None, time_step: float = 0.01
    ) -> None:
        self.params = _params(params, ScfabrikParams)
        self.time_step = _time_step(time_step)
        self.arm = arm
        #: the largest joint change of the command per update (rad)
        self.max_step = self.params.max_joint_speed * self.time_step
        #: the analytic pipe the solver and the clearance of a step see (None without
        #: ``use_pipe``)
        self.pipe = pipe if self.params.use_pipe else None
        p = self.params
        # built (and validated) once; every update solves with it
        self.solver = Solver(
            arm,
            mode=p.mode,
            method=p.method,
            pipe=self.pipe,
            tol_position=p.tol_position,
            tol_orientation=p.tol_orientation,
            clearance_margin=p.clearance_margin,
            max_iterations=p.max_iterations,
        )
        self.X_BW = np.linalg.inv(arm.X_WB)
        #: the local variant of the solver (only the refinement from the start), what
        #: :meth:`slide` solves with
        opts = self.solver.options
        self._local = (
            self.solver.with_options(cast(ScfabrikOptions, opts).local_step())
            if opts.has_local_step
            else self.solver
        )

    def solve(self, X_BT: np.ndarray, q0: np.ndarray, obstacles: Obstacles | None) -> IkResult:
        """One step of Alg. 4 from q0, from the pose q0 reaches
        (:func:`drake_snake.tracking.solver_step`)."""
        return solver_step(self.solver, X_BT, q0, self.arm.fk(q0), obstacles)[0]

    def errors(self, q: np.ndarray, X_BT: np.ndarray) -> tuple[float, float]:
        """(position, orientation) error of q against X_BT by FK, in the mode."""
        X = self.arm.fk(q)
        pos = float(np.linalg.norm(X[:3, 3] - X_BT[:3, 3]))
        return pos, orientation_error(self.params.mode, X[:3, :3], X_BT[:3, :3])

    def _limited(
        self, q_cmd: np.ndarray, q_to: np.ndarray, obstacles: Obstacles | None
    ) -> tuple[np.ndarray, int]:
        return rate_limited_step(
            self.arm,
            q_cmd,
            q_to,
            self.max_step,
            self.pipe,
            obstacles,
            self.params.clearance_margin,
        )

    def move(
        self, q_cmd: np.ndarray, q_sol: np.ndarray, X_BT: np.ndarray, obstacles: Obstacles | None
    ) -> tuple[np.ndarray, int]:
        """The rate-limited command towards q_sol; when the straight step is not clear,
        towards the solutions for targets nearer the commanded tool pose
        (:data:`PATH_BISECTIONS` halvings); else the step slid along the wall
        (:meth:`slide`); else q_cmd, HELD."""
        q, motion = self._limited(q_cmd, q_sol, obstacles)
        if motion != HELD:
            return q, motion
        X_cmd = self.arm.fk(q_cmd)
        s = 1.0
        for _ in range(PATH_BISECTIONS):
            s *= 0.5
            res = self.solve(interpolate_pose(X_cmd, X_BT, s), q_cmd, obstacles)
            q, m = self._limited(q_cmd, res.q, obstacles)
            if m != HELD:
                return q, MOVING
        slid = self.slide(q_cmd, q_sol, obstacles)
        if slid is not None:
            return slid, MOVING
        return q_cmd.copy(), HELD

    def slide(
        self, q_cmd: np.ndarray, q_sol: np.ndarray, obstacles: Obstacles | None
    ) -> np.ndarray | None:
        """The straight step towards q_sol slid along the wall (§4.2): a command on the
        margin whose straight step to a solution also on the margin cuts into it (a
        chord of the bore's curved wall) is moved by :data:`SLIDE_FRACTIONS` of the
        step towards q_sol, and that configuration's own tool pose solved locally from
        it, whose refinement holds the links off the wall; the first converged, clear
        answer within the rate limit of q_cmd, else None."""
        local = self._local
        for f in SLIDE_FRACTIONS:
            q_s, reached = _step_towards(q_cmd, q_sol, f * self.max_step)
            if reached:
                return None  # q_sol is within the step: nothing to slide to
            q_s = self.arm.clip(q_s)
            res = local.solve(self.arm.fk(q_s), q0=q_s, obstacles=obstacles)
            if res.success and float(np.max(np.abs(res.q - q_cmd))) <= self.max_step:
                return res.q
        return None

    def update(
        self,
        q_cmd: np.ndarray,
        q0: np.ndarray,
        X_WT: np.ndarray,
        obstacles: Obstacles | None,
        last_target: np.ndarray,
        last_met: bool,
    ) -> ScfabrikUpdate:
        """One update from the command q_cmd, warm-started from q0, towards the world
        target X_WT among ``obstacles`` (base frame). ``last_target`` is the last
        solved base-frame target (its first three rows, flat) and ``last_met`` whether
        the command met it with no obstacle: then a target within
        :data:`SAME_TARGET_TOLERANCE` of it is not solved again (unless q0 is not
        q_cmd). The caller stores ``X_BT[:3]`` as the next ``last_target`` when
        ``result`` is not None."""
        with np.errstate(over="ignore", invalid="ignore"):  # a huge target overflows in B
            X_BT = self.X_BW @ X_WT
        if not is_rigid_transform(X_BT):
            # hold the last good q; the status says why nothing moved
            return ScfabrikUpdate(q_cmd, HELD, None, False)
        if (
            obstacles is None
            and q0 is q_cmd
            and last_met
            and float(np.max(np.abs(last_target - X_BT[:3].reshape(-1)))) <= SAME_TARGET_TOLERANCE
        ):
            # the command already meets this very target: nothing to solve or move
            return ScfabrikUpdate(q_cmd, ON_TARGET, None, True, X_BT)
        res = self.solve(X_BT, q0, obstacles)
        q_next, motion = self.move(q_cmd, res.q, X_BT, obstacles)
        # both measured against this target by FK (a tracking step's fallback may
        # return its best sub-step, whose own errors are against an intermediate pose)
        pos, ori = self.errors(q_next, X_BT)
        sol_pos, sol_ori = (pos, ori) if motion == ON_TARGET else self.errors(res.q, X_BT)
        return ScfabrikUpdate(q_next, motion, res, True, X_BT, pos, ori, sol_pos, sol_ori)

    def settle(
        self,
        X_BT: np.ndarray,
        q: np.ndarray,
        environment: Callable[[np.ndarray], tuple[Obstacles | None, float]],
        rounds: int,
    ) -> np.ndarray:
        """The solve of X_BT from q re-made against the obstacles ``environment(q)``
        reports at the current q ((half-spaces, their smallest distance)) until they are
        at least ``params.clearance_margin`` away, at most ``rounds`` times: where a
        run starts, before its first update, so that the arm does not start inside an
        obstacle."""
        for _ in range(rounds):
            obstacles, distance = environment(q)
            if distance >= self.params.clearance_margin:
                break
            q = self.solver.solve(X_BT, q0=q, obstacles=obstacles).q
        return q


# ---------------------------------------------------------------------- insertion
class InsertionUpdate(NamedTuple):
    """What one update of :class:`InsertionCommand` decided: the next command ``x`` =
    [feed, q], the depth it is planned for, its ``motion``, and (None when the desired
    depth was rejected) the plan of the desired depth: its status and pipe clearance,
    and the errors by FK against that depth's target of the command and of the plan."""

    x: np.ndarray
    depth: float
    motion: int
    solution_status: Status | None = None
    solution_clearance: float = math.inf
    position_error: float = math.inf
    orientation_error: float = math.inf
    solution_position_error: float = math.inf
    solution_orientation_error: float = math.inf


class InsertionCommand:
    """One update of the ``InsertionController`` without Drake: the commanded depth
    moved towards the desired one by at most the feed's step, its follow-the-leader
    plan (:class:`drake_snake.insertion.DepthPlanner`, the plans of the last depths
    kept) taken when clear and within the rate limits, the depth step shrunk otherwise
    (:data:`DEPTH_BISECTIONS` times), else a straight step towards a plan."""

    def __init__(
        self,
        arm: Arm,
        pipe: Pipe,
        params: Any,
        time_step: float,
        mode: str = "position",
        roll: float = 0.0,
    ) -> None:
        from drake_snake.insertion import MODES as INSERTION_MODES
        from drake_snake.insertion import DepthPlanner

        if not isinstance(pipe, Pipe):
            raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
        self.params = p = _params(params, InsertionParams)
        self.time_step = _time_step(time_step)
        #: the largest joint (rad) and feed (m) changes of the command per update
        self.max_step = p.max_joint_speed * self.time_step
        self.max_feed_step = p.max_feed_speed * self.time_step
        if mode not in INSERTION_MODES:
            raise ValueError(f"mode must be one of {INSERTION_MODES}, got {mode!r}")
        if isinstance(roll, bool) or not isinstance(roll, (int, float, np.floating)):
            raise ValueError(f"roll must be a number (rad), got {roll!r}")
        if not math.isfinite(roll):
            raise ValueError(f"roll must be finite, got {roll!r}")
        if roll != 0.0 and mode != "pose":
            raise ValueError(f"roll is only used in pose mode, got mode {mode!r}")
        self.arm, self.pipe, self.mode, self.roll = arm, pipe, mode, float(roll)
        if arm.feed_range is None:
            raise ValueError("arm must have a base feed (feed_range)")
        lo, hi = arm.feed_range
        if lo > min(hi, float(pipe.entry_point[0])):
            raise ValueError(
                f"the arm's feed_range {arm.feed_range} keeps the base past the pipe's mouth"
            )
        # the plan of one depth, validated and packed once (the swept path built once)
        self.planner = DepthPlanner(arm, pipe, mode, p.clearance_margin)
        self.path = self.planner.path
        # the base may come up to the mouth's plane, not through it
        self.feed_lo, self.feed_hi = self.planner.feed_lo, self.planner.feed_hi
        #: the plans of the last depths asked for (an update asks for a few, and a held
        #: depth is asked for again at every update)
        self._plans: dict[float, tuple[float, np.ndarray, Status, float]] = {}

    def plan(self, depth: float) -> tuple[float, np.ndarray, Status, float]:
        """(feed, q, Status, clearance) of the follow-the-leader plan at ``depth`` (m), as
        :func:`drake_snake.insert` makes it in the mode (kept for the last depths)."""
        hit = self._plans.get(depth)
        if hit is None:
            p = self.planner.plan(depth, self.roll)
            if len(self._plans) >= PLANS_KEPT:
                self._plans.clear()
            hit = self._plans[depth] = (p.feed, p.q, p.status, p.c)
        return hit[0], hit[1].copy(), hit[2], hit[3]

    def target(self, depth: float) -> np.ndarray:
        """The tool target X_BT (4x4, in B) at ``depth``: the centerline point, and in
        pointing and pose modes the tangent frame rolled by :attr:`roll`."""
        if self.mode == "position":
            X = np.eye(4)
            X[:3, 3] = self.path.point_at(depth)[0]
            return X
        X_t: np.ndarray = self.path.frame(depth, self.roll)
        return X_t

    def clip(self, x: np.ndarray) -> np.ndarray:
        """x = [feed, q] clipped into the feed's range (up to the mouth) and the limits."""
        x = x.copy()
        x[0] = min(max(x[0], self.feed_lo), self.feed_hi)
        x[1:] = self.arm.clip(x[1:])
        return x

    def _clearance(self, x: np.ndarray) -> float:
        return float(self.planner.clearance(x[1:], x[0]))

    def _rate_ratio(self, x_from: np.ndarray, x_to: np.ndarray) -> float:
        """How many times the step x_from -> x_to exceeds the rate limits (<= 1: within)."""
        return max(
            abs(x_to[0] - x_from[0]) / self.max_feed_step,
            float(np.max(np.abs(x_to[1:] - x_from[1:]))) / self.max_step,
        )

    def straight_step(self, x_from: np.ndarray, x_to: np.ndarray) -> tuple[np.ndarray, int]:
        """The straight step from x_from towards x_to at the rate limits (feed and
        joints), clipped to the limits; (x, motion) with HELD when it is not clear."""
        d = x_to - x_from
        scale = max(abs(d[0]) / self.max_feed_step, float(np.max(np.abs(d[1:]))) / self.max_step)
        if scale <= 1.0:
            x = x_to.copy()
        else:
            x = x_from + d / scale
        x[0] = min(max(x[0], self.feed_lo), self.feed_hi)
        x[1:] = self.arm.clip(x[1:])
        need = min(self.params.clearance_margin, self._clearance(x_from))
        if self._clearance(x) >= need - 1e-12:
            return x, (ON_TARGET if scale <= 1.0 else MOVING)
        return x_from.copy(), HELD

    def _plan_x(self, depth: float) -> tuple[np.ndarray, Status]:
        f, q, st, _ = self.plan(depth)
        x = np.empty(q.size + 1)
        x[0] = f
        x[1:] = q
        return x, st

    def move(self, x_cmd: np.ndarray, d_cmd: float, d_des: float) -> tuple[np.ndarray, float, int]:
        """(x, depth, motion) of the command from x_cmd (planned for d_cmd) towards the
        depth d_des: the depth moves at most as far as the feed may, and its plan is
        taken when clear and within the rate limits; else the step shrinks."""
        step = min(max(d_des - d_cmd, -self.max_feed_step), self.max_feed_step)
        nearest = None  # the clear plan of the smallest depth step tried
        for _ in range(DEPTH_BISECTIONS + 1):
            x_try, st = self._plan_x(d_cmd + step)
            ratio = self._rate_ratio(x_cmd, x_try)
            if st is Status.CONVERGED and ratio <= 1.0 + 1e-9:
                d_next = d_cmd + step
                return x_try, d_next, (ON_TARGET if d_next == d_des else MOVING)
            if step == 0.0:
                break  # the command is off the plan of its own depth
            if st is Status.CONVERGED:
                nearest = (x_try, d_cmd + step)
            # the plan moves about linearly with a small depth step: shrink it by the
            # ratio it overshoots the rate limits by (at least halve when not clear)
            step *= 0.5 if st is not Status.CONVERGED else min(0.95, 0.98 / ratio)
        x_plan, _ = self._plan_x(d_cmd)
        if nearest is not None and np.max(np.abs(x_plan - x_cmd)) <= 1e-12:
            # on the plan of its depth, the next plan a little farther than a step away
            # (the distal modules' answer is continuous in the depth only to the
            # solver's tolerance): straight towards it at the rate limits, its depth
            # once reached
            x_next, m = self.straight_step(x_cmd, nearest[0])
            if m == ON_TARGET:
                return x_next, nearest[1], (ON_TARGET if nearest[1] == d_des else MOVING)
            return x_next, d_cmd, m
        # off the follow-the-leader family: straight towards the plan at d_cmd
        x_next, m = self.straight_step(x_cmd, x_plan)
        return x_next, d_cmd, (MOVING if m != HELD else HELD)

    def update(self, x_cmd: np.ndarray, d_cmd: float, d_des: float) -> InsertionUpdate:
        """One update from the command x_cmd = [feed, q] planned for depth d_cmd towards
        the desired depth d_des; a d_des outside [0, pipe length] (or not finite) holds
        the command."""
        if not (math.isfinite(d_des) and 0.0 <= d_des <= self.pipe.length):
            return InsertionUpdate(x_cmd, d_cmd, HELD)
        x_next, d_next, motion = self.move(x_cmd, d_cmd, d_des)
        f_sol, q_sol, st_sol, c_sol = self.plan(d_des)
        X_t = self.target(d_des)
        X_cmd = self.arm.fk(x_next[1:], x_next[0])
        # on the plan of the desired depth (the usual case): the same FK
        same = x_next[0] == f_sol and np.array_equal(x_next[1:], q_sol)
        X_sol = X_cmd if same else self.arm.fk(q_sol, f_sol)
        return InsertionUpdate(
            x_next,
            d_next,
            motion,
            st_sol,
            c_sol,
            float(np.linalg.norm(X_cmd[:3, 3] - X_t[:3, 3])),
            orientation_error(self.mode, X_cmd[:3, :3], X_t[:3, :3]),
            float(np.linalg.norm(X_sol[:3, 3] - X_t[:3, 3])),
            orientation_error(self.mode, X_sol[:3, :3], X_t[:3, :3]),
        )
