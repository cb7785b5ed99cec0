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
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from drake_snake._jit import announce_compile, jit, jit_leaf
from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array, finite_scalar
from drake_snake.chain import SerialChain
from drake_snake.pipe import Pipe
from drake_snake.pipe_clearance import piece_projection, segment_max_distances
from drake_snake.solvers import IkResult, Status, solve
from drake_snake.solvers.chain_fit import FIT_ITERATIONS, fit_points
from drake_snake.solvers.chain_ik import measure as chain_measure
from drake_snake.solvers.kinematics import advance_frame, chain_from_q, task_errors
from drake_snake.solvers.scfabrik import CONVERGED, NO_STATUS, decide_status, ik_result
from drake_snake.solvers.solver import arm_cache

__all__ = [
    "DepthPlan",
    "DepthPlanner",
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
#: orientation tolerance of a converged depth (rad; 0.01 deg)
TOL_ORIENTATION = math.radians(0.01)


class SweptPath:
    """The swept path of a pipe for a feed along B's x axis, sampled as a polyline.

    Lines are kept as they are, arcs are sampled so that the polyline is within
    ``PATH_CHORD_TOLERANCE`` of them; every sample lies on the smooth centerline.
    ``back`` metres of the straight extension behind the mouth are included. Along the
    samples it carries the roll reference of :meth:`frame`: a frame transported along
    the centerline without twisting (double reflection), level with B's y at the mouth.
    """

    def __init__(self, pipe: Pipe, back: float = 0.0) -> None:
        if not isinstance(pipe, Pipe):
            raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
        back = finite_scalar("back", back)
        if back < 0.0:
            raise ValueError(f"back must be >= 0, got {back!r}")
        mouth = np.asarray(pipe.entry_point, dtype=float)
        self.pipe = pipe
        self._back = back
        self.mouth_x = float(mouth[0])
        self.mouth_off_axis = math.hypot(mouth[1], mouth[2])
        self.length = float(pipe.length)
        kinds, data = pipe.primitive_table()
        self._kinds, self._data = kinds, data
        self._prim_s = np.asarray(pipe.breakpoints)
        announce_compile(_sample_path, "insertion")
        self.s, self.points, self.tangents, self.normals = _sample_path(
            kinds, data, self._prim_s, self.length, mouth, back, PATH_CHORD_TOLERANCE
        )
        #: the pieces of the sampling polyline: unit directions and lengths
        self.dirs, self.lens = _pieces(self.points)
        # the pipe as its clearance kernel takes it
        self._bore = (
            float(pipe.radius),
            np.asarray(pipe.entry_point),
            np.asarray(pipe.entry_normal),
            np.asarray(pipe.vertices),
            np.asarray(pipe.directions),
            np.asarray(pipe.piece_lengths),
        )

    def __reduce__(self) -> tuple[type[SweptPath], tuple[Pipe, float]]:
        # built again where it is unpickled (a worker process): a fraction of a
        # millisecond, and its arrays are then the kernels' own types
        return (SweptPath, (self.pipe, self._back))

    def check_feed_axis(self) -> None:
        """ValueError unless the mouth lies on the feed axis (B's x axis)."""
        if self.mouth_off_axis > MOUTH_AXIS_TOL * max(1.0, abs(self.mouth_x)):
            raise ValueError(
                "pipe's mouth must lie on the feed axis (B's x axis), got "
                f"{np.asarray(self.pipe.entry_point).tolist()}: the base could never be on "
                "the swept path"
            )

    def point_at(self, depth: float) -> tuple[np.ndarray, np.ndarray]:
        """(point, unit tangent) of the smooth centerline at arc length ``depth`` (the
        pipe's :meth:`Pipe.point_at`, compiled)."""
        p, t = np.empty(3), np.empty(3)
        _point_at(self._kinds, self._data, self._prim_s, self.length, float(depth), p, t)
        return p, t

    def frame(self, depth: float, roll: float = 0.0) -> np.ndarray:
        """The tool target at ``depth``: on the centerline, x along the tangent, rolled
        by ``roll`` (rad) about it from the transported normal (the roll reference)."""
        X = np.empty((4, 4))
        _frame_into(
            self._kinds, self._data, self._prim_s, self.length, self.s, self.normals,
            float(depth), float(roll), X,
        )  # fmt: skip
        return X

    def index(self, s: float) -> int:
        """The index j of the piece [s_j, s_j+1] that holds arc length s."""
        return int(_index(self.s, float(s)))

    def deviation(self, P: ArrayLike, s_max: float, end: ArrayLike | None = None) -> np.ndarray:
        """Distance (m) of each point of P (N, 3) to the path up to arc length s_max
        (``end``: the path's point there, when the caller has it)."""
        P = np.array(P, dtype=float, order="C")
        if end is None:
            end = self.point_at(s_max)[0] if s_max > 0.0 else None
        if end is None:
            end = self.points[0] + (s_max - self.s[0]) * np.array([1.0, 0.0, 0.0])
        out = np.empty(P.shape[0])
        _deviation(
            self.points, self.dirs, self.lens, self.s, float(s_max), np.asarray(end, float), P,
            np.full(P.shape[0], -1, dtype=np.int64), out,
        )  # fmt: skip
        return out


@jit_leaf
def _point_at(
    kinds: np.ndarray,
    data: np.ndarray,
    prim_s: np.ndarray,
    length: float,
    s: float,
    p: np.ndarray,
    t: np.ndarray,
) -> None:
    """:meth:`Pipe.point_at` on the primitive table (point into p, tangent into t)."""
    s = min(max(s, 0.0), length)
    lo, hi = 0, prim_s.shape[0]
    while lo < hi:  # the first breakpoint > s
        mid = (lo + hi) // 2
        if prim_s[mid] <= s:
            lo = mid + 1
        else:
            hi = mid
    i = min(max(lo - 1, 0), kinds.shape[0] - 1)
    ds = s - prim_s[i]
    if kinds[i] == 0:
        for k in range(3):
            p[k] = data[i, k] + ds * data[i, 3 + k]
            t[k] = data[i, 3 + k]
        return
    a = ds / data[i, 9]
    c, sn = math.cos(a), math.sin(a)
    for k in range(3):
        p[k] = data[i, k] + data[i, 9] * (c * data[i, 3 + k] + sn * data[i, 6 + k])
        t[k] = -sn * data[i, 3 + k] + c * data[i, 6 + k]


@jit
def _sample_path(
    kinds: np.ndarray,
    data: np.ndarray,
    prim_s: np.ndarray,
    length: float,
    mouth: np.ndarray,
    back: float,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The swept path's samples (s, points, tangents) and transported normals: the
    straight piece behind the mouth, lines as they are, arcs within ``tol``."""
    m = kinds.shape[0]
    ta, tb, p = np.empty(3), np.empty(3), np.empty(3)
    counts = np.empty(m, dtype=np.int64)
    total = 2
    for i in range(m):
        s0, s1 = prim_s[i], prim_s[i + 1]
        _point_at(kinds, data, prim_s, length, s0, p, ta)
        _point_at(kinds, data, prim_s, length, s1, p, tb)
        dot = ta[0] * tb[0] + ta[1] * tb[1] + ta[2] * tb[2]
        turn = math.acos(min(1.0, max(-1.0, dot)))
        if turn < 1e-12:
            counts[i] = 1
        else:
            # an arc of radius R = L / turn: chord error h^2 / (8 R) <= tolerance
            h = math.sqrt(8.0 * ((s1 - s0) / turn) * tol)
            counts[i] = max(2, math.ceil((s1 - s0) / h))
        total += counts[i]
    S = np.empty(total)
    P = np.empty((total, 3))
    T = np.empty((total, 3))
    _point_at(kinds, data, prim_s, length, 0.0, p, ta)
    S[0], S[1] = -back, 0.0
    for k in range(3):
        P[0, k] = mouth[k]
        P[1, k] = mouth[k]
        T[0, k] = ta[k]
        T[1, k] = ta[k]
    P[0, 0] = mouth[0] - back
    r = 2
    for i in range(m):
        s0, s1 = prim_s[i], prim_s[i + 1]
        for c in range(1, counts[i] + 1):
            s = s0 + (s1 - s0) * c / counts[i]
            S[r] = s
            _point_at(kinds, data, prim_s, length, s, P[r], T[r])
            r += 1
    return S, P, T, _transport(P, T)


@jit
def _transport(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Rotation-minimising normals along the samples (Wang et al.'s double reflection)."""
    n = P.shape[0]
    out = np.empty((n, 3))
    y0, y1, y2 = 0.0, 1.0, 0.0
    if abs(T[0, 1]) > 0.9:
        y0, y1, y2 = 0.0, 0.0, 1.0
    d = y0 * T[0, 0] + y1 * T[0, 1] + y2 * T[0, 2]
    r0, r1, r2 = y0 - d * T[0, 0], y1 - d * T[0, 1], y2 - d * T[0, 2]
    nr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    out[0, 0], out[0, 1], out[0, 2] = r0 / nr, r1 / nr, r2 / nr
    for i in range(n - 1):
        v0, v1, v2 = P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1], P[i + 1, 2] - P[i, 2]
        c1 = v0 * v0 + v1 * v1 + v2 * v2
        r0, r1, r2 = out[i, 0], out[i, 1], out[i, 2]
        t0, t1, t2 = T[i, 0], T[i, 1], T[i, 2]
        if c1 > 0.0:
            f = (2.0 / c1) * (v0 * r0 + v1 * r1 + v2 * r2)
            r0, r1, r2 = r0 - f * v0, r1 - f * v1, r2 - f * v2
            f = (2.0 / c1) * (v0 * t0 + v1 * t1 + v2 * t2)
            t0, t1, t2 = t0 - f * v0, t1 - f * v1, t2 - f * v2
        w0, w1, w2 = T[i + 1, 0] - t0, T[i + 1, 1] - t1, T[i + 1, 2] - t2
        c2 = w0 * w0 + w1 * w1 + w2 * w2
        if c2 > 0.0:
            f = (2.0 / c2) * (w0 * r0 + w1 * r1 + w2 * r2)
            r0, r1, r2 = r0 - f * w0, r1 - f * w1, r2 - f * w2
        f = r0 * T[i + 1, 0] + r1 * T[i + 1, 1] + r2 * T[i + 1, 2]
        r0, r1, r2 = r0 - f * T[i + 1, 0], r1 - f * T[i + 1, 1], r2 - f * T[i + 1, 2]
        nr = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        out[i + 1, 0], out[i + 1, 1], out[i + 1, 2] = r0 / nr, r1 / nr, r2 / nr
    return out


def _pieces(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d = np.diff(V, axis=0)
    lens = np.linalg.norm(d, axis=1)
    dirs = np.divide(d, lens[:, None], out=np.zeros_like(d), where=lens[:, None] > 0.0)
    return np.ascontiguousarray(dirs), np.ascontiguousarray(lens)


@jit_leaf
def _index(S: np.ndarray, s: float) -> int:
    """The index j of the piece [S[j], S[j+1]] that holds s (clamped to the pieces)."""
    lo, hi = 0, S.shape[0]
    while lo < hi:  # the first sample > s
        mid = (lo + hi) // 2
        if S[mid] <= s:
            lo = mid + 1
        else:
            hi = mid
    return min(max(lo - 1, 0), S.shape[0] - 2)


@jit
def _frame_into(
    kinds: np.ndarray,
    data: np.ndarray,
    prim_s: np.ndarray,
    length: float,
    S: np.ndarray,
    normals: np.ndarray,
    depth: float,
    roll: float,
    X: np.ndarray,
) -> None:
    """:meth:`SweptPath.frame` into X (4x4)."""
    p = np.empty(3)
    x = np.empty(3)
    _point_at(kinds, data, prim_s, length, depth, p, x)
    j = _index(S, depth)
    jr = j + 1 if depth >= S[j + 1] else j
    r0, r1, r2 = normals[jr, 0], normals[jr, 1], normals[jr, 2]
    d = r0 * x[0] + r1 * x[1] + r2 * x[2]
    y0, y1, y2 = r0 - d * x[0], r1 - d * x[1], r2 - d * x[2]
    ny = math.sqrt(y0 * y0 + y1 * y1 + y2 * y2)
    y0, y1, y2 = y0 / ny, y1 / ny, y2 / ny
    z0, z1, z2 = x[1] * y2 - x[2] * y1, x[2] * y0 - x[0] * y2, x[0] * y1 - x[1] * y0
    c, s = math.cos(roll), math.sin(roll)
    X[0, 0], X[1, 0], X[2, 0] = x[0], x[1], x[2]
    X[0, 1], X[1, 1], X[2, 1] = c * y0 + s * z0, c * y1 + s * z1, c * y2 + s * z2
    X[0, 2], X[1, 2], X[2, 2] = -s * y0 + c * z0, -s * y1 + c * z1, -s * y2 + c * z2
    X[0, 3], X[1, 3], X[2, 3] = p[0], p[1], p[2]
    X[3, 0], X[3, 1], X[3, 2], X[3, 3] = 0.0, 0.0, 0.0, 1.0


@jit_leaf
def _last_piece_d2(
    px: float,
    py: float,
    pz: float,
    V: np.ndarray,
    j: int,
    ex: float,
    ey: float,
    ez: float,
    last: float,
) -> float:
    """Squared distance of the point to the segment V[j] -> V[j] + (ex, ey, ez) of
    length ``last``."""
    wx, wy, wz = px - V[j, 0], py - V[j, 1], pz - V[j, 2]
    t = 0.0
    if last > 0.0:
        t = min(max((wx * ex + wy * ey + wz * ez) / last, 0.0), last) / last
    rx, ry, rz = wx - t * ex, wy - t * ey, wz - t * ez
    return rx * rx + ry * ry + rz * rz


@jit_leaf
def _deviation(
    V: np.ndarray,
    dirs: np.ndarray,
    lens: np.ndarray,
    S: np.ndarray,
    s_max: float,
    end: np.ndarray,
    P: np.ndarray,
    hint: np.ndarray,
    out: np.ndarray,
) -> None:
    """out[i] = the distance of P[i] to the path V up to arc length s_max (the pieces
    before the one holding s_max, then that piece's part up to ``end``). hint[i] >= 0
    names the piece P[i] was put on (the last one: the part up to ``end``): when P[i]
    is within 1e-12 m of it, no piece can be nearer by more than that, so the others
    are not searched."""
    j = _index(S, s_max)
    ex, ey, ez = end[0] - V[j, 0], end[1] - V[j, 1], end[2] - V[j, 2]
    last = math.sqrt(ex * ex + ey * ey + ez * ez)
    for i in range(P.shape[0]):
        px, py, pz = P[i, 0], P[i, 1], P[i, 2]
        best = np.inf
        h = hint[i]
        if 0 <= h < j:
            best = piece_projection(px, py, pz, V, dirs, lens, h)[0]
        elif h == j:
            best = _last_piece_d2(px, py, pz, V, j, ex, ey, ez, last)
        if best > 1e-24:
            for k in range(j):
                d2 = piece_projection(px, py, pz, V, dirs, lens, k)[0]
                if d2 < best:
                    best = d2
            d2 = _last_piece_d2(px, py, pz, V, j, ex, ey, ez, last)
            if d2 < best:
                best = d2
        out[i] = math.sqrt(best)


@jit_leaf
def _walk_back(
    V: np.ndarray, j: int, tip: np.ndarray, a: np.ndarray, P: np.ndarray, J: np.ndarray
) -> int:
    """The follow-the-leader points: P[n] = tip on piece j of V, each earlier point the
    first point of the path, going back, at distance a[k] from the next; J[k] the piece
    of P[k]. Returns the index of the piece holding P[0], or -1 when the path runs out
    behind the mouth."""
    n = a.shape[0]
    P[n, 0], P[n, 1], P[n, 2] = tip[0], tip[1], tip[2]
    J[n] = j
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
        J[k] = j
    return j


@jit
def _shape_angles(P: np.ndarray, q: np.ndarray) -> None:
    """The paper's Shape2angle (Alg. 1, line 7) of joint points P (n+1, 3) into q: each
    link direction in the previous link's frame as (cos y cos p, sin y cos p, -sin p),
    as :meth:`SnakeArm.angles_from_points` (the yaw 0 at the pitch singularity)."""
    R = np.eye(3)
    for k in range(P.shape[0] - 1):
        d0, d1, d2 = P[k + 1, 0] - P[k, 0], P[k + 1, 1] - P[k, 1], P[k + 1, 2] - P[k, 2]
        L = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        d0, d1, d2 = d0 / L, d1 / L, d2 / L
        v0 = R[0, 0] * d0 + R[1, 0] * d1 + R[2, 0] * d2
        v1 = R[0, 1] * d0 + R[1, 1] * d1 + R[2, 1] * d2
        v2 = R[0, 2] * d0 + R[1, 2] * d1 + R[2, 2] * d2
        horiz = math.hypot(v0, v1)
        pitch = math.atan2(-v2, horiz)
        yaw = math.atan2(v1, v0) if horiz > 1e-15 else 0.0
        q[2 * k] = yaw
        q[2 * k + 1] = pitch
        advance_frame(R, yaw, pitch)


@jit
def _measure_at(
    q: np.ndarray,
    f: float,
    a: np.ndarray,
    radii: np.ndarray,
    X_t: np.ndarray,
    orient: int,
    bore: float,
    entry: np.ndarray,
    normal: np.ndarray,
    verts: np.ndarray,
    dirs: np.ndarray,
    lens: np.ndarray,
    margin: float,
    P: np.ndarray,
) -> tuple[int, float, float, float]:
    """The whole arm at (q, feed f): its joint points in B into P, then (status code,
    position error, orientation error (orient 0 none, 1 pointing, 2 rotation), pipe
    clearance) against the target X_t, by the arm's forward kinematics."""
    n = a.shape[0]
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    for k in range(n + 1):
        P[k, 0] += f
    target = np.empty(3)
    R_t = np.empty((3, 3))
    for i in range(3):
        target[i] = X_t[i, 3]
        for j in range(3):
            R_t[i, j] = X_t[i, j]
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    c = _clearance(P, radii, bore, entry, normal, verts, dirs, lens)
    code = decide_status(e_p, e_o, c, TOL_POSITION, TOL_ORIENTATION, margin, NO_STATUS, False)
    return code, e_p, e_o, c


@jit
def _clearance(
    P: np.ndarray,
    radii: np.ndarray,
    bore: float,
    entry: np.ndarray,
    normal: np.ndarray,
    verts: np.ndarray,
    dirs: np.ndarray,
    lens: np.ndarray,
) -> float:
    """:meth:`Pipe.clearance_of_points` (the smallest over the links)."""
    n = P.shape[0] - 1
    far = segment_max_distances(P[:n], P[1:], entry, normal, verts, dirs, lens)
    c = np.inf
    for k in range(n):
        c = min(c, bore - radii[k] - far[k])
    return c


@jit
def _clearance_at(
    q: np.ndarray,
    f: float,
    a: np.ndarray,
    radii: np.ndarray,
    bore: float,
    entry: np.ndarray,
    normal: np.ndarray,
    verts: np.ndarray,
    dirs: np.ndarray,
    lens: np.ndarray,
) -> float:
    """The pipe clearance (m) of the whole arm at (q, feed f), by its forward kinematics."""
    n = a.shape[0]
    P = np.empty((n + 1, 3))
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    for k in range(n + 1):
        P[k, 0] += f
    return _clearance(P, radii, bore, entry, normal, verts, dirs, lens)


@jit
def _exact_position(
    path: tuple[Any, ...],
    depth: float,
    a: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    lo_f: float,
    hi_f: float,
    margin: float,
    radii: np.ndarray,
    pipe: tuple[Any, ...],
    q: np.ndarray,
    P: np.ndarray,
    J: np.ndarray,
    out: np.ndarray,
) -> int:
    """The follow-the-leader shape at ``depth``, position mode. Returns 0 when it is the
    answer (within the limits, the feed range and the bore; q, P (joint points in B),
    out = [feed, clearance, deviation, tip]), 1 when it exists but is not (q its
    angles, out[0] the feed clamped into the range), 2 when the path is too short."""
    kinds, data, prim_s, length, V, S, vdirs, vlens = path
    bore, entry, normal, verts, dirs, lens = pipe
    n = a.shape[0]
    tip = np.empty(3)
    t = np.empty(3)
    _point_at(kinds, data, prim_s, length, depth, tip, t)
    for i in range(3):
        out[3 + i] = tip[i]
    jj = _walk_back(V, _index(S, depth), tip, a, P, J)
    if jj < 0:
        out[0] = lo_f
        return 2
    f_ok = jj == 0 and lo_f - 1e-12 <= P[0, 0] <= hi_f + 1e-12
    _shape_angles(P, q)
    f = min(max(P[0, 0], lo_f), hi_f)
    out[0] = f
    if not f_ok:
        return 1
    for i in range(2 * n):
        if q[i] < lo[i] or q[i] > hi[i]:
            return 1
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    for k in range(n + 1):
        P[k, 0] += f
    e = 0.0
    for i in range(3):
        e += (P[n, i] - tip[i]) ** 2
    c = _clearance(P, radii, bore, entry, normal, verts, dirs, lens)
    if math.sqrt(e) > TOL_POSITION or c < margin - 1e-9:
        return 1
    out[1] = c
    out[2] = _max_deviation(V, vdirs, vlens, S, depth, tip, P, J)
    return 0


@jit
def _max_deviation(
    V: np.ndarray,
    vdirs: np.ndarray,
    vlens: np.ndarray,
    S: np.ndarray,
    depth: float,
    tip: np.ndarray,
    P: np.ndarray,
    J: np.ndarray,
) -> float:
    dev = np.empty(P.shape[0])
    _deviation(V, vdirs, vlens, S, depth, tip, P, J, dev)
    return dev.max()


@jit
def _exact_pointing(
    path: tuple[Any, ...],
    depth: float,
    X_t: np.ndarray,
    orient: int,
    a: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    lo_f: float,
    hi_f: float,
    margin: float,
    radii: np.ndarray,
    pipe: tuple[Any, ...],
    q: np.ndarray,
    P: np.ndarray,
    J: np.ndarray,
    out: np.ndarray,
) -> int:
    """The follow-the-leader shape at ``depth`` with the last link along the target's
    x axis: the last joint at tip - a_n x, the path walked back from there. Returns 0
    when it meets the target X_t (pointing: orient 1) within the limits, the feed range
    and the bore (q, P, out = [feed, clearance, deviation]); 3 when it is within the
    limits and the feed range (q, out[0] the feed: pose mode rolls it next); 1 when it
    is not."""
    kinds, data, prim_s, length, V, S, vdirs, vlens = path
    bore, entry, normal, verts, dirs, lens = pipe
    n = a.shape[0]
    last = np.empty(3)
    tip = np.empty(3)
    for i in range(3):
        tip[i] = X_t[i, 3]
        last[i] = X_t[i, 3] - a[n - 1] * X_t[i, 0]
    jj = _walk_back(V, _index(S, depth), last, a[: n - 1], P[:n], J[:n])
    P[n, 0], P[n, 1], P[n, 2] = tip[0], tip[1], tip[2]
    J[n] = -1
    if jj != 0 or not (lo_f - 1e-12 <= P[0, 0] <= hi_f + 1e-12):
        return 1
    f = min(max(P[0, 0], lo_f), hi_f)
    out[0] = f
    _shape_angles(P, q)
    for i in range(2 * n):
        if q[i] < lo[i] or q[i] > hi[i]:
            return 1
    if orient == 2:
        return 3
    code, e_p, e_o, c = _measure_at(
        q, f, a, radii, X_t, orient, bore, entry, normal, verts, dirs, lens, margin, P
    )
    if code != CONVERGED:
        return 1
    out[1] = c
    out[2] = _max_deviation(V, vdirs, vlens, S, depth, tip, P, J)
    return 0


def follow_the_leader(
    arm: SnakeArm, path: SweptPath, depth: float, tip: ArrayLike | None = None
) -> tuple[float | None, np.ndarray | None]:
    """The exact follow-the-leader shape at tip depth ``depth`` (m of centerline).

    Returns (feed, P) with P (n_modules + 1, 3) the joint points on ``path`` (a
    :class:`SweptPath`) in B; the feed is P[0]'s x, not checked against the range,
    and None when the base would have to be inside the pipe (the arm is shorter than
    the depth) or the path behind the mouth is too short for the arm (then P is None).
    """
    if tip is None:
        tip = path.point_at(depth)[0]
    P = np.empty((arm.n_modules + 1, 3))
    J = np.empty(arm.n_modules + 1, dtype=np.int64)
    tip = np.asarray(tip, dtype=float)
    j = _walk_back(path.points, path.index(depth), tip, _arm_arrays(arm)[0], P, J)
    if j < 0:
        return None, None
    # piece 0 is the straight line behind the mouth, on the feed axis
    return (float(P[0, 0]) if j == 0 else None), P


def tangent_frame(pipe: Pipe | SweptPath, depth: float, roll: float = 0.0) -> np.ndarray:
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
    def success(self) -> bool:
        """Every depth converged (tip within 0.01 mm, orientation as the mode asks, clear)."""
        return all(s is Status.CONVERGED for s in self.status)

    @property
    def max_deviation(self) -> float:
        return float(np.max(self.deviation)) if self.deviation.size else 0.0

    @property
    def min_clearance(self) -> float:
        return float(np.min(self.clearance)) if self.clearance.size else float("inf")

    @property
    def max_joint_step(self) -> float:
        """Largest change of any joint between consecutive depths (rad)."""
        if self.q.shape[0] < 2:
            return 0.0
        return float(np.max(np.abs(np.diff(self.q, axis=0))))


def _feed_bounds(arm: SnakeArm | SerialChain, path: SweptPath) -> tuple[float, float]:
    lo, hi = cast("tuple[float, float]", arm.feed_range) if arm.has_feed else (0.0, 0.0)
    # the base may come up to the mouth's plane, not through it
    hi = min(hi, path.mouth_x)
    if lo > hi:
        raise ValueError(
            f"the arm's feed_range {arm.feed_range} keeps the base past the pipe's mouth "
            f"(x = {path.mouth_x:.6g} m)"
        )
    return lo, hi


#: the most moved pipes a plan keeps (per feed, per distal base frame)
KEPT_PIPES = 64


def _keep(cache: dict[Any, Any], key: Any, value: Any) -> Any:
    """cache[key] = value, the moved pipes dropped first when there are too many."""
    if len(cache) > KEPT_PIPES:
        bore = cache.get("bore")
        cache.clear()
        if bore is not None:
            cache["bore"] = bore
    cache[key] = value
    return value


def _shift(pipe: Pipe, feed: float, cache: dict[Any, Any]) -> Pipe:
    """The pipe in the frame of the base at ``feed`` (cached per feed value)."""
    if feed == 0.0:
        return pipe
    p = cache.get(feed)
    if p is None:
        X = np.eye(4)
        X[0, 3] = -feed
        p = _keep(cache, feed, pipe.transformed(X))
    return p


def _sub_arm(arm: SnakeArm, m: int) -> SnakeArm:
    """The last m modules of ``arm`` as an arm of their own (kept by the arm)."""
    kept = cast("dict[int, SnakeArm]", arm_cache(arm, "distal_arms"))  # a SnakeArm keeps one
    sub = kept.get(m)
    if sub is None:
        n = arm.n_modules
        sub = kept[m] = SnakeArm(
            m,
            arm.link_lengths[n - m :],
            arm.link_radii[n - m :],
            arm.q_lower[2 * (n - m) :],
            arm.q_upper[2 * (n - m) :],
        )
    return sub


def _arm_arrays(arm: SnakeArm) -> tuple[np.ndarray, ...]:
    """(link lengths, link radii, q_lower, q_upper) of ``arm`` as writable C arrays (the
    kernels' one signature; kept by the arm)."""
    kept = arm_cache(arm, "insertion")
    arrays = None if kept is None else kept.get("arrays")
    if arrays is None:
        arrays = tuple(
            np.array(v, dtype=np.float64, order="C", copy=True)
            for v in (arm.link_lengths, arm.link_radii, arm.q_lower, arm.q_upper)
        )
        if kept is not None:
            kept["arrays"] = arrays
    return arrays


def _inv(X: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    R = X[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ X[:3, 3]
    return out


_ORIENT = {"position": 0, "pointing": 1, "pose": 2}


def _bore(pipe: Pipe) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The pipe as the clearance kernel takes it."""
    return (
        float(pipe.radius),
        np.asarray(pipe.entry_point),
        np.asarray(pipe.entry_normal),
        np.asarray(pipe.vertices),
        np.asarray(pipe.directions),
        np.asarray(pipe.piece_lengths),
    )


def _measure(
    arm: SnakeArm,
    q: np.ndarray,
    feed: float,
    pipe: Pipe,
    X_target: ArrayLike,
    mode: str,
    margin: float,
    iterations: int,
    method: str,
    bore: tuple[Any, ...] | None = None,
) -> tuple[IkResult, np.ndarray]:
    """(IkResult of the whole arm at (q, feed), its joint points in B): errors by FK in
    B, the clearance against ``pipe`` (``bore``: its :func:`_bore`, when known)."""
    bore = _bore(pipe) if bore is None else bore
    P = np.empty((arm.n_modules + 1, 3))
    a, radii, _, _ = _arm_arrays(arm)
    code, pos_err, ori_err, clearance = _measure_at(
        q, float(feed), a, radii, np.ascontiguousarray(X_target, dtype=float),
        _ORIENT[mode], *bore, float(margin), P,
    )  # fmt: skip
    return ik_result(q, code, pos_err, ori_err, iterations, mode, method, clearance), P


def _distal_solve(
    arm: SnakeArm,
    pipe: Pipe,
    q: ArrayLike,
    feed: float,
    X_target: np.ndarray,
    mode: str,
    m: int,
    margin: float,
    cache: dict[Any, Any],
    free: bool = False,
) -> tuple[np.ndarray, IkResult, np.ndarray]:
    """Re-aim the last m modules at X_target (in B) from the frame of module n - m,
    the proximal modules keeping q; returns (q_full, IkResult of the whole arm, its
    joint points). ``free``: the distal modules solved without the pipe and only from
    q (SCFABRIK's local attempt; the whole arm's clearance is measured after all)."""
    n = arm.n_modules
    q = np.asarray(q, dtype=float)
    if m >= n:
        sub, X_BS, q_prox = arm, np.eye(4), q[:0]
        X_BS[0, 3] = feed
    else:
        sub = _sub_arm(arm, m)
        X_BS = arm.link_frames(q, feed)[n - m - 1]
        q_prox = q[: 2 * (n - m)]
    X_SB = _inv(X_BS)
    if free:
        pipe_S = None
    else:
        key = ("sub", m, X_BS.tobytes())
        pipe_S = cache.get(key)
        if pipe_S is None:
            pipe_S = _keep(cache, key, pipe.transformed(X_SB))
    res = solve(
        sub,
        X_SB @ X_target,
        mode=mode,
        q0=q[2 * (n - m) :] if m < n else q,
        pipe=pipe_S,
        clearance_margin=margin,
        tol_position=TOL_POSITION * 0.5,
        local_only=free,
    )
    q_full = np.concatenate([q_prox, res.q])
    r, P = _measure(
        arm, q_full, feed, pipe, X_target, mode, margin, res.iterations, "scfabrik",
        cache.get("bore"),
    )  # fmt: skip
    return q_full, r, P


def _check_depths(depths: ArrayLike, pipe: Pipe) -> np.ndarray:
    d = check_finite_array("depths", depths)
    if d.ndim == 0:
        d = d[None]
    if d.ndim != 1 or d.size == 0:
        raise ValueError(f"depths must be a non-empty 1-D sequence, got shape {d.shape}")
    if np.any(d < 0.0) or np.any(d > pipe.length):
        raise ValueError(f"depths must lie in [0, {pipe.length:.6g}] m (the pipe's centerline)")
    return d.copy()


def _check_modules(name: str, value: Any, n: int) -> int:
    """``value`` as an int in [1, n], else a ValueError naming ``name``."""
    ok = isinstance(value, (int, np.integer)) or (
        isinstance(value, (float, np.floating)) and math.isfinite(value) and int(value) == value
    )
    if isinstance(value, bool) or not ok or not 1 <= value <= n:
        raise ValueError(f"{name} must be an integer in [1, {n}], got {value!r}")
    return int(value)


def _check_roll(roll: ArrayLike | None, n: int, mode: str) -> np.ndarray:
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


@dataclass(frozen=True)
class DepthPlan:
    """One depth of a plan: ``feed`` (m), ``q``, ``status``, ``exact`` (the exact
    follow-the-leader shape), ``P`` the joint points in B, ``c`` the pipe clearance (m),
    ``distal`` the modules re-aimed, ``deviation`` the largest distance of a joint point
    from the swept path (m; None when not measured), ``tip`` the target point in B and
    ``X_t`` the tool target (4x4, in B)."""

    feed: float
    q: np.ndarray
    status: Status
    exact: bool
    P: np.ndarray
    c: float
    distal: int
    deviation: float | None
    tip: np.ndarray
    X_t: np.ndarray


class DepthPlanner:
    """The plan of one depth at a time as :func:`insert` makes it, for one arm, pipe,
    mode and margin, validated and packed once (the swept path built once): what
    :func:`insert` and the Drake ``InsertionController`` call per depth. A
    :class:`drake_snake.SerialChain` is planned by fitting its joints to the
    follow-the-leader points (exact where they all stay on the path), else by SCFABRIK
    on the chain in the pipe warm-started from the fit."""

    def __init__(
        self,
        arm: SnakeArm | SerialChain,
        pipe: Pipe,
        mode: str = "position",
        clearance_margin: float = 0.0,
        path: SweptPath | None = None,
    ) -> None:
        if not isinstance(arm, (SnakeArm, SerialChain)):
            raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        margin = finite_scalar("clearance_margin", clearance_margin)
        if margin < 0.0:
            raise ValueError(f"clearance_margin must be >= 0, got {clearance_margin!r}")
        if not isinstance(pipe, Pipe):
            raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
        pipe.check_arm(arm, margin)
        if path is None:
            path = SweptPath(pipe, _back_length(arm, pipe))
        elif not isinstance(path, SweptPath) or path.pipe is not pipe:
            raise ValueError("path must be the SweptPath of pipe")
        path.check_feed_axis()
        self.arm, self.pipe, self.path, self.mode, self.margin = arm, pipe, path, mode, margin
        self.feed_lo, self.feed_hi = _feed_bounds(arm, path)
        self._cache = {"bore": path._bore}
        #: a SerialChain's plans (None for a SnakeArm)
        self._chain = None
        if isinstance(arm, SerialChain):
            self._chain = _ChainPlanner(arm, path, mode, self.feed_lo, self.feed_hi, margin)
            return
        self._ctx = _Context(arm, path, self.feed_lo, self.feed_hi, margin)

    def clearance(self, q: ArrayLike, feed: float) -> float:
        """The pipe clearance (m) of the whole arm at (q, feed): bore radius - link radius
        - the largest distance of a link from the centerline (:meth:`Pipe.clearance`)."""
        if self._chain is not None:
            return self._chain.clearance(np.asarray(q, dtype=np.float64), feed)
        ctx = self._ctx
        q = np.ascontiguousarray(q, dtype=np.float64)
        return float(_clearance_at(q, float(feed), ctx.a, ctx.radii, *ctx.bore))

    def plan(self, depth: float, roll: float = 0.0, q_prev: np.ndarray | None = None) -> DepthPlan:
        """The :class:`DepthPlan` of ``depth`` (m of centerline; the caller checks its
        range), the tool rolled by ``roll`` (rad, pose mode), SCFABRIK's fallback also
        started from ``q_prev`` (the last depth's q, or None)."""
        depth = float(depth)
        if self._chain is not None:
            return self._chain.plan(depth, float(roll), q_prev, self._cache)
        if self.mode == "position":
            f, q, status, exact, P, c, dev, tip = _position_step(
                self._ctx, depth, q_prev, self._cache
            )
            X_t = np.eye(4)
            X_t[:3, 3] = tip
            return DepthPlan(f, q, status, exact, P, c, 0, dev, tip, X_t)
        X_t = self.path.frame(depth, roll)
        f, q, status, exact, P, c, m, dev = _pointing_step(
            self._ctx, depth, X_t, self.mode, q_prev, self._cache
        )
        return DepthPlan(f, q, status, exact, P, c, m, dev, X_t[:3, 3].copy(), X_t)


def insert(
    arm: SnakeArm,
    pipe: Pipe,
    depths: ArrayLike,
    *,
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

    ``arm`` may be a :class:`drake_snake.SerialChain` (its feed along B's x): the
    follow-the-leader points are then fitted by the chain's joints, exact where the
    chain's geometry lets every point lie on the path, else SCFABRIK on the chain with
    the pipe, warm-started from the fit, holds the tool (position, pointing or pose:
    the whole chain is solved, ``distal`` is 0); see :class:`DepthPlanner`.

    ``inspection`` (a 4x4 X_BT) is reached at the deepest depth by the distal
    ``inspection_modules`` (default: as for the mode, more when needed) with SCFABRIK,
    the proximal body staying on the path; see :func:`inspect`.
    Returns an :class:`InsertionResult`; bad input is a ValueError.
    """
    if not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")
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
    X_BI = _check_inspection(arm, inspection, inspection_mode, inspection_modules)
    planner = DepthPlanner(arm, pipe, mode, margin)
    feeds, Q, statuses, on_path, deviation, clearance, distal, times = _plan_depths(
        planner, d, rolls, margin
    )
    insp = None
    if X_BI is not None:
        k = int(np.argmax(d))
        insp = inspect(
            arm,
            pipe,
            Q[k],
            feeds[k],
            X_BI,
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


def _check_inspection(
    arm: SnakeArm | SerialChain,
    inspection: ArrayLike | None,
    inspection_mode: str,
    inspection_modules: int | None,
) -> np.ndarray | None:
    """:func:`insert`'s inspection pose as a 4x4 (None for none), checked before planning."""
    if inspection is None:
        return None
    if isinstance(arm, SerialChain):
        raise ValueError(
            "inspection poses are made by a SnakeArm's distal modules; on a SerialChain, "
            "solve the inspection pose with solve(chain, X, pipe=...) at the last feed"
        )
    # named as insert() calls them
    if inspection_mode not in ("pointing", "pose"):
        raise ValueError(f"inspection_mode must be 'pointing' or 'pose', got {inspection_mode!r}")
    if inspection_mode == "pose":
        X_BI = as_pose_matrix("inspection", inspection)
    else:
        if hasattr(inspection, "GetAsMatrix4"):
            inspection = inspection.GetAsMatrix4()
        X_BI = check_finite_array("inspection", inspection, (4, 4))
    if inspection_modules is not None:
        _check_modules("inspection_modules", inspection_modules, arm.n_modules)
    return X_BI


def _plan_depths(
    planner: DepthPlanner, d: np.ndarray, rolls: np.ndarray, margin: float
) -> tuple[
    np.ndarray, np.ndarray, list[Status], np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray
]:
    """Plan every depth in order, holding the last clear configuration where one is not."""
    arm = planner.arm
    n = d.size
    feeds = np.empty(n)
    Q = np.empty((n, arm.nq))
    statuses = []
    on_path = np.zeros(n, dtype=bool)
    deviation = np.empty(n)
    clearance = np.empty(n)
    distal = np.zeros(n, dtype=np.int64)
    times = np.empty(n)
    q_prev = held = None
    for i in range(n):
        t0 = time.perf_counter()
        step = planner.plan(d[i], rolls[i], q_prev)
        f, q, status, exact, P, c = step.feed, step.q, step.status, step.exact, step.P, step.c
        dev = step.deviation
        distal[i] = step.distal
        if c < margin - 1e-9 and held is not None:
            # never into the wall: stay at the last clear configuration
            f, q, P, c = held
            status, exact, dev = Status.OBSTRUCTED, False, None
        elif c >= margin - 1e-9:
            held = (f, q, P, c)
        if dev is None:
            dev = float(np.max(planner.path.deviation(P, d[i], step.tip)))
        deviation[i] = dev
        clearance[i] = c
        feeds[i], Q[i], on_path[i] = f, q, exact
        statuses.append(status)
        q_prev = q
        times[i] = time.perf_counter() - t0
    return feeds, Q, statuses, on_path, deviation, clearance, distal, times


def _back_length(arm: SnakeArm | SerialChain, pipe: Pipe) -> float:
    # enough straight path behind the mouth for the whole arm at any feed
    lo = cast("tuple[float, float]", arm.feed_range)[0] if arm.has_feed else 0.0
    return max(arm.length, float(pipe.entry_point[0]) - lo) + arm.length + 1.0


class _Context:
    """What every depth of one :func:`insert` call shares, packed for the kernels."""

    def __init__(
        self, arm: SnakeArm, path: SweptPath, lo_f: float, hi_f: float, margin: float
    ) -> None:
        self.arm, self.path, self.pipe = arm, path, path.pipe
        self.lo_f, self.hi_f, self.margin = float(lo_f), float(hi_f), float(margin)
        self.a, self.radii, self.lo, self.hi = _arm_arrays(arm)
        self.path_arrays = (
            path._kinds, path._data, path._prim_s, path.length,
            path.points, path.s, path.dirs, path.lens,
        )  # fmt: skip
        self.bore = path._bore

    def buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.arm.n_modules
        return (
            np.empty(2 * n),
            np.empty((n + 1, 3)),
            np.empty(n + 1, dtype=np.int64),
            np.empty(6),
        )


def _position_step(
    ctx: _Context, depth: float, q_prev: np.ndarray | None, cache: dict[Any, Any]
) -> tuple[float, np.ndarray, Status, bool, np.ndarray, float, float | None, np.ndarray]:
    """(feed, q, status, exact, joint points, clearance, deviation or None, tip) at one
    depth in position mode: the exact shape in one compiled call, else SCFABRIK."""
    q, P, J, out = ctx.buffers()
    code = _exact_position(
        ctx.path_arrays, float(depth), ctx.a, ctx.lo, ctx.hi, ctx.lo_f, ctx.hi_f,
        ctx.margin, ctx.radii, ctx.bore, q, P, J, out,
    )  # fmt: skip
    tip = out[3:6].copy()
    f = float(out[0])
    if code == 0:
        return f, q, Status.CONVERGED, True, P, float(out[1]), float(out[2]), tip
    # outside the range the shape is kept as the warm start at the nearest feed
    q_ftl = q if code == 1 else None
    f, q, status, P, c = _off_path(ctx, depth, tip, f, q_ftl, q_prev, cache)
    return f, q, status, False, P, c, None, tip


def _off_path(
    ctx: _Context,
    depth: float,
    tip: np.ndarray,
    f: float,
    q_ftl: np.ndarray | None,
    q_prev: np.ndarray | None,
    cache: dict[Any, Any],
) -> tuple[float, np.ndarray, Status, np.ndarray, float]:
    """SCFABRIK with the pipe at feed f, from the clipped follow-the-leader shape
    ``q_ftl`` (None: there is none) and from the previous depth's answer: (feed, q,
    status, joint points, clearance) of the converged, clear answer nearest the path."""
    arm, path, pipe, margin = ctx.arm, ctx.path, ctx.pipe, ctx.margin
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
    res = cast("tuple[Any, IkResult]", best)[1]  # starts holds one at least
    P = arm.joint_points(res.q, f)
    # the clearance measured again, independently of the solver's report, in B
    c = float(pipe.clearance_of_points(P, arm.link_radii)[1])
    err = float(np.linalg.norm(P[-1] - tip))
    status = res.status
    if status is Status.CONVERGED and (err > TOL_POSITION or c < margin - 1e-9):
        status = Status.MAX_ITERATIONS if err > TOL_POSITION else Status.OBSTRUCTED
    return f, res.q, status, P, c


def _pointing_step(
    ctx: _Context,
    depth: float,
    X_t: np.ndarray,
    mode: str,
    q_prev: np.ndarray | None,
    cache: dict[Any, Any],
) -> tuple[float, np.ndarray, Status, bool, np.ndarray, float, int, float | None]:
    """(feed, q, status, on_path, joint points, clearance, distal modules, deviation or
    None) at one depth in pointing or pose mode.

    The tool's last link along the tangent puts the last joint at tip - a t; walking
    the path back from there keeps every other joint on it (the feed follows), so only
    the last joint leaves the path, by what the bend requires. Pose mode then rolls the
    tool with the distal modules; where the shape does not fit, SCFABRIK does both.
    """
    q, P, J, out = ctx.buffers()
    code = _exact_pointing(
        ctx.path_arrays, float(depth), X_t, _ORIENT[mode], ctx.a, ctx.lo, ctx.hi,
        ctx.lo_f, ctx.hi_f, ctx.margin, ctx.radii, ctx.bore, q, P, J, out,
    )  # fmt: skip
    if code == 0:
        return float(out[0]), q, Status.CONVERGED, True, P, float(out[1]), 1, float(out[2])
    if code == 3:
        f = float(out[0])
        q_new, res, m, Pq = _aim(ctx, q, f, X_t, mode, cache)
        if res.success:
            return f, q_new, res.status, True, Pq, res.clearance, m, None
    f, q, _, _, _, _, _, _ = _position_step(ctx, depth, q_prev, cache)
    q_new, res, m, Pq = _aim(ctx, q, f, X_t, mode, cache)
    return f, q_new, res.status, False, Pq, res.clearance, m, None


def _rank(res: IkResult, margin: float) -> tuple[bool, bool, float]:
    """Sort key of candidate results: converged, then clear, then the smaller error."""
    return (not res.success, res.clearance < margin - 1e-9, res.position_error)


def _aim(
    ctx: _Context, q: np.ndarray, f: float, X_t: np.ndarray, mode: str, cache: dict[Any, Any]
) -> tuple[np.ndarray, IkResult, int, np.ndarray]:
    """Point (and roll) the tool along X_t with the fewest distal modules that can;
    returns (q, IkResult of the whole arm, modules used, joint points). Each count of
    modules is solved first locally without the pipe (its answer kept when the whole
    arm is clear by the margin; solved again in the pipe when it meets the target but
    not the clearance); the counts not yet solved in the pipe are, last, when none
    succeeds."""
    arm, pipe, margin = ctx.arm, ctx.pipe, ctx.margin
    n = arm.n_modules
    m0 = min(DISTAL_MODULES[mode], n)
    counts = sorted({m0, min(n, m0 + 2), n})
    best = None
    in_pipe = []
    tol_o = TOL_ORIENTATION if mode != "position" else math.inf
    for m, free in [(m, True) for m in counts] + [(m, False) for m in counts]:
        if not free and m in in_pipe:
            continue
        q_new, res, P = _distal_solve(arm, pipe, q, f, X_t, mode, m, margin, cache, free)
        if best is None or _rank(res, margin) < _rank(best[1], margin):
            best = (q_new, res, m, P)
        if res.success:
            return best
        if free and res.position_error <= TOL_POSITION and res.orientation_error <= tol_o:
            # the target is met off the wall's side: the same count within the pipe
            in_pipe.append(m)
            q_new, res, P = _distal_solve(arm, pipe, q, f, X_t, mode, m, margin, cache)
            if _rank(res, margin) < _rank(best[1], margin):
                best = (q_new, res, m, P)
            if res.success:
                return best
    return cast("tuple[np.ndarray, IkResult, int, np.ndarray]", best)  # counts is not empty


def inspect(
    arm: SnakeArm,
    pipe: Pipe,
    q: ArrayLike,
    feed: float,
    X_BT_target: Any,
    mode: str = "pose",
    n_distal: int | None = None,
    clearance_margin: float = 0.0,
) -> IkResult:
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
    cache: dict[Any, Any] = {}
    best = None
    for m in counts:
        _, res, _ = _distal_solve(arm, pipe, q, f, X, mode, m, margin, cache)
        if best is None or (res.success, -res.position_error) > (
            best.success,
            -best.position_error,
        ):
            best = res
        if res.success:
            break
    return cast(IkResult, best)  # counts is not empty


# ---------------------------------------------------------------------- on a SerialChain
#: weight of the tool origin (and, in pointing and pose modes, of the last joint's
#: origin) in the follow-the-leader fit of a SerialChain, against 1 for the other points
CHAIN_TIP_WEIGHT = 10.0
#: ... and in the fit's second stage, which holds the tool on its target
CHAIN_HOLD_WEIGHT = 1e8
#: pull of the fit towards the last depth's angles (1/m^2 per rad^2): it decides what
#: the points do not (an axis through the later points) without moving the fit
CHAIN_FIT_REGULARISATION = 1e-4
#: a fitted point this near (m) its place on the path counts as on it
CHAIN_ON_PATH_TOL = 1e-6
#: where SCFABRIK does not hold the tool at the fitted feed, the feed is increased by
#: these fractions of a mean segment in turn (a kinked body needs slack to bend its tool)
CHAIN_FEED_SLACK = (0.125, 0.25, 0.5)


class _ChainPlanner:
    """:class:`DepthPlanner`'s work on a :class:`drake_snake.SerialChain`.

    The follow-the-leader points (the joint origins and the tool origin, walked back
    along the swept path from the tool at the chain's segment lengths; in pointing and
    pose modes from the last joint's origin that the tool frame fixes) are fitted by
    the chain's joint angles (:func:`drake_snake.solvers.chain_fit.fit_points`, the
    feed putting the first joint on its point). Where the fit puts every point on the
    path and meets the target within the limits, the feed range and the bore (a chain
    whose joints come in coincident pairs, e.g. universal joints), it is the exact
    shape; otherwise (single-axis joints with links between them cannot keep every
    point on a bent path) SCFABRIK on the chain with the pipe, warm-started from the
    fit (its local refinement, then its straightening back towards the fit), then from
    the last depth's answer, then cold, makes the answer, the
    first converged, clear answer kept (else the best by status and error).
    """

    def __init__(
        self,
        chain: SerialChain,
        path: SweptPath,
        mode: str,
        lo_f: float,
        hi_f: float,
        margin: float,
    ) -> None:
        self.chain, self.path, self.pipe, self.mode = chain, path, path.pipe, mode
        self.lo_f, self.hi_f, self.margin = float(lo_f), float(hi_f), float(margin)
        c = np.ascontiguousarray
        self.kin = (c(chain.joint_poses), c(chain.axes), c(chain.kernel_tool_pose[None]))
        self.lo, self.hi = c(chain.q_lower), c(chain.q_upper)
        self.seg = c(chain.segment_lengths)
        self.radii = c(chain.link_radii)
        self.p0 = np.array(chain.joint_poses[0, :3, 3])
        n = chain.n_joints
        self.w = np.ones(n + 1)
        self.w[n] = CHAIN_TIP_WEIGHT
        if mode != "position":
            self.w[n - 1] = CHAIN_TIP_WEIGHT
        self.w_hold = self.w.copy()
        self.w_hold[self.w > 1.0] = CHAIN_HOLD_WEIGHT
        self.R_TK = np.array(chain.tool_alignment)
        X_JT = chain.tool_pose
        self.t_JT = np.array(X_JT[:3, 3])
        self.R_JT = np.array(X_JT[:3, :3])
        # the pointing axis in the last joint's frame: the last joint's origin is fixed
        # by a pointing target when the tool sits on that axis
        u_J = self.R_JT @ chain.pointing_axis
        along = float(self.t_JT @ u_J)
        off = float(np.linalg.norm(self.t_JT - along * u_J))
        self.point_along = along if off <= 1e-12 * max(1.0, abs(along)) else None
        self.orient = _ORIENT[mode]

    def clearance(self, q: np.ndarray, feed: float) -> float:
        P = self.chain.joint_points(q, feed)
        return float(_clearance(P, self.radii, *self.path._bore))

    def _walk(self, depth: float, X_t: np.ndarray) -> np.ndarray | None:
        """The follow-the-leader points (n + 1, 3) in B for the tool target X_t, or None
        when the path behind the mouth is too short."""
        path, n = self.path, self.chain.n_joints
        P = np.empty((n + 1, 3))
        J = np.empty(n + 1, dtype=np.int64)
        tip = np.ascontiguousarray(X_t[:3, 3])
        last = None
        if self.mode == "pose":
            last = tip - X_t[:3, :3] @ (self.R_JT.T @ self.t_JT)
        elif self.mode == "pointing" and self.point_along is not None:
            last = tip - self.point_along * X_t[:3, 0]
        if last is None:
            jj = _walk_back(path.points, path.index(depth), tip, self.seg, P, J)
        else:
            # the walk starts on the piece nearest the last joint's origin (behind the
            # tool's piece, it may be off the path by the bend)
            j = _nearest_piece(path, last, depth)
            jj = _walk_back(path.points, j, np.ascontiguousarray(last), self.seg[: n - 1],
                            P[:n], J[:n])  # fmt: skip
            P[n] = tip
        return None if jj < 0 else P

    def _target_at(self, X_t: np.ndarray, f: float) -> tuple[np.ndarray, np.ndarray]:
        """The tool target in the frame of the base at feed f, turned to the kernels'
        tool frame: (point, rotation)."""
        p = X_t[:3, 3] - np.array([f, 0.0, 0.0])
        return np.ascontiguousarray(p), np.ascontiguousarray(X_t[:3, :3] @ self.R_TK)

    def plan(self, depth: float, roll: float, q_prev: np.ndarray | None, cache: Any) -> DepthPlan:
        chain, path, pipe, margin, n = self.chain, self.path, self.pipe, self.margin, self.chain.nq
        if self.mode == "position":
            tip = path.point_at(depth)[0]
            X_t = np.eye(4)
            X_t[:3, 3] = tip
        else:
            X_t = path.frame(depth, roll)
            tip = X_t[:3, 3].copy()
        Pf = self._walk(depth, X_t)
        q_ref = np.zeros(n) if q_prev is None else chain.clip(q_prev)
        q_fit = None
        if Pf is not None:
            # the feed is fitted with the joints: a kinked body is shorter along the
            # path than its segments, and the feed makes up the difference
            feed = np.array([Pf[0, 0] - self.p0[0]])
            q_fit = q_ref.copy()
            fit_points(q_fit, self.kin, self.lo, self.hi, Pf, self.w, q_ref,
                       CHAIN_FIT_REGULARISATION, FIT_ITERATIONS, feed, self.lo_f,
                       self.hi_f)  # fmt: skip
            # then the tool's points held harder: the fit meets the tool target where
            # the chain and the feed can (what is left, SCFABRIK closes)
            fit_points(q_fit, self.kin, self.lo, self.hi, Pf, self.w_hold, q_ref,
                       CHAIN_FIT_REGULARISATION, FIT_ITERATIONS, feed, self.lo_f,
                       self.hi_f)  # fmt: skip
            f = float(feed[0])
            P = chain.joint_points(q_fit, f)
            target, R_t = self._target_at(X_t, f)
            e_p, e_o = chain_measure(q_fit, self.kin, target, R_t, self.orient)
            c = self.clearance(q_fit, f)
            if e_p <= TOL_POSITION and e_o <= TOL_ORIENTATION and c >= margin - 1e-9:
                on_path = float(np.max(np.linalg.norm(P - Pf, axis=1))) <= CHAIN_ON_PATH_TOL
                dev = float(np.max(path.deviation(P, depth, tip)))
                return DepthPlan(f, q_fit, Status.CONVERGED, on_path, P, c, 0, dev, tip, X_t)
        else:
            # the path behind the mouth is too short for the chain: the base held back
            f = self.lo_f
        starts = [q for q in (q_fit, None if q_prev is None else q_ref) if q is not None]
        # the fitted feed first, then more of it (the slack a bend of the tool needs:
        # CHAIN_FEED_SLACK of a mean segment), each from the fit and the last answer;
        # a cold start last
        step = float(np.mean(self.seg))
        feeds = [f] + [min(f + k * step, self.hi_f) for k in CHAIN_FEED_SLACK if f < self.hi_f]
        tries = [(fk, q0) for fk in dict.fromkeys(feeds) for q0 in starts] + [(f, None)]
        best = None
        for fk, q0 in tries:
            X_F = np.eye(4)
            X_F[0, 3] = -fk
            target = X_F @ X_t
            res = solve(
                chain,
                target[:3, 3] if self.mode == "position" else target,
                mode=self.mode,
                q0=q0,
                pipe=_shift(pipe, fk, cache),
                clearance_margin=margin,
                tol_position=TOL_POSITION * 0.5,
            )
            dev = float(np.max(path.deviation(chain.joint_points(res.q, fk), depth, tip)))
            score = (*_rank(res, margin)[:2], dev if res.success else res.position_error)
            if best is None or score < best[0]:
                best = (score, res, fk)
            if res.success:
                break
        _, res, f = cast("tuple[Any, IkResult, float]", best)  # feeds is not empty
        P = chain.joint_points(res.q, f)
        # measured again, independently of the solver's report, in B
        c = float(pipe.clearance_of_points(P, chain.link_radii)[1])
        err = float(np.linalg.norm(P[-1] - tip))
        status = res.status
        if status is Status.CONVERGED and (err > TOL_POSITION or c < margin - 1e-9):
            status = Status.MAX_ITERATIONS if err > TOL_POSITION else Status.OBSTRUCTED
        return DepthPlan(f, res.q, status, False, P, c, 0, None, tip, X_t)


def _nearest_piece(path: SweptPath, p: np.ndarray, s_max: float) -> int:
    """The piece of ``path``'s sampling polyline, up to arc length s_max, nearest p."""
    j_max = path.index(s_max)
    A = path.points[: j_max + 1]
    d = path.dirs[: j_max + 1]
    L = path.lens[: j_max + 1]
    t = np.clip(np.einsum("ij,ij->i", p - A, d), 0.0, L)
    r = p - (A + t[:, None] * d)
    return int(np.argmin(np.einsum("ij,ij->i", r, r)))
