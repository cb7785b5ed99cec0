"""Alg. 4 (§4.2, Fig. 9): trajectory tracking in a confined space, each step warm-started."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array
from drake_snake.chain import SerialChain
from drake_snake.pipe import Pipe
from drake_snake.rotation import axis_angle_matrix
from drake_snake.solvers import METHODS, IkResult, Obstacles, Solver, Status
from drake_snake.solvers.kinematics import orientation_error, rotation_log
from drake_snake.solvers.options import ScfabrikOptions, options_for
from drake_snake.solvers.scfabrik import NO_STATUS, decided_result
from drake_snake.solvers.types import DEFAULT_TOL_ORIENTATION, DEFAULT_TOL_POSITION

__all__ = [
    "MAX_JOINT_STEP",
    "TrackResult",
    "interpolate_pose",
    "solver_step",
    "track",
    "tracking_step",
]

#: how often a failed step may be split into shorter sub-steps (2, 4, 8 ... pieces)
MAX_SUBDIVISIONS = 3
#: the largest change of any joint (rad) between consecutive configurations of the
#: dense path that track() returns
MAX_JOINT_STEP = float(np.radians(3.0))
#: how often a sub-step of a move may be halved (down to 1/16 of the move)
MAX_STEP_SUBDIVISIONS = 4
#: a reshaping sub-step moves the joints this fraction of MAX_JOINT_STEP towards its goal
RESHAPE_STEP = 0.8
#: warm local solves that settle a cold start's shape in a pipe at its target
SETTLE_SOLVES = 8
#: the most local solves one waypoint's sub-steps may take
MAX_CONTINUATION_SOLVES = 2 * 2**MAX_STEP_SUBDIVISIONS

#: per-waypoint outcomes in TrackResult.events
EVENT_STEP = "step"  # one bounded step to a clear, converged q
EVENT_SUBDIVIDED = "subdivided"  # bounded sub-steps along the tool path
EVENT_OFF_PATH = "off_path"  # converged, reached by a bounded clear joint-space move
EVENT_HELD = "held"  # no bounded clear move found: the last q held, a failure
EVENT_FAILED = "failed"  # the solver did not converge clear (its best q, bounded)
EVENT_COLD = "cold"  # a target solved from q0 before any start succeeded


@dataclass(frozen=True)
class TrackResult:
    """The outcome of :func:`track`: one IkResult per target, in order.

    ``max_joint_step`` is the largest change of any joint between consecutive
    results (rad, including from q0 to the first); ``min_clearance`` the smallest
    pipe/obstacle clearance over all steps (m, +inf without an environment);
    ``substeps`` how many solves beyond one per target the Alg. 4 fallback and the
    settling of a cold start in a pipe took;
    ``step_times`` the wall-clock seconds each target's step took.

    ``path`` (M, nq) is every configuration the arm passes through, in order, from
    the first result on: the waypoints' q and the intermediate q of sub-steps, each
    within :data:`MAX_JOINT_STEP` of the one before and, after the first, clear by the
    margin (a waypoint that cannot be reached so holds the last q); until a waypoint
    converges each is a cold start of its own (event "cold"), and the path may jump
    between those (``max_joint_step`` counts the jumps);
    ``path_index[i]`` is the row of waypoint i. ``events[i]`` says what happened at
    waypoint i (the EVENT_* names of this module); a waypoint counts as tracked
    (:attr:`tracked`) when its result converged and the tool got there along the path
    (events "cold", "step" or "subdivided").
    """

    results: tuple[IkResult, ...]
    max_joint_step: float
    min_clearance: float
    substeps: int
    step_times: tuple[float, ...] = ()
    path: np.ndarray | None = None
    path_index: tuple[int, ...] = ()
    events: tuple[str, ...] = ()

    @property
    def tracked(self) -> tuple[bool, ...]:
        """Per waypoint: converged, clear and reached along the tool path."""
        on = (EVENT_COLD, EVENT_STEP, EVENT_SUBDIVIDED)
        events = self.events or (EVENT_STEP,) * len(self.results)
        return tuple(r.success and e in on for r, e in zip(self.results, events, strict=True))

    @property
    def q(self) -> np.ndarray:
        return np.array([r.q for r in self.results])

    @property
    def success(self) -> bool:
        return all(r.success for r in self.results)

    @property
    def converged_fraction(self) -> float:
        return float(np.mean([r.success for r in self.results])) if self.results else 1.0


def interpolate_pose(X_a: np.ndarray, X_b: np.ndarray, s: float) -> np.ndarray:
    """The pose a fraction s of the way from X_a to X_b (straight line, geodesic rotation)."""
    R_rel = X_a[:3, :3].T @ X_b[:3, :3]
    w = np.empty(3)
    angle = rotation_log(np.ascontiguousarray(R_rel), 1.0, w, 0)
    X = np.eye(4)
    X[:3, 3] = (1.0 - s) * X_a[:3, 3] + s * X_b[:3, 3]
    if angle < 1e-12:
        X[:3, :3] = X_a[:3, :3]
        return X
    X[:3, :3] = X_a[:3, :3] @ axis_angle_matrix(w, s * angle)
    return X


#: the keyword arguments of track() / tracking_step() that are the Solver's, not options
_SOLVER_KEYS = ("tol_position", "tol_orientation", "max_iterations")


def _solver(
    arm: SnakeArm | SerialChain,
    mode: str,
    pipe: Pipe | None,
    method: str,
    clearance_margin: float,
    kwargs: dict[str, Any],
) -> Solver:
    """One Solver for a whole run: the Solver's own keywords, the rest the method's options."""
    opts = {k: v for k, v in kwargs.items() if k not in _SOLVER_KEYS}
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    return Solver(
        arm,
        mode=mode,
        method=method,
        pipe=pipe,
        options=options_for(method, None, **opts),
        tol_position=kwargs.get("tol_position", DEFAULT_TOL_POSITION),
        tol_orientation=kwargs.get("tol_orientation", DEFAULT_TOL_ORIENTATION),
        clearance_margin=clearance_margin,
        max_iterations=kwargs.get("max_iterations"),
    )


def track(
    arm: SnakeArm | SerialChain,
    X_BT_targets: Any,
    *,
    mode: str = "pose",
    pipe: Pipe | None = None,
    q0: np.ndarray | None = None,
    method: str = "scfabrik",
    clearance_margin: float = 0.0,
    obstacles: Obstacles | None = None,
    **solve_options: Any,
) -> TrackResult:
    """Solve a sequence of targets (N, 4, 4) in order, each from the previous solution.

    Alg. 4 in this implementation: the first target is a cold start (in a pipe settled
    towards less Eq. 6 variance by a few warm solves at it); each next one is first the
    local step from the last q (the refinement slides the arm along the wall where the
    task pushes it there); when that fails or moves a joint by more than
    MAX_JOINT_STEP, the move is continued in adaptive local sub-steps along the tool
    path; where they stop short (the arm wedged), the body is reshaped towards the
    global answer while the tool follows the path; failing that the waypoint is reached
    off the path by a bounded joint-space move, or the last q is held (see
    :func:`_bounded_step` and ``TrackResult.events``). ``solve_options``: the
    tolerances, ``max_iterations`` and the method's options, as for
    :func:`drake_snake.solve`.
    """
    if not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")
    targets = [
        _target(f"X_BT_targets[{i}]", X, mode) for i, X in enumerate(_as_list(X_BT_targets, mode))
    ]
    if not targets:
        raise ValueError("X_BT_targets must hold at least one pose")
    q_prev = np.zeros(arm.nq) if q0 is None else arm.clip(arm.check_q(q0, "q0"))
    # without q0 (and until a failed start leaves a q to go on from) a cold start is the
    # solver's own cold solve from the straight arm, not a warm start from it
    have_start = q0 is not None
    solver = _solver(arm, mode, pipe, method, clearance_margin, solve_options)
    # the local-step variant, built once for the run (not per waypoint)
    local = _local_variant(solver)
    results, events, times, path, path_index = [], [], [], [], []
    extra = 0
    X_prev = None
    started = False
    for X in targets:
        t0 = time.perf_counter()
        # until a start succeeds every waypoint is a cold start (no continuity to keep)
        if not started:
            res = solver.solve(X, q0=q_prev if have_start else None, obstacles=obstacles)
            event, seq = EVENT_COLD, [res.q]
            started = res.success
            if started and solver.pipe is not None:
                res, seq, used = _settled(solver, X, res, obstacles, local)
                extra += used
        else:
            res, event, seq, used = _bounded_step(solver, X_prev, X, q_prev, obstacles, local)
            extra += used
        times.append(time.perf_counter() - t0)
        results.append(res)
        events.append(event)
        path.extend(seq)
        path_index.append(len(path) - 1)
        # never warm-start from a configuration that cuts the wall (a failed cold start's
        # best q may, whatever its status)
        if res.success or (
            res.status is not Status.OBSTRUCTED
            and res.clearance >= solver.clearance_margin - CLEARANCE_SLACK
        ):
            q_prev = res.q
            have_start = True
        # the next move starts from where the tool is (short of X when it failed)
        X_prev = X if res.success else arm.fk(q_prev)
    q_all = np.array([q0 if q0 is not None else results[0].q] + [r.q for r in results], float)
    step = float(np.max(np.abs(np.diff(q_all, axis=0)))) if len(q_all) > 1 else 0.0
    return TrackResult(
        results=tuple(results),
        max_joint_step=step,
        min_clearance=float(min(r.clearance for r in results)),
        substeps=extra,
        step_times=tuple(times),
        path=np.array(path, float),
        path_index=tuple(path_index),
        events=tuple(events),
    )


def _local_variant(solver: Solver) -> Solver:
    """The solver's local-step variant (itself for a method without a local step)."""
    opts = solver.options
    if not opts.has_local_step:
        return solver
    return solver.with_options(cast(ScfabrikOptions, opts).local_step())


def _settled(
    solver: Solver, X: np.ndarray, res: IkResult, obstacles: Obstacles | None, local: Solver
) -> tuple[IkResult, list[np.ndarray], int]:
    """A cold start in a pipe settled at its target: up to SETTLE_SOLVES warm local
    solves at X, each from the last q (whose straightening leans the shape towards less
    Eq. 6 variance), kept while converged, clear, within MAX_JOINT_STEP of the one
    before and of less variance (``local``: the solver's local variant). Returns (the
    last result, the q's the arm passes, solves)."""
    if not solver.options.has_local_step:
        return res, [res.q], 0
    seq = [res.q]
    used = 0
    for _ in range(SETTLE_SOLVES):
        nxt = local.solve(X, q0=res.q, obstacles=obstacles)
        used += 1
        if not (
            nxt.success
            and _joint_step(res.q, nxt.q) <= MAX_JOINT_STEP
            and np.var(nxt.q) < (1.0 - 1e-3) * np.var(res.q)
        ):
            break
        res = nxt
        seq.append(res.q)
    return res, seq, used


def _joint_step(q_a: Any, q_b: Any) -> float:
    if type(q_a) is not np.ndarray or type(q_b) is not np.ndarray:
        q_a, q_b = np.asarray(q_a), np.asarray(q_b)
    return float(np.abs(q_b - q_a).max())


def _bounded_step(
    solver: Solver,
    X_a: Any,
    X_b: np.ndarray,
    q_a: np.ndarray,
    obstacles: Obstacles | None,
    sub: Solver,
) -> tuple[IkResult, str, list[np.ndarray], int]:
    """Alg. 4's continuity guarantee for one waypoint: (result, event, dense q's, solves
    beyond the first).

    The local step from q_a first: converged, clear and within MAX_JOINT_STEP of q_a it
    is one step. Otherwise the tool move X_a -> X_b is continued in local sub-steps
    (:func:`_continued`: halved where a sub-step fails or moves a joint too far, down to
    1 / 2**MAX_STEP_SUBDIVISIONS of the move); it counts when every sub-step converges
    clear within the bound. Where the sub-steps stop short, the global attempts from
    the last of them (the converged answer nearest it): within the bound of it, the
    waypoint is reached along the path; farther, it is reached by a joint-space move in
    bounded increments if every increment is clear (the tool leaves the path:
    "off_path"); otherwise the last q is held and the waypoint reported as failed
    ("held"). ``sub``: the solver's local variant (:func:`_local_variant`)."""
    opts = cast(ScfabrikOptions, solver.options)  # the one method with a local step
    first = sub.solve(X_b, q0=q_a, obstacles=obstacles)
    if first.success and _joint_step(q_a, first.q) <= MAX_JOINT_STEP:
        return first, EVENT_STEP, [first.q], 0
    last, seq, used = _continued(sub, X_a, X_b, q_a, obstacles)
    if last is not None:
        return last, EVENT_SUBDIVIDED, seq, used
    q_far = seq[-1] if seq else q_a
    if not opts.has_local_step:
        return _fallback(solver, X_b, [(q_a, [], first)], first, obstacles, used)
    retry_of = solver.with_options(opts.continuity_step())
    retry = retry_of.solve(X_b, q0=q_far, obstacles=obstacles)
    used += 1
    if retry.success and _joint_step(q_far, retry.q) <= MAX_JOINT_STEP:
        return retry, EVENT_SUBDIVIDED if seq else EVENT_STEP, [*seq, retry.q], used
    moves = [(q_far, seq, retry)]
    if seq:
        # the answer nearest where the waypoint began, reached from there
        moves.append((q_a, [], retry_of.solve(X_b, q0=q_a, obstacles=obstacles)))
        used += 1
    for start, prefix, goal in moves:
        if goal.success:
            # the body reshaped towards that answer while the tool follows the path
            last, path, n = _reshaped(sub, X_a, X_b, start, goal.q, obstacles)
            used += n
            if last is not None:
                return last, EVENT_SUBDIVIDED, [*prefix, *path], used
    best = min([first, *(m[2] for m in moves)], key=_score)
    return _fallback(solver, X_b, moves, best, obstacles, used)


def _continued(
    local: Solver, X_a: np.ndarray, X_b: np.ndarray, q_a: np.ndarray, obstacles: Obstacles | None
) -> tuple[IkResult | None, list[np.ndarray], int]:
    """The tool move X_a -> X_b in local sub-steps from q_a: each sub-step a converged,
    clear q within MAX_JOINT_STEP of the one before; a sub-step that is not is halved
    (down to 1 / 2**MAX_STEP_SUBDIVISIONS of the move), one that is lets the next be
    twice as long. Returns (the result at X_b or None, the sub-steps' q, solves)."""
    shortest = 0.5**MAX_STEP_SUBDIVISIONS
    s, h, q = 0.0, 0.5, q_a
    seq: list[np.ndarray] = []
    used = 0
    while used < MAX_CONTINUATION_SOLVES:
        t = min(1.0, s + h)
        res = local.solve(interpolate_pose(X_a, X_b, t), q0=q, obstacles=obstacles)
        used += 1
        if res.success and _joint_step(q, res.q) <= MAX_JOINT_STEP:
            seq.append(res.q)
            if t >= 1.0:
                return res, seq, used
            s, q, h = t, res.q, min(2.0 * h, 0.5)
        elif h <= shortest:
            break
        else:
            h *= 0.5
    return None, seq, used


def _reshaped(
    local: Solver,
    X_a: np.ndarray,
    X_b: np.ndarray,
    q_a: np.ndarray,
    q_goal: np.ndarray,
    obstacles: Obstacles | None,
) -> tuple[IkResult | None, list[np.ndarray], int]:
    """Reshape towards q_goal (a converged answer at X_b) while the tool follows the
    path: each local solve starts from the last q moved straight towards q_goal by a
    fraction of MAX_JOINT_STEP (RESHAPE_STEP at most, halved where a sub-step fails
    down to an eighth of it), its target the pose as far along X_a -> X_b as the shape
    is towards q_goal; the refinement puts the tool back on the path and keeps the links
    off the wall, the straightening keeps what it can of the move. Each q is a converged,
    clear sub-step within MAX_JOINT_STEP of the one before. Returns (the result at X_b
    or None, the sub-steps' q, solves)."""
    gap0 = _joint_step(q_a, q_goal)
    q, seq, used = q_a, [], 0
    step = 0.5 * RESHAPE_STEP * MAX_JOINT_STEP
    while used < MAX_CONTINUATION_SOLVES:
        gap = _joint_step(q, q_goal)
        seed = q + min(1.0, step / gap) * (q_goal - q) if gap > 0.0 else q_goal
        t = 1.0 - _joint_step(seed, q_goal) / gap0 if gap0 > 0.0 else 1.0
        res = local.solve(interpolate_pose(X_a, X_b, t), q0=seed, obstacles=obstacles)
        used += 1
        ok = res.success and _joint_step(q, res.q) <= MAX_JOINT_STEP
        if ok and t >= 1.0:
            seq.append(res.q)
            return res, seq, used
        if ok and _joint_step(res.q, q_goal) < gap - 0.1 * step:
            seq.append(res.q)
            q = res.q
            step = min(2.0 * step, RESHAPE_STEP * MAX_JOINT_STEP)
        elif step > RESHAPE_STEP * MAX_JOINT_STEP / 8.0:
            step *= 0.5
        else:
            break  # no way through here
    return None, seq, used


def _fallback(
    solver: Solver,
    X_b: np.ndarray,
    moves: list[tuple[np.ndarray, list[np.ndarray], IkResult]],
    best: IkResult,
    obstacles: Obstacles | None,
    used: int,
) -> tuple[IkResult, str, list[np.ndarray], int]:
    """A waypoint the sub-steps did not reach. ``moves``: (start q, the dense path to
    it, a result) in order of preference; the first converged result reachable from its
    start by a bounded clear joint-space move is taken ("off_path"); else ``best`` when
    it is within the bound of the last q reached and clear ("failed"); else that q held
    ("held")."""
    clearance = _clearance_measure(solver, obstacles)
    margin = solver.clearance_margin - CLEARANCE_SLACK
    for start, prefix, res in moves:
        if res.success:
            move = _joint_space_move(start, res.q, clearance, margin)
            if move is not None:
                return res, EVENT_OFF_PATH, [*prefix, *move], used
    q_far, seq = moves[0][0], moves[0][1]
    if _joint_step(q_far, best.q) <= MAX_JOINT_STEP and clearance(best.q) >= margin:
        return best, EVENT_FAILED, [*seq, best.q], used
    # hold: the waypoint measured at the last configuration, honestly not converged
    held = _held(solver, X_b, q_far, clearance(q_far))
    return held, EVENT_HELD, [*seq, held.q], used


#: a clearance this far below the margin still counts as clear (round-off)
CLEARANCE_SLACK = 1e-9


def _clearance_measure(
    solver: Solver, obstacles: Obstacles | None
) -> Callable[[np.ndarray], float]:
    """q -> the exact pipe/obstacle clearance of configuration q (m; +inf in free space)."""
    return solver.clearance_measure(obstacles)


def _held(solver: Solver, X: np.ndarray, q: np.ndarray, clearance: float) -> IkResult:
    """The IkResult of keeping configuration q for target X: its FK-measured errors
    and the status :func:`decide_status` gives them (the event says it was held)."""
    T = solver.arm.fk(q)
    pos = float(np.linalg.norm(T[:3, 3] - X[:3, 3]))
    ori = orientation_error(solver.mode, T[:3, :3], X[:3, :3])
    unreachable = float(np.linalg.norm(X[:3, 3])) > solver.arm.length
    return cast(
        IkResult,
        decided_result(
            np.array(q, float), pos, ori, clearance, solver.tol_position, solver.tol_orientation,
            solver.clearance_margin, NO_STATUS, unreachable, 0, solver.mode, solver.method,
        ),
    )  # fmt: skip


def _joint_space_move(
    q_a: np.ndarray, q_b: np.ndarray, clearance: Callable[[np.ndarray], float], margin: float
) -> list[np.ndarray] | None:
    """q_a -> q_b in straight joint-space increments of at most MAX_JOINT_STEP, every
    one clear by the margin; the increments, or None."""
    n = max(1, int(np.ceil(_joint_step(q_a, q_b) / MAX_JOINT_STEP)))
    seq = []
    for i in range(1, n + 1):
        q = q_b.copy() if i == n else q_a + (q_b - q_a) * (i / n)
        if clearance(q) < margin:
            return None
        seq.append(q)
    return seq


def tracking_step(
    arm: SnakeArm | SerialChain,
    X_BT: Any,
    q0: np.ndarray,
    X_prev: np.ndarray | None = None,
    **solve_kwargs: Any,
) -> tuple[IkResult, int]:
    """One step of Alg. 4 from the last solution q0 (reached for the last target X_prev),
    with the keyword arguments of :func:`drake_snake.solve`: :func:`solver_step` with a
    Solver built for this step. Returns (IkResult, number of extra solves)."""
    kw = dict(solve_kwargs)
    mode = kw.pop("mode", "pose")
    method = kw.pop("method", "scfabrik")
    pipe = kw.pop("pipe", None)
    margin = kw.pop("clearance_margin", 0.0)
    obstacles = kw.pop("obstacles", None)
    solver = _solver(arm, mode, pipe, method, margin, kw)
    return solver_step(solver, X_BT, q0, X_prev, obstacles)


def solver_step(
    solver: Solver,
    X_BT: Any,
    q0: np.ndarray,
    X_prev: np.ndarray | None = None,
    obstacles: Obstacles | None = None,
) -> tuple[IkResult, int]:
    """One step of Alg. 4 with a Solver, from the last solution q0 (reached for X_prev).

    When the method has a local step (its options say so): that step from the last
    shape first (continuity), then the move from X_prev split into 2, 4, 8 local
    sub-steps, and only then the solver's global attempts, keeping among their
    converged answers the one nearest q0. The first step of a run (X_prev None), and
    methods without a local step, are a plain solve.
    Returns (IkResult, number of extra solves)."""
    if X_prev is None or not solver.options.has_local_step:
        return solver.solve(X_BT, q0=q0, obstacles=obstacles), 0
    opts = cast(ScfabrikOptions, solver.options)  # the one method with a local step
    local = solver.with_options(opts.local_step())
    res = local.solve(X_BT, q0=q0, obstacles=obstacles)
    if res.success:
        return res, 0
    res, used = _subdivided(local, X_prev, X_BT, q0, res, obstacles)
    if res.success:
        return res, used
    retry = solver.with_options(opts.continuity_step()).solve(X_BT, q0=q0, obstacles=obstacles)
    return (retry if _score(retry) < _score(res) else res), used + 1


def _subdivided(
    solver: Solver,
    X_a: Any,
    X_b: Any,
    q_a: np.ndarray,
    first: IkResult,
    obstacles: Obstacles | None,
) -> tuple[IkResult, int]:
    """Re-solve the move X_a -> X_b in 2, 4, 8 ... sub-steps; the best final result."""
    best, used = first, 0
    X_b = _matrix(X_b)
    for level in range(1, MAX_SUBDIVISIONS + 1):
        pieces = 2**level
        q = q_a
        res = None
        for i in range(1, pieces + 1):
            res = solver.solve(interpolate_pose(X_a, X_b, i / pieces), q0=q, obstacles=obstacles)
            used += 1
            if not res.success:
                break
            q = res.q
        if res is not None and res.success:
            return res, used
        if res is not None and _score(res) < _score(best):
            best = res
    return best, used


def _matrix(X: Any) -> np.ndarray:
    """A target as a 4x4 array (a RigidTransform's matrix)."""
    return X.GetAsMatrix4() if hasattr(X, "GetAsMatrix4") else np.asarray(X, dtype=float)


def _score(res: IkResult) -> tuple[bool, float]:
    """Preference between results: success first, then the smaller task error."""
    return (not res.success, res.position_error / 1e-5 + res.orientation_error / 1e-4)


def _target(name: str, X: Any, mode: str) -> np.ndarray:
    """A target as a validated 4x4 pose; in position mode a 3-vector is the point, as for
    :meth:`drake_snake.Solver.solve`."""
    if mode == "position" and not hasattr(X, "GetAsMatrix4") and _shape(X) == (3,):
        X_BT = np.eye(4)
        X_BT[:3, 3] = check_finite_array(name, X, (3,))
        return X_BT
    return as_pose_matrix(name, X)


def _shape(X: Any) -> tuple[int, ...] | None:
    try:
        return np.shape(X)
    except ValueError:  # ragged: as_pose_matrix names it
        return None


def _as_list(X_BT_targets: Any, mode: str) -> list[Any]:
    if isinstance(X_BT_targets, np.ndarray):
        arr = check_finite_array("X_BT_targets", X_BT_targets)
        if mode == "position" and arr.ndim == 2 and arr.shape[1] == 3:
            return list(arr)
        if arr.ndim != 3 or arr.shape[1:] != (4, 4):
            points = " or (N, 3) in position mode" if mode == "position" else ""
            raise ValueError(f"X_BT_targets must have shape (N, 4, 4){points}, got {arr.shape}")
        return list(arr)
    return list(X_BT_targets)
