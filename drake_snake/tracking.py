"""Alg. 4 (§4.2, Fig. 9): trajectory tracking in a confined space, each step warm-started."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array
from drake_snake.solvers import IkResult, Status, solve

__all__ = ["MAX_JOINT_STEP", "TrackResult", "interpolate_pose", "track", "tracking_step"]

#: how often a failed step may be split into shorter sub-steps (2, 4, 8 ... pieces)
MAX_SUBDIVISIONS = 3
#: the largest change of any joint (rad) between consecutive configurations of the
#: dense path that track() returns
MAX_JOINT_STEP = float(np.radians(3.0))
#: how often a move whose joint step exceeds MAX_JOINT_STEP is split (2 ... 16 pieces)
MAX_STEP_SUBDIVISIONS = 4

#: per-waypoint outcomes in TrackResult.events
EVENT_STEP = "step"  # one bounded step to a clear, converged q
EVENT_SUBDIVIDED = "subdivided"  # bounded sub-steps along the tool path
EVENT_OFF_PATH = "off_path"  # converged, reached by a bounded clear joint-space move
EVENT_HELD = "held"  # no bounded clear move found: the last q held, a failure
EVENT_FAILED = "failed"  # the solver did not converge clear (its best q, bounded)
EVENT_COLD = "cold"  # the first target, solved from q0 (no continuity asked)


@dataclass(frozen=True)
class TrackResult:
    """The outcome of :func:`track`: one IkResult per target, in order.

    ``max_joint_step`` is the largest change of any joint between consecutive
    results (rad, including from q0 to the first); ``min_clearance`` the smallest
    pipe/obstacle clearance over all steps (m, +inf without an environment);
    ``substeps`` how many extra intermediate solves the Alg. 4 fallback needed;
    ``step_times`` the wall-clock seconds each target's step took.

    ``path`` (M, nq) is every configuration the arm passes through, in order, from
    the first result on: the waypoints' q and the intermediate q of sub-steps, each
    within :data:`MAX_JOINT_STEP` of the one before and, after the first, clear of
    the pipe by the margin (a waypoint that cannot be reached so holds the last q);
    ``path_index[i]`` is the row of waypoint i. ``events[i]`` says
    what happened at waypoint i (the EVENT_* names of this module); a waypoint counts
    as tracked (:attr:`tracked`) when its result converged and the tool got there
    along the path (events "cold", "step" or "subdivided").
    """

    results: tuple
    max_joint_step: float
    min_clearance: float
    substeps: int
    step_times: tuple = ()
    path: np.ndarray | None = None
    path_index: tuple = ()
    events: tuple = ()

    @property
    def tracked(self):
        """Per waypoint: converged, clear and reached along the tool path."""
        on = (EVENT_COLD, EVENT_STEP, EVENT_SUBDIVIDED)
        events = self.events or (EVENT_STEP,) * len(self.results)
        return tuple(r.success and e in on for r, e in zip(self.results, events, strict=True))

    @property
    def q(self):
        return np.array([r.q for r in self.results])

    @property
    def success(self):
        return all(r.success for r in self.results)

    @property
    def converged_fraction(self):
        return float(np.mean([r.success for r in self.results])) if self.results else 1.0


def interpolate_pose(X_a, X_b, s):
    """The pose a fraction s of the way from X_a to X_b (straight line, geodesic rotation)."""
    R_rel = X_a[:3, :3].T @ X_b[:3, :3]
    c = np.clip(0.5 * (np.trace(R_rel) - 1.0), -1.0, 1.0)
    angle = float(np.arccos(c))
    X = np.eye(4)
    X[:3, 3] = (1.0 - s) * X_a[:3, 3] + s * X_b[:3, 3]
    if angle < 1e-12:
        X[:3, :3] = X_a[:3, :3]
        return X
    w = np.array([R_rel[2, 1] - R_rel[1, 2], R_rel[0, 2] - R_rel[2, 0], R_rel[1, 0] - R_rel[0, 1]])
    if np.linalg.norm(w) < 1e-9:
        # a half turn: axis from the symmetric part
        k = int(np.argmax(np.diag(R_rel)))
        w = R_rel[:, k] + np.eye(3)[k]
    axis = w / np.linalg.norm(w)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    t = s * angle
    X[:3, :3] = X_a[:3, :3] @ (np.eye(3) + np.sin(t) * K + (1 - np.cos(t)) * K @ K)
    return X


def track(
    arm,
    X_BT_targets,
    mode="pose",
    pipe=None,
    q0=None,
    method="scfabrik",
    clearance_margin=0.0,
    obstacles=None,
    **solve_options,
):
    """Solve a sequence of targets (N, 4, 4) in order, each from the previous solution.

    Alg. 4 in this implementation: the solver's reaching passes already shape the
    arm to the path and push it off the wall (the end pose's influence on the
    shape); when a step still fails (not converged, or touching the wall), the
    motion from the previous target is split into shorter sub-steps whose
    solutions walk the earlier links over, up to MAX_SUBDIVISIONS halvings. The
    returned result per target is the last sub-step's.
    """
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    targets = [
        as_pose_matrix(f"X_BT_targets[{i}]", X) for i, X in enumerate(_as_list(X_BT_targets))
    ]
    if not targets:
        raise ValueError("X_BT_targets must hold at least one pose")
    q_prev = np.zeros(arm.nq) if q0 is None else arm.clip(arm.check_q(q0, "q0"))
    kwargs = dict(
        mode=mode,
        pipe=pipe,
        method=method,
        clearance_margin=clearance_margin,
        obstacles=obstacles,
        **solve_options,
    )
    results, events, times, path, path_index = [], [], [], [], []
    extra = 0
    X_prev = None
    started = False
    for X in targets:
        t0 = time.perf_counter()
        # until a start succeeds every waypoint is a cold start (no continuity to keep)
        res, used = tracking_step(arm, X, q_prev, X_prev if started else None, **kwargs)
        extra += used
        if not started:
            event, seq = EVENT_COLD, [res.q]
            started = res.success
        else:
            res, event, seq, used = _bounded_step(arm, X_prev, X, q_prev, res, kwargs)
            extra += used
        times.append(time.perf_counter() - t0)
        results.append(res)
        events.append(event)
        path.extend(seq)
        path_index.append(len(path) - 1)
        # never warm-start from a configuration that cuts the wall
        if res.success or res.status is not Status.OBSTRUCTED:
            q_prev = res.q
        X_prev = X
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


def _joint_step(q_a, q_b):
    return float(np.max(np.abs(np.asarray(q_b) - np.asarray(q_a))))


def _bounded_step(arm, X_a, X_b, q_a, res, kwargs):
    """Alg. 4's continuity guarantee for one waypoint: (result, event, dense q's, solves).

    A converged clear result within MAX_JOINT_STEP of q_a is one step. Otherwise the
    tool move X_a -> X_b is split into 2 ... 2**MAX_STEP_SUBDIVISIONS sub-steps, each
    solved from the last; it counts when every sub-step converges clear within the
    bound. Failing that, a converged clear result far away is reached by a joint-space
    move in bounded increments if every increment is clear (the tool leaves the path:
    "off_path"); otherwise q_a is held and the waypoint reported as failed ("held")."""
    if res.success and _joint_step(q_a, res.q) <= MAX_JOINT_STEP:
        return res, EVENT_STEP, [res.q], 0
    used = 0
    sub = dict(kwargs, local_only=True) if kwargs.get("method") == "scfabrik" else kwargs
    for level in range(1, MAX_STEP_SUBDIVISIONS + 1):
        pieces = 2**level
        q, seq, last = q_a, [], None
        for i in range(1, pieces + 1):
            last = solve(arm, interpolate_pose(X_a, X_b, i / pieces), q0=q, **sub)
            used += 1
            if not last.success or _joint_step(q, last.q) > MAX_JOINT_STEP:
                last = None
                break
            seq.append(last.q)
            q = last.q
        if last is not None:
            return last, EVENT_SUBDIVIDED, seq, used
    if res.success:
        seq = _joint_space_move(arm, q_a, res.q, kwargs)
        if seq is not None:
            return res, EVENT_OFF_PATH, seq, used
    margin = float(kwargs.get("clearance_margin", 0.0))
    if (
        _joint_step(q_a, res.q) <= MAX_JOINT_STEP
        and _clearance(arm, res.q, kwargs) >= margin - 1e-9
    ):
        return res, EVENT_FAILED, [res.q], used
    # hold: the waypoint measured at the last configuration, honestly not converged
    held = _measured(arm, X_b, q_a, kwargs)
    return held, EVENT_HELD, [held.q], used


def _measured(arm, X, q, kwargs):
    """The IkResult of configuration q for target X (no solve): errors by FK."""
    from drake_snake.solvers import DEFAULT_TOL_ORIENTATION, orientation_error

    mode = kwargs.get("mode", "pose")
    T = arm.fk(q)
    pos = float(np.linalg.norm(T[:3, 3] - X[:3, 3]))
    ori = orientation_error(mode, T[:3, :3], X[:3, :3])
    clear = _clearance(arm, q, kwargs)
    met = pos <= kwargs.get("tol_position", 1e-5) and ori <= kwargs.get(
        "tol_orientation", DEFAULT_TOL_ORIENTATION
    )
    if met:
        ok = clear >= float(kwargs.get("clearance_margin", 0.0)) - 1e-9
        status = Status.CONVERGED if ok else Status.OBSTRUCTED
    else:
        status = Status.MAX_ITERATIONS
    return IkResult(
        q=np.array(q, float),
        status=status,
        position_error=pos,
        orientation_error=ori,
        iterations=0,
        mode=mode,
        method=kwargs.get("method", "scfabrik"),
        within_limits=True,
        clearance=clear,
    )


def _clearance(arm, q, kwargs):
    pipe = kwargs.get("pipe")
    return float("inf") if pipe is None else float(pipe.clearance(arm, q)[1])


def _joint_space_move(arm, q_a, q_b, kwargs):
    """q_a -> q_b in straight joint-space increments of at most MAX_JOINT_STEP, every
    one clear of the pipe by the margin; the increments, or None."""
    n = max(1, int(np.ceil(_joint_step(q_a, q_b) / MAX_JOINT_STEP)))
    margin = float(kwargs.get("clearance_margin", 0.0))
    seq = []
    for i in range(1, n + 1):
        q = q_b.copy() if i == n else q_a + (q_b - q_a) * (i / n)
        if _clearance(arm, q, kwargs) < margin - 1e-9:
            return None
        seq.append(q)
    return seq


def tracking_step(arm, X_BT, q0, X_prev=None, **solve_kwargs):
    """One step of Alg. 4 from the last solution q0 (reached for the last target X_prev).

    With scfabrik: the local step from the last shape first (continuity), then the
    move from X_prev split into 2, 4, 8 local sub-steps, and only then the solver's
    global attempts, keeping among their converged answers the one nearest q0. The
    first step of a run (X_prev None), and other methods, are a plain solve.
    Returns (IkResult, number of extra solves)."""
    if X_prev is None or solve_kwargs.get("method", "scfabrik") != "scfabrik":
        return solve(arm, X_BT, q0=q0, **solve_kwargs), 0
    local = dict(solve_kwargs, local_only=True)
    res = solve(arm, X_BT, q0=q0, **local)
    if res.success:
        return res, 0
    res, used = _subdivided(arm, X_prev, X_BT, q0, res, local)
    if res.success:
        return res, used
    retry = solve(arm, X_BT, q0=q0, prefer_continuity=True, **solve_kwargs)
    return (retry if _score(retry) < _score(res) else res), used + 1


def _subdivided(arm, X_a, X_b, q_a, first: IkResult, kwargs):
    """Re-solve the move X_a -> X_b in 2, 4, 8 ... sub-steps; the best final result."""
    best, used = first, 0
    for level in range(1, MAX_SUBDIVISIONS + 1):
        pieces = 2**level
        q = q_a
        res = None
        for i in range(1, pieces + 1):
            res = solve(arm, interpolate_pose(X_a, X_b, i / pieces), q0=q, **kwargs)
            used += 1
            if not res.success:
                break
            q = res.q
        if res is not None and res.success:
            return res, used
        if res is not None and _score(res) < _score(best):
            best = res
    return best, used


def _score(res):
    """Preference between results: success first, then the smaller task error."""
    return (not res.success, res.position_error / 1e-5 + res.orientation_error / 1e-4)


def _as_list(X_BT_targets):
    if isinstance(X_BT_targets, np.ndarray):
        arr = check_finite_array("X_BT_targets", X_BT_targets)
        if arr.ndim != 3 or arr.shape[1:] != (4, 4):
            raise ValueError(f"X_BT_targets must have shape (N, 4, 4), got {arr.shape}")
        return list(arr)
    return list(X_BT_targets)
