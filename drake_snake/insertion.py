"""Follow-the-leader insertion on a base feed, beyond the paper: the tip on the pipe's
centerline at each depth, the body on the path the tip has swept, SCFABRIK (§3-§4)
where the bends are sharper than the joints allow, and at the tools' end an
inspection pose by the distal modules.

Frames: the pipe, the targets and every joint point are in B, the arm's base frame
at zero feed; the base at feed f is at ``[f, 0, 0]`` in B. The **swept path** is the
pipe's smooth centerline (arc length s from the mouth, s = 0) extended straight back
out of the mouth along the feed axis (s < 0: ``mouth - |s| e_x``), so the base lies
on it exactly when the mouth lies on B's x axis, which :func:`insert` requires.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from drake_snake._jit import jit
from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array, finite_scalar
from drake_snake.pipe import Pipe
from drake_snake.pipe_clearance import closest_points_on_polyline
from drake_snake.solvers import IkResult, Status, orientation_error, solve
from drake_snake.solvers.scfabrik import NO_STATUS, STATUS_OF_CODE, decide_status

__all__ = [
    "InsertionResult",
    "SweptPath",
    "follow_the_leader",
    "insert",
    "inspect",
    "tangent_frame",
]

MODES = ("position", "pointing", "pose")
#: largest distance (m) between the swept path's sampling polyline and the true arcs
PATH_CHORD_TOLERANCE = 1e-7
#: the mouth may be off B's x axis by at most this (m) for the base to be on the path
MOUTH_AXIS_TOL = 1e-9
#: how many distal modules re-aim the tool (pointing: 3 = 6 joints for 5 constraints,
#: pose: 4); more are taken, up to the whole arm, when these cannot
DISTAL_MODULES = {"pointing": 3, "pose": 4}
#: position tolerance of a converged depth (m)
TOL_POSITION = 1e-5


class SweptPath:
    """The swept path of a pipe for a feed along B's x axis, sampled as a polyline.

    Lines are kept as they are, arcs are sampled so that the polyline is within
    ``PATH_CHORD_TOLERANCE`` of them; every sample lies on the smooth centerline.
    ``back`` metres of the straight extension behind the mouth are included. Along the
    samples it carries the roll reference of :meth:`frame`: a frame transported along
    the centerline without twisting (double reflection), level with B's y at the mouth.
    """

    def __init__(self, pipe, back=0.0):
        if not isinstance(pipe, Pipe):
            raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
        back = finite_scalar("back", back)
        if back < 0.0:
            raise ValueError(f"back must be >= 0, got {back!r}")
        mouth = np.asarray(pipe.entry_point, dtype=float)
        self.pipe = pipe
        self.mouth_x = float(mouth[0])
        self.mouth_off_axis = math.hypot(mouth[1], mouth[2])
        t0 = np.asarray(pipe.point_at(0.0)[1])
        s_list, pts, tans = [-back, 0.0], [mouth - [back, 0.0, 0.0], mouth.copy()], [t0, t0]
        bp = np.asarray(pipe.breakpoints)
        for s0, s1 in zip(bp[:-1], bp[1:], strict=True):
            ta = pipe.point_at(s0)[1]
            tb = pipe.point_at(s1)[1]
            turn = math.acos(min(1.0, max(-1.0, float(np.dot(ta, tb)))))
            if turn < 1e-12:
                count = 1
            else:
                # an arc of radius R = L / turn: chord error h^2 / (8 R) <= tolerance
                radius = (s1 - s0) / turn
                h = math.sqrt(8.0 * radius * PATH_CHORD_TOLERANCE)
                count = max(2, math.ceil((s1 - s0) / h))
            for i in range(1, count + 1):
                s = s0 + (s1 - s0) * i / count
                p, t = pipe.point_at(s)
                s_list.append(s)
                pts.append(p)
                tans.append(t)
        self.s = np.ascontiguousarray(s_list)
        self.points = np.ascontiguousarray(pts)
        self.tangents = np.ascontiguousarray(tans)
        self.length = float(pipe.length)
        self.normals = self._transport(self.points, self.tangents)

    @staticmethod
    def _transport(P, T):
        """Rotation-minimising normals along the samples (Wang et al.'s double reflection)."""
        y = np.array([0.0, 1.0, 0.0])
        if abs(T[0] @ y) > 0.9:
            y = np.array([0.0, 0.0, 1.0])
        r = y - (y @ T[0]) * T[0]
        out = np.empty_like(P)
        out[0] = r / np.linalg.norm(r)
        for i in range(P.shape[0] - 1):
            v1 = P[i + 1] - P[i]
            c1 = float(v1 @ v1)
            r, t = out[i], T[i]
            if c1 > 0.0:
                r = r - (2.0 / c1) * float(v1 @ r) * v1
                t = t - (2.0 / c1) * float(v1 @ t) * v1
            v2 = T[i + 1] - t
            c2 = float(v2 @ v2)
            if c2 > 0.0:
                r = r - (2.0 / c2) * float(v2 @ r) * v2
            r = r - float(r @ T[i + 1]) * T[i + 1]
            out[i + 1] = r / np.linalg.norm(r)
        return out

    def check_feed_axis(self):
        """ValueError unless the mouth lies on the feed axis (B's x axis)."""
        if self.mouth_off_axis > MOUTH_AXIS_TOL * max(1.0, abs(self.mouth_x)):
            raise ValueError(
                "pipe's mouth must lie on the feed axis (B's x axis), got "
                f"{np.asarray(self.pipe.entry_point).tolist()}: the base could never be on "
                "the swept path"
            )

    def frame(self, depth, roll=0.0):
        """The tool target at ``depth``: on the centerline, x along the tangent, rolled
        by ``roll`` (rad) about it from the transported normal (the roll reference)."""
        p, x = self.pipe.point_at(depth)
        j = self.index(depth)
        r = self.normals[j + 1] if depth >= self.s[j + 1] else self.normals[j]
        y = r - (r @ x) * x
        y /= np.linalg.norm(y)
        z = np.cross(x, y)
        c, s = math.cos(roll), math.sin(roll)
        X = np.eye(4)
        X[:3, 0] = x
        X[:3, 1] = c * y + s * z
        X[:3, 2] = -s * y + c * z
        X[:3, 3] = p
        return X

    def index(self, s):
        """The index j of the piece [s_j, s_j+1] that holds arc length s."""
        j = int(np.searchsorted(self.s, s, side="right")) - 1
        return min(max(j, 0), self.s.size - 2)

    def deviation(self, P, s_max, end=None):
        """Distance (m) of each point of P (N, 3) to the path up to arc length s_max
        (``end``: the path's point there, when the caller has it)."""
        j = self.index(s_max)
        if end is None:
            end = self.pipe.point_at(s_max)[0] if s_max > 0.0 else None
        if end is None:
            end = self.points[0] + (s_max - self.s[0]) * np.array([1.0, 0.0, 0.0])
        V = np.empty((j + 2, 3))
        V[: j + 1] = self.points[: j + 1]
        V[j + 1] = end
        d = np.diff(V, axis=0)
        lens = np.linalg.norm(d, axis=1)
        dirs = np.divide(d, lens[:, None], out=np.zeros_like(d), where=lens[:, None] > 0.0)
        P = np.array(P, dtype=float, order="C")
        out, closest = np.empty(P.shape[0]), np.empty((P.shape[0], 3))
        closest_points_on_polyline(P, V, dirs, lens, out, closest)
        return out


@jit
def _walk_back(V, j, tip, a, P):
    """The follow-the-leader points: P[n] = tip on piece j of V, each earlier point the
    first point of the path, going back, at distance a[k] from the next. Returns the
    index of the piece holding P[0], or -1 when the path runs out behind the mouth."""
    n = a.shape[0]
    P[n, 0], P[n, 1], P[n, 2] = tip[0], tip[1], tip[2]
    cx, cy, cz = tip[0], tip[1], tip[2]
    for k in range(n - 1, -1, -1):
        r2 = a[k] * a[k]
        # the first vertex behind the current point that is at least a[k] away
        while j >= 0:
            dx, dy, dz = V[j, 0] - cx, V[j, 1] - cy, V[j, 2] - cz
            if dx * dx + dy * dy + dz * dz >= r2:
                break
            j -= 1
        if j < 0:
            return -1
        # the crossing on piece j: |V[j] + t (V[j+1] - V[j]) - c| = a, the smaller root
        ux, uy, uz = V[j + 1, 0] - V[j, 0], V[j + 1, 1] - V[j, 1], V[j + 1, 2] - V[j, 2]
        wx, wy, wz = V[j, 0] - cx, V[j, 1] - cy, V[j, 2] - cz
        qa = ux * ux + uy * uy + uz * uz
        qb = 2.0 * (ux * wx + uy * wy + uz * wz)
        qc = wx * wx + wy * wy + wz * wz - r2
        disc = max(qb * qb - 4.0 * qa * qc, 0.0)
        # qc >= 0 and a root in [0, 1]: the stable form of the smaller root
        t = 0.0 if qc <= 0.0 else (2.0 * qc) / (-qb + math.sqrt(disc))
        t = min(max(t, 0.0), 1.0)
        cx, cy, cz = V[j, 0] + t * ux, V[j, 1] + t * uy, V[j, 2] + t * uz
        P[k, 0], P[k, 1], P[k, 2] = cx, cy, cz
    return j


def follow_the_leader(arm, path, depth, tip=None):
    """The exact follow-the-leader shape at tip depth ``depth`` (m of centerline).

    Returns (feed, P) with P (n_modules + 1, 3) the joint points on ``path`` (a
    :class:`SweptPath`) in B; the feed is P[0]'s x, not checked against the range,
    and None when the base would have to be inside the pipe (the arm is shorter than
    the depth) or the path behind the mouth is too short for the arm (then P is None).
    """
    if tip is None:
        tip = path.pipe.point_at(depth)[0]
    P = np.empty((arm.n_modules + 1, 3))
    j = _walk_back(path.points, path.index(depth), tip, arm.link_lengths, P)
    if j < 0:
        return None, None
    # piece 0 is the straight line behind the mouth, on the feed axis
    return (float(P[0, 0]) if j == 0 else None), P


def tangent_frame(pipe, depth, roll=0.0):
    """:meth:`SweptPath.frame` of a Pipe (or of a SweptPath, which is faster when
    called many times): the tool on the centerline along the tangent, rolled by
    ``roll`` from the roll reference transported along the centerline."""
    path = pipe if isinstance(pipe, SweptPath) else SweptPath(pipe)
    return path.frame(finite_scalar("depth", depth), finite_scalar("roll", roll))


@dataclass(frozen=True)
class InsertionResult:
    """The outcome of :func:`insert`, one row per depth.

    ``feed`` (n,) m and ``q`` (n, nq) rad command the arm; ``status`` holds a
    :class:`Status` per depth; ``on_path`` says where the exact follow-the-leader shape
    was used; ``deviation`` (n,) is the largest distance of a joint point from the swept
    path (m) and ``clearance`` (n,) the pipe clearance (m); ``distal`` (n,) how many
    distal modules were re-aimed (0 in position mode); ``plan_time`` (n,) the seconds
    spent on each depth. ``inspection`` is the IkResult of the inspection pose (q of
    the whole arm, at ``feed[-1]`` of the deepest depth), or None.
    """

    depths: np.ndarray
    feed: np.ndarray
    q: np.ndarray
    status: tuple
    on_path: np.ndarray
    deviation: np.ndarray
    clearance: np.ndarray
    distal: np.ndarray
    plan_time: np.ndarray
    mode: str
    inspection: IkResult | None = None

    @property
    def success(self):
        """Every depth converged (tip within 0.01 mm, orientation as the mode asks, clear)."""
        return all(s is Status.CONVERGED for s in self.status)

    @property
    def max_deviation(self):
        return float(np.max(self.deviation)) if self.deviation.size else 0.0

    @property
    def min_clearance(self):
        return float(np.min(self.clearance)) if self.clearance.size else float("inf")

    @property
    def max_joint_step(self):
        """Largest change of any joint between consecutive depths (rad)."""
        if self.q.shape[0] < 2:
            return 0.0
        return float(np.max(np.abs(np.diff(self.q, axis=0))))


def _feed_bounds(arm, path):
    lo, hi = arm.feed_range if arm.has_feed else (0.0, 0.0)
    # the base may come up to the mouth's plane, not through it
    hi = min(hi, path.mouth_x)
    if lo > hi:
        raise ValueError(
            f"the arm's feed_range {arm.feed_range} keeps the base past the pipe's mouth "
            f"(x = {path.mouth_x:.6g} m)"
        )
    return lo, hi


def _shift(pipe, feed, cache):
    """The pipe in the frame of the base at ``feed`` (cached per feed value)."""
    if feed == 0.0:
        return pipe
    p = cache.get(feed)
    if p is None:
        X = np.eye(4)
        X[0, 3] = -feed
        p = cache[feed] = pipe.transformed(X)
    return p


def _sub_arm(arm, m):
    n = arm.n_modules
    return SnakeArm(
        m,
        arm.link_lengths[n - m :],
        arm.link_radii[n - m :],
        arm.q_lower[2 * (n - m) :],
        arm.q_upper[2 * (n - m) :],
    )


def _inv(X):
    out = np.eye(4)
    R = X[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ X[:3, 3]
    return out


def _measure(arm, q, feed, pipe, X_target, mode, margin, iterations, method):
    """An IkResult of the whole arm at (q, feed), errors by FK in B."""
    X = arm.fk(q, feed)
    pos_err = float(np.linalg.norm(X[:3, 3] - X_target[:3, 3]))
    ori_err = orientation_error(mode, X[:3, :3], X_target[:3, :3])
    clearance = float(pipe.clearance_of_points(arm.joint_points(q, feed), arm.link_radii)[1])
    tol_o = np.radians(0.01)
    code = decide_status(pos_err, ori_err, clearance, TOL_POSITION, tol_o, margin, NO_STATUS, False)
    return IkResult(
        q=q,
        status=STATUS_OF_CODE[code],
        position_error=pos_err,
        orientation_error=ori_err,
        iterations=iterations,
        mode=mode,
        method=method,
        clearance=clearance,
    )


def _distal_solve(arm, pipe, q, feed, X_target, mode, m, margin, cache):
    """Re-aim the last m modules at X_target (in B) from the frame of module n - m,
    the proximal modules keeping q; returns (q_full, IkResult of the whole arm)."""
    n = arm.n_modules
    q = np.asarray(q, dtype=float)
    if m >= n:
        sub, X_BS, q_prox = arm, np.eye(4), q[:0]
        X_BS[0, 3] = feed
    else:
        sub = _sub_arm(arm, m)
        X_BS = arm.link_frames(q, feed)[n - m - 1]
        q_prox = q[: 2 * (n - m)]
    key = ("sub", m, X_BS.tobytes())
    pipe_S = cache.get(key)
    if pipe_S is None:
        pipe_S = cache[key] = pipe.transformed(_inv(X_BS))
    X_S = _inv(X_BS) @ X_target
    res = solve(
        sub,
        X_S,
        mode=mode,
        q0=q[2 * (n - m) :] if m < n else q,
        pipe=pipe_S,
        clearance_margin=margin,
        tol_position=TOL_POSITION * 0.5,
    )
    q_full = np.concatenate([q_prox, res.q])
    return q_full, _measure(
        arm, q_full, feed, pipe, X_target, mode, margin, res.iterations, "scfabrik"
    )


def _check_depths(depths, pipe):
    d = check_finite_array("depths", depths)
    if d.ndim == 0:
        d = d[None]
    if d.ndim != 1 or d.size == 0:
        raise ValueError(f"depths must be a non-empty 1-D sequence, got shape {d.shape}")
    if np.any(d < 0.0) or np.any(d > pipe.length):
        raise ValueError(f"depths must lie in [0, {pipe.length:.6g}] m (the pipe's centerline)")
    return d.copy()


def _check_modules(name, value, n):
    """``value`` as an int in [1, n], else a ValueError naming ``name``."""
    ok = isinstance(value, (int, np.integer)) or (
        isinstance(value, (float, np.floating)) and math.isfinite(value) and int(value) == value
    )
    if isinstance(value, bool) or not ok or not 1 <= value <= n:
        raise ValueError(f"{name} must be an integer in [1, {n}], got {value!r}")
    return int(value)


def _check_roll(roll, n, mode):
    if roll is None:
        return np.zeros(n)
    if mode != "pose":
        raise ValueError(f"roll is only used in pose mode, got mode {mode!r}")
    r = check_finite_array("roll", roll)
    if r.ndim == 0:
        return np.full(n, float(r))
    if r.shape != (n,):
        raise ValueError(f"roll must be a scalar or have shape ({n},), got {r.shape}")
    return r.copy()


def insert(
    arm: SnakeArm,
    pipe: Pipe,
    depths: ArrayLike,
    mode: str = "position",
    roll: ArrayLike | None = None,
    clearance_margin: float = 0.0,
    inspection: ArrayLike | None = None,
    inspection_mode: str = "pose",
    inspection_modules: int | None = None,
) -> InsertionResult:
    """Plan a follow-the-leader insertion of ``arm`` into ``pipe`` (both in B).

    ``depths`` (m) are the tip's arc lengths along the centerline from the mouth, in
    the order to visit (increasing to insert, decreasing to retract). At each depth the
    tip sits on the centerline; where the exact follow-the-leader shape (every joint
    point on the swept path, see the module docstring) fits the joint limits, the feed
    range and the bore with ``clearance_margin`` to spare, that is the answer. Otherwise
    the body leaves the path as little as SCFABRIK with the pipe, warm-started from the
    follow-the-leader shape clipped to the limits, makes it. "pointing" and "pose"
    modes then re-aim the last modules to point the tool along the tangent (rolled by
    ``roll``, rad, a scalar or one per depth, from the roll reference of
    :meth:`SweptPath.frame`; None is 0).

    ``inspection`` (a 4x4 X_BT) is reached at the deepest depth by the distal
    ``inspection_modules`` (default: as for the mode, more when needed) with SCFABRIK,
    the proximal body staying on the path; see :func:`inspect`.
    Returns an :class:`InsertionResult`; bad input is a ValueError.
    """
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    margin = finite_scalar("clearance_margin", clearance_margin)
    if margin < 0.0:
        raise ValueError(f"clearance_margin must be >= 0, got {clearance_margin!r}")
    if not isinstance(pipe, Pipe):
        raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
    pipe.check_arm(arm, margin)
    d = _check_depths(depths, pipe)
    rolls = _check_roll(roll, d.size, mode)
    if inspection is not None:
        # checked before planning, and named as insert() calls them
        if inspection_mode not in ("pointing", "pose"):
            raise ValueError(
                f"inspection_mode must be 'pointing' or 'pose', got {inspection_mode!r}"
            )
        if inspection_mode == "pose":
            inspection = as_pose_matrix("inspection", inspection)
        else:
            if hasattr(inspection, "GetAsMatrix4"):
                inspection = inspection.GetAsMatrix4()
            inspection = check_finite_array("inspection", inspection, (4, 4))
        if inspection_modules is not None:
            _check_modules("inspection_modules", inspection_modules, arm.n_modules)
    path = SweptPath(pipe, _back_length(arm, pipe))
    path.check_feed_axis()
    lo_f, hi_f = _feed_bounds(arm, path)
    n = d.size
    feeds = np.empty(n)
    Q = np.empty((n, arm.nq))
    statuses = []
    on_path = np.zeros(n, dtype=bool)
    deviation = np.empty(n)
    clearance = np.empty(n)
    distal = np.zeros(n, dtype=np.int64)
    times = np.empty(n)
    cache: dict = {}
    q_prev = held = None
    for i in range(n):
        t0 = time.perf_counter()
        tip, tangent = pipe.point_at(d[i])
        if mode == "position":
            f, q, status, exact, P, c = _position_step(
                arm, pipe, path, d[i], tip, lo_f, hi_f, margin, q_prev, cache
            )
        else:
            X_t = path.frame(d[i], rolls[i])
            f, q, status, exact, P, c, distal[i] = _pointing_step(
                arm, pipe, path, d[i], X_t, mode, lo_f, hi_f, margin, q_prev, cache
            )
        if c < margin - 1e-9 and held is not None:
            # never into the wall: stay at the last clear configuration
            f, q, P, c = held
            status, exact = Status.OBSTRUCTED, False
        elif c >= margin - 1e-9:
            held = (f, q, P, c)
        deviation[i] = float(np.max(path.deviation(P, d[i], tip)))
        clearance[i] = c
        feeds[i], Q[i], on_path[i] = f, q, exact
        statuses.append(status)
        q_prev = q
        times[i] = time.perf_counter() - t0
    insp = None
    if inspection is not None:
        k = int(np.argmax(d))
        insp = inspect(
            arm,
            pipe,
            Q[k],
            feeds[k],
            inspection,
            mode=inspection_mode,
            n_distal=inspection_modules,
            clearance_margin=margin,
        )
    return InsertionResult(
        depths=d,
        feed=feeds,
        q=Q,
        status=tuple(statuses),
        on_path=on_path,
        deviation=deviation,
        clearance=clearance,
        distal=distal,
        plan_time=times,
        mode=mode,
        inspection=insp,
    )


def _back_length(arm, pipe):
    # enough straight path behind the mouth for the whole arm at any feed
    lo = arm.feed_range[0] if arm.has_feed else 0.0
    return max(arm.length, float(pipe.entry_point[0]) - lo) + arm.length + 1.0


def _position_step(arm, pipe, path, depth, tip, lo_f, hi_f, margin, q_prev, cache):
    """(feed, q, status, exact, joint points, clearance) at one depth in position mode."""
    f, P = follow_the_leader(arm, path, depth, tip)
    q_ftl = None
    f_ok = f is not None and lo_f - 1e-12 <= f <= hi_f + 1e-12
    if P is not None:
        # outside the range the shape is kept as the warm start at the nearest feed
        q_ftl = arm.angles_from_points(P - P[0])
        f = min(max(float(P[0, 0]), lo_f), hi_f)
        if f_ok and arm.within_limits(q_ftl):
            P = arm.joint_points(q_ftl, f)
            err = float(np.linalg.norm(P[-1] - tip))
            c = float(pipe.clearance_of_points(P, arm.link_radii)[1])
            if err <= TOL_POSITION and c >= margin - 1e-9:
                return f, q_ftl, Status.CONVERGED, True, P, c
    else:
        f = lo_f
    # off the path: SCFABRIK with the pipe at this feed, from the clipped shape first
    target = tip - np.array([f, 0.0, 0.0])
    pipe_F = _shift(pipe, f, cache)
    starts = [arm.clip(q_ftl)] if q_ftl is not None else []
    if q_prev is not None:
        starts.append(q_prev)
    if not starts:
        starts.append(np.zeros(arm.nq))
    # every start is tried; the converged, clear answer nearest the path wins
    best = None
    for q0 in starts:
        res = solve(
            arm,
            target,
            mode="position",
            q0=q0,
            pipe=pipe_F,
            clearance_margin=margin,
            tol_position=TOL_POSITION * 0.5,
        )
        dev = float(np.max(path.deviation(arm.joint_points(res.q, f), depth, tip)))
        score = (*_rank(res, margin)[:2], dev if res.success else res.position_error)
        if best is None or score < best[0]:
            best = (score, res)
    res = best[1]
    P = arm.joint_points(res.q, f)
    # the clearance measured again, independently of the solver's report, in B
    c = float(pipe.clearance_of_points(P, arm.link_radii)[1])
    err = float(np.linalg.norm(P[-1] - tip))
    status = res.status
    if status is Status.CONVERGED and (err > TOL_POSITION or c < margin - 1e-9):
        status = Status.MAX_ITERATIONS if err > TOL_POSITION else Status.OBSTRUCTED
    return f, res.q, status, False, P, c


def _pointing_step(arm, pipe, path, depth, X_t, mode, lo_f, hi_f, margin, q_prev, cache):
    """(feed, q, status, on_path, joint points, clearance, distal modules) at one depth
    in pointing or pose mode.

    The tool's last link along the tangent puts the last joint at tip - a t; walking
    the path back from there keeps every other joint on it (the feed follows), so only
    the last joint leaves the path, by what the bend requires. Pose mode then rolls the
    tool with the distal modules; where the shape does not fit, SCFABRIK does both.
    """
    tip, t = X_t[:3, 3], X_t[:3, 0]
    n = arm.n_modules
    a = arm.link_lengths
    P = np.empty((n + 1, 3))
    last = tip - a[-1] * t
    j = _walk_back(path.points, path.index(depth), last, a[:-1], P[:n])
    P[n] = tip
    if j == 0 and lo_f - 1e-12 <= P[0, 0] <= hi_f + 1e-12:
        f = min(max(float(P[0, 0]), lo_f), hi_f)
        q = arm.angles_from_points(P - P[0])
        if arm.within_limits(q):
            if mode == "pose":
                q_new, res, m = _aim(arm, pipe, q, f, X_t, mode, margin, cache)
                if res.success:
                    Pq = arm.joint_points(q_new, f)
                    return f, q_new, res.status, True, Pq, res.clearance, m
            else:
                res = _measure(arm, q, f, pipe, X_t, mode, margin, 0, "follow_the_leader")
                if res.success:
                    return f, q, res.status, True, arm.joint_points(q, f), res.clearance, 1
    f, q, status, _, P, c = _position_step(
        arm, pipe, path, depth, tip, lo_f, hi_f, margin, q_prev, cache
    )
    q_new, res, m = _aim(arm, pipe, q, f, X_t, mode, margin, cache)
    return f, q_new, res.status, False, arm.joint_points(q_new, f), res.clearance, m


def _rank(res, margin):
    """Sort key of candidate results: converged, then clear, then the smaller error."""
    return (not res.success, res.clearance < margin - 1e-9, res.position_error)


def _aim(arm, pipe, q, f, X_t, mode, margin, cache):
    """Point (and roll) the tool along X_t with the fewest distal modules that can;
    returns (q, IkResult of the whole arm, modules used)."""
    n = arm.n_modules
    m0 = min(DISTAL_MODULES[mode], n)
    best = None
    for m in sorted({m0, min(n, m0 + 2), n}):
        q_new, res = _distal_solve(arm, pipe, q, f, X_t, mode, m, margin, cache)
        if best is None or _rank(res, margin) < _rank(best[1], margin):
            best = (q_new, res, m)
        if res.success:
            break
    return best


def inspect(
    arm,
    pipe,
    q,
    feed,
    X_BT_target,
    mode="pose",
    n_distal=None,
    clearance_margin=0.0,
):
    """An inspection pose off the centerline: the last ``n_distal`` modules reach
    ``X_BT_target`` (in B) by SCFABRIK with the pipe, from the frame of the proximal
    body, which keeps (q, feed). ``n_distal=None`` tries the mode's default and then
    more modules. Returns an IkResult of the whole arm (q of all the joints; errors by
    FK at ``feed``; clearance against the pipe)."""
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    if mode not in ("pointing", "pose"):
        raise ValueError(f"mode must be 'pointing' or 'pose', got {mode!r}")
    if not isinstance(pipe, Pipe):
        raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
    q = arm.check_q(q)
    f = arm.check_feed(feed)
    margin = finite_scalar("clearance_margin", clearance_margin)
    if margin < 0.0:
        raise ValueError(f"clearance_margin must be >= 0, got {clearance_margin!r}")
    if hasattr(X_BT_target, "GetAsMatrix4"):
        X_BT_target = X_BT_target.GetAsMatrix4()
    X = check_finite_array("X_BT_target", X_BT_target, (4, 4))
    n = arm.n_modules
    if n_distal is None:
        m0 = min(DISTAL_MODULES[mode], n)
        counts = sorted({m0, min(n, m0 + 1), min(n, m0 + 2)})
    else:
        counts = [_check_modules("n_distal", n_distal, n)]
    cache = {}
    best = None
    for m in counts:
        _, res = _distal_solve(arm, pipe, q, f, X, mode, m, margin, cache)
        if best is None or (res.success, -res.position_error) > (
            best.success,
            -best.position_error,
        ):
            best = res
        if res.success:
            break
    return best
