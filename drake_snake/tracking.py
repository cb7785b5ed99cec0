"""Alg. 4 (§4.2, Fig. 9): trajectory tracking in a confined space, each step warm-started."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array
from drake_snake.solvers import IkResult, Status, solve

__all__ = ["TrackResult", "interpolate_pose", "track", "tracking_step"]

#: how often a failed step may be split into shorter sub-steps (2, 4, 8 ... pieces)
MAX_SUBDIVISIONS = 3


@dataclass(frozen=True)
class TrackResult:
    """The outcome of :func:`track`: one IkResult per target, in order.

    ``max_joint_step`` is the largest change of any joint between consecutive
    results (rad, including from q0 to the first); ``min_clearance`` the smallest
    pipe/obstacle clearance over all steps (m, +inf without an environment);
    ``substeps`` how many extra intermediate solves the Alg. 4 fallback needed;
    ``step_times`` the wall-clock seconds each target's step took.
    """

    results: tuple
    max_joint_step: float
    min_clearance: float
    substeps: int
    step_times: tuple = ()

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
    results = []
    extra = 0
    X_prev = None
    times = []
    for X in targets:
        t0 = time.perf_counter()
        res, used = tracking_step(arm, X, q_prev, X_prev, **kwargs)
        times.append(time.perf_counter() - t0)
        extra += used
        results.append(res)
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
    )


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
