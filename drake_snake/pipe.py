"""The pipe of paper §3.2 / §4.2 / §5.3: a centerline polyline with a bore radius.

numpy only (no Drake); the compiled distances are in :mod:`drake_snake.pipe_clearance`.

Geometry model (the contract the solver and the tracker rely on):

* The **centerline** is given as a polyline of k >= 2 points in the arm's base frame B.
  With ``blend_radius > 0`` every interior corner is replaced by a circular arc of that
  radius, tangent to both adjacent segments (a G1 curve of lines and arcs).
* The **distance computations** (:meth:`Pipe.segment_distance`, :meth:`Pipe.clearance`,
  :meth:`Pipe.project_point`, :meth:`Pipe.distance`) use the polyline :attr:`Pipe.vertices`.
  For a sharp pipe that is the given polyline itself; for a blended pipe each arc is
  sampled by an inscribed polyline whose largest deviation from the true arc (chord
  error) is at most ``chord_tolerance`` (default 1e-4 m), so every distance is exact for
  the polyline and within ``chord_tolerance`` of the distance to the smooth curve.
* The **arc-length API** (:meth:`Pipe.point_at`, :meth:`Pipe.closest_point`,
  :attr:`Pipe.length`) is exact on the smooth curve (lines and true arcs), so that
  targets made from it have continuous tangents.
* The **bore** is the set of points within ``radius`` of the centerline polyline that
  are past the **entry plane** (the plane through the first centerline point whose
  normal is the first segment's direction). Points with signed distance < 0 to that
  plane are before the entry, in the open, and unconstrained. The far end is closed by
  a hemispherical cap (the distance to the last vertex). A link (segment) counts only
  with its part past the entry plane.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from drake_snake.arm import check_finite_array, finite_scalar
from drake_snake.pipe_clearance import closest_points_on_polyline, segment_max_distances
from drake_snake.rotation import smallest_rotation

if TYPE_CHECKING:
    from drake_snake.arm import SnakeArm
    from drake_snake.chain import SerialChain

__all__ = [
    "DEFAULT_CHORD_TOLERANCE",
    "MAX_ARC_SAMPLES",
    "MIN_POINT_SPACING",
    "Pipe",
    "transported_frames",
]

#: Largest distance (m) between a blended arc and the polyline that samples it.
DEFAULT_CHORD_TOLERANCE = 1e-4
#: Consecutive centerline points closer than this (m) are "repeated" (a ValueError).
MIN_POINT_SPACING = 1e-9
#: the most samples a blended arc may take (a smaller chord_tolerance is a ValueError)
MAX_ARC_SAMPLES = 10_000
# turns sharper than this (rad from straight) fold the pipe back on itself
_MAX_TURN = math.pi - 1e-6
# turns flatter than this are straight: no arc is inserted
_MIN_TURN = 1e-12


def _readonly(arr: ArrayLike) -> np.ndarray:
    arr = np.ascontiguousarray(arr, dtype=float)
    arr.setflags(write=False)
    return arr


class Pipe:
    """A pipe: centerline polyline (k, 3) in the arm base frame B, bore ``radius``.

    ``blend_radius > 0`` rounds every interior corner with a tangent circular arc of
    that radius (sampled for the distance computations with chord error at most
    ``chord_tolerance`` metres). See the module docstring for the geometry model.
    Bad input is a ValueError naming the argument.
    """

    def __init__(
        self,
        centerline: ArrayLike,
        radius: float,
        blend_radius: float = 0.0,
        chord_tolerance: float | None = None,
    ) -> None:
        pts = check_finite_array("centerline", centerline)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"centerline must have shape (k, 3), got {pts.shape}")
        if pts.shape[0] < 2:
            raise ValueError(f"centerline needs at least 2 points, got {pts.shape[0]}")
        seg = np.diff(pts, axis=0)
        with np.errstate(over="ignore", invalid="ignore"):
            seg_len = np.linalg.norm(seg, axis=1)
        if not np.all(np.isfinite(seg_len)):
            raise ValueError("centerline points are too far apart (segment length overflows)")
        short = np.nonzero(seg_len < MIN_POINT_SPACING)[0]
        if short.size:
            i = int(short[0])
            raise ValueError(
                f"centerline points {i} and {i + 1} are repeated (coincident within "
                f"{MIN_POINT_SPACING} m)"
            )
        self._radius = _positive("radius", radius)
        blend = _finite_scalar("blend_radius", blend_radius)
        if blend < 0.0:
            raise ValueError(f"blend_radius must be >= 0, got {blend!r}")
        if chord_tolerance is None:
            chord_tolerance = DEFAULT_CHORD_TOLERANCE
        tol = _positive("chord_tolerance", chord_tolerance)
        self._blend_radius = blend
        self._chord_tolerance = tol
        self._input_points = _readonly(pts)

        dirs = seg / seg_len[:, None]
        turns = np.arccos(np.clip(np.sum(dirs[:-1] * dirs[1:], axis=1), -1.0, 1.0))
        folded = np.nonzero(turns > _MAX_TURN)[0]
        if folded.size:
            raise ValueError(
                f"centerline folds back on itself at point {int(folded[0]) + 1} (180 deg turn)"
            )
        self._primitives = self._build_primitives(pts, dirs, seg_len, turns, blend)
        self._prim_s = _readonly(
            np.concatenate([[0.0], np.cumsum([p["length"] for p in self._primitives])])
        )
        self._length = float(self._prim_s[-1])
        verts = self._sample_primitives()
        self._vertices = _readonly(verts)
        d = np.diff(verts, axis=0)
        lengths = np.linalg.norm(d, axis=1)
        self._piece_lengths = _readonly(lengths)
        self._directions = _readonly(d / lengths[:, None])
        self._entry_point = _readonly(pts[0])
        self._entry_normal = _readonly(dirs[0])

    # ------------------------------------------------------------------ construction
    @staticmethod
    def _build_primitives(
        pts: np.ndarray, dirs: np.ndarray, seg_len: np.ndarray, turns: np.ndarray, blend: float
    ) -> list[dict[str, Any]]:
        """The smooth centerline as lines and arcs (an arc per corner when blending)."""
        k = pts.shape[0]
        # tangent length of the arc at each interior vertex: R tan(turn / 2)
        tangent = np.zeros(k)
        if blend > 0.0:
            tangent[1:-1] = np.where(turns > _MIN_TURN, blend * np.tan(0.5 * turns), 0.0)
            # an arc shorter than a repeated point is a sharp corner
            tangent[tangent < MIN_POINT_SPACING] = 0.0
        used = tangent[:-1] + tangent[1:]  # arc tangent lengths eating into each segment
        slack = 1e-12 * np.maximum(seg_len, 1.0)
        over = np.nonzero(used > seg_len + slack)[0]
        if over.size:
            i = int(over[0])
            raise ValueError(
                f"blend_radius {blend!r} is too large for centerline segment {i} "
                f"(points {i}-{i + 1}, length {seg_len[i]:.6g} m): its corner arcs need "
                f"{used[i]:.6g} m"
            )
        prims = []
        start = pts[0].copy()
        for i in range(k - 1):
            end = pts[i + 1] - tangent[i + 1] * dirs[i]
            line_len = float(np.dot(end - start, dirs[i]))
            if line_len > MIN_POINT_SPACING:
                prims.append({"kind": "line", "start": start, "dir": dirs[i], "length": line_len})
            if i + 1 < k - 1 and tangent[i + 1] > 0.0:
                u_in, u_out = dirs[i], dirs[i + 1]
                phi = float(turns[i])
                bis = u_out - u_in
                bis /= np.linalg.norm(bis)
                center = pts[i + 1] + (blend / math.cos(0.5 * phi)) * bis
                e1 = end - center
                e1 /= np.linalg.norm(e1)
                # e2 = the start tangent, made exactly orthogonal to e1
                e2 = u_in - np.dot(u_in, e1) * e1
                e2 /= np.linalg.norm(e2)
                prims.append(
                    {
                        "kind": "arc",
                        "center": center,
                        "radius": blend,
                        "e1": e1,
                        "e2": e2,
                        "angle": phi,
                        "length": blend * phi,
                    }
                )
                start = pts[i + 1] + tangent[i + 1] * dirs[i + 1]
            else:
                start = end
        return prims

    def _sample_primitives(self) -> np.ndarray:
        """The polyline used for distances: line ends and inscribed arc samples."""
        tol = self._chord_tolerance
        first = self._primitives[0]
        out = [first["start"] if first["kind"] == "line" else self._arc_point(first, 0.0)[0]]
        for prim in self._primitives:
            if prim["kind"] == "line":
                out.append(prim["start"] + prim["length"] * prim["dir"])
            else:
                R = prim["radius"]
                # chord error of an inscribed chord spanning angle a is R (1 - cos(a / 2))
                max_step = 2.0 * math.acos(max(-1.0, 1.0 - tol / R)) if tol < 2.0 * R else math.pi
                if max_step * MAX_ARC_SAMPLES < prim["angle"]:
                    raise ValueError(
                        f"chord_tolerance {tol!r} is too small for blend_radius {R!r}: an arc "
                        f"would need more than {MAX_ARC_SAMPLES} samples"
                    )
                n = max(1, math.ceil(prim["angle"] / max_step))
                for a in np.linspace(0.0, prim["angle"], n + 1)[1:]:
                    out.append(self._arc_point(prim, a)[0])
        verts = [out[0]]
        for v in out[1:]:
            # arcs meeting tangentially leave no line between them: drop the repeat
            if np.linalg.norm(v - verts[-1]) > MIN_POINT_SPACING:
                verts.append(v)
        return np.array(verts)

    @staticmethod
    def _arc_point(prim: dict[str, Any], a: float) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(a), math.sin(a)
        R = prim["radius"]
        p = prim["center"] + R * (c * prim["e1"] + s * prim["e2"])
        t = -s * prim["e1"] + c * prim["e2"]
        return p, t

    def __setstate__(self, state: dict[str, Any]) -> None:
        # unpickled (in a worker process), the arrays are read-only again: the
        # compiled kernels see the types they were compiled for in the parent
        self.__dict__.update(state)
        for value in state.values():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            elif isinstance(value, tuple):
                for v in value:
                    if isinstance(v, np.ndarray):
                        v.setflags(write=False)

    # ------------------------------------------------------------------ properties
    @property
    def radius(self) -> float:
        """Bore radius (m)."""
        return self._radius

    @property
    def blend_radius(self) -> float:
        """Corner arc radius (m); 0 for a sharp polyline."""
        return self._blend_radius

    @property
    def chord_tolerance(self) -> float:
        """Largest deviation (m) of :attr:`vertices` from the blended arcs."""
        return self._chord_tolerance

    @property
    def centerline(self) -> np.ndarray:
        """The centerline points as given, (k, 3), read-only."""
        return self._input_points

    @property
    def vertices(self) -> np.ndarray:
        """The polyline every distance is measured to, (m, 3), read-only (after blending)."""
        return self._vertices

    @property
    def directions(self) -> np.ndarray:
        """Unit direction of each polyline piece ``vertices[j] -> vertices[j+1]``, (m-1, 3)."""
        return self._directions

    @property
    def piece_lengths(self) -> np.ndarray:
        """Length of each polyline piece, (m-1,)."""
        return self._piece_lengths

    @property
    def entry_point(self) -> np.ndarray:
        """The pipe's mouth: the first centerline point, (3,), read-only."""
        return self._entry_point

    @property
    def entry_normal(self) -> np.ndarray:
        """Unit normal of the entry plane (the first segment's direction), (3,), read-only."""
        return self._entry_normal

    @property
    def length(self) -> float:
        """Arc length of the (smooth) centerline (m)."""
        return self._length

    @property
    def breakpoints(self) -> np.ndarray:
        """Arc lengths where the smooth centerline's lines and arcs begin and end
        (0 and :attr:`length` included), read-only."""
        return self._prim_s

    def __repr__(self) -> str:
        return (
            f"Pipe(radius={self._radius:.4g} m, length={self._length:.4g} m, "
            f"{self._input_points.shape[0]} points, blend_radius={self._blend_radius:.4g} m)"
        )

    def transformed(self, X_AB: Any) -> Pipe:
        """The same pipe expressed in frame A, given the 4x4 pose X_AB of its frame B
        (a rigid transform: the lines, arcs and sampled polyline are moved, not rebuilt)."""
        X = check_finite_array("X_AB", X_AB, (4, 4))
        R, p = X[:3, :3], X[:3, 3]
        if np.max(np.abs(R.T @ R - np.eye(3))) > 1e-9 or np.linalg.det(R) < 0.0:
            # not a rotation: the pipe is built again from its moved centerline
            pts = self._input_points @ R.T + p
            return Pipe(pts, self._radius, self._blend_radius, self._chord_tolerance)
        out = object.__new__(Pipe)
        out.__dict__.update(self.__dict__)
        out.__dict__.pop("_table", None)
        out._input_points = _readonly(self._input_points @ R.T + p)
        out._vertices = _readonly(self._vertices @ R.T + p)
        out._directions = _readonly(self._directions @ R.T)
        out._entry_point = _readonly(self._entry_point @ R.T + p)
        out._entry_normal = _readonly(self._entry_normal @ R.T)
        moved = []
        for prim in self._primitives:
            q = dict(prim)
            for key in ("start", "center"):
                if key in q:
                    q[key] = R @ q[key] + p
            for key in ("dir", "e1", "e2"):
                if key in q:
                    q[key] = R @ q[key]
            moved.append(q)
        out._primitives = moved
        return out

    def primitive_table(self) -> tuple[np.ndarray, np.ndarray]:
        """The smooth centerline for compiled code: (kinds (m,) int64, 0 a line and 1 an
        arc; data (m, 11): a line's start, direction, length; an arc's center, e1, e2
        (its start radius and tangent directions), radius, angle), cached, read-only."""
        table = self.__dict__.get("_table")
        if table is None:
            m = len(self._primitives)
            kinds = np.zeros(m, dtype=np.int64)
            data = np.zeros((m, 11))
            for i, prim in enumerate(self._primitives):
                if prim["kind"] == "line":
                    data[i, 0:3], data[i, 3:6], data[i, 6] = (
                        prim["start"],
                        prim["dir"],
                        prim["length"],
                    )
                else:
                    kinds[i] = 1
                    data[i, 0:3], data[i, 3:6], data[i, 6:9] = (
                        prim["center"],
                        prim["e1"],
                        prim["e2"],
                    )
                    data[i, 9], data[i, 10] = prim["radius"], prim["angle"]
            kinds.setflags(write=False)
            data.setflags(write=False)
            table = self._table = (kinds, data)
        return table

    # ------------------------------------------------------------------ checks
    def check_arm(self, arm: SnakeArm | SerialChain, margin: float = 0.0) -> None:
        """ValueError unless the bore fits the arm: radius > max link radius + margin."""
        margin = _finite_scalar("margin", margin)
        if margin < 0.0:
            raise ValueError(f"margin must be >= 0, got {margin!r}")
        r_max = float(np.max(arm.link_radii))
        if self._radius <= r_max + margin:
            raise ValueError(
                f"pipe radius {self._radius:.6g} m is too narrow for the arm: it must exceed "
                f"the largest link radius {r_max:.6g} m + margin {margin:.6g} m"
            )

    # ------------------------------------------------------------------ point queries
    def entry_distance(self, P: Any) -> Any:
        """Signed distance of points (N, 3) (or one (3,)) to the entry plane; < 0 is before it."""
        P = np.asarray(P, dtype=float)
        return (P - self._entry_point) @ self._entry_normal

    def _closest_on_polyline(self, P: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """For points (N, 3): (distance (N,), closest point (N, 3))."""
        P = np.array(P, dtype=float, order="C")
        D, C = np.empty(P.shape[0]), np.empty((P.shape[0], 3))
        closest_points_on_polyline(P, self._vertices, self._directions, self._piece_lengths, D, C)
        return D, C

    def distance(self, P: Any) -> Any:
        """Distance of points (N, 3) (or one (3,)) to the centerline polyline :attr:`vertices`."""
        P = check_finite_array("P", P)
        one = P.ndim == 1
        P2 = _points("P", P)
        d = self._closest_on_polyline(P2)[0]
        return float(d[0]) if one else d

    def project_point(self, p: Any, free_radius: float) -> np.ndarray:
        """p moved to the nearest point of the free bore (points within ``free_radius`` of
        the centerline) when it is past the entry plane and farther out; else p unchanged."""
        p = check_finite_array("p", p, (3,))
        return self.project_points(p[None, :], free_radius)[0]

    def project_points(self, P: Any, free_radii: Any) -> np.ndarray:
        """Vectorised :meth:`project_point` for points (N, 3); ``free_radii`` scalar or (N,).

        A point past the entry plane at distance d > r from the centerline moves along
        the direction from its closest centerline point c to ``c + r (p - c) / d``,
        the nearest point of the free bore; every other point is returned unchanged.
        """
        P = _points("P", P)
        r = check_finite_array("free_radii", free_radii)
        if r.ndim == 0:
            r = np.full(P.shape[0], float(r))
        if r.shape != (P.shape[0],):
            raise ValueError(f"free_radii must be a scalar or have shape ({P.shape[0]},)")
        if np.any(r < 0.0):
            raise ValueError("free_radii must be >= 0")
        d, c = self._closest_on_polyline(P)
        move = (self.entry_distance(P) >= 0.0) & (d > r)
        out = P.copy()
        if np.any(move):
            scale = r[move] / d[move]
            out[move] = c[move] + scale[:, None] * (P[move] - c[move])
        return out

    # ------------------------------------------------------------------ arc length
    def point_at(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """(point (3,), unit tangent (3,)) of the smooth centerline at arc length s.

        s is clipped to [0, length]; NaN/inf is a ValueError.
        """
        s = _finite_scalar("s", s)
        s = min(max(s, 0.0), self._length)
        i = int(np.searchsorted(self._prim_s, s, side="right") - 1)
        i = min(max(i, 0), len(self._primitives) - 1)
        prim = self._primitives[i]
        ds = s - self._prim_s[i]
        if prim["kind"] == "line":
            return prim["start"] + ds * prim["dir"], prim["dir"].copy()
        return self._arc_point(prim, ds / prim["radius"])

    def closest_point(self, p: Any) -> tuple[np.ndarray, float, np.ndarray]:
        """(c, s, tangent): the closest point c of the smooth centerline to p, its arc
        length s and the unit tangent there (for a sharp corner, the tangent of the
        piece that attains the minimum)."""
        p = check_finite_array("p", p, (3,))
        best: tuple[float, Any, float, Any] = (np.inf, None, 0.0, None)
        for i, prim in enumerate(self._primitives):
            if prim["kind"] == "line":
                t = min(max(float(np.dot(p - prim["start"], prim["dir"])), 0.0), prim["length"])
                c, tan = prim["start"] + t * prim["dir"], prim["dir"]
                s = self._prim_s[i] + t
            else:
                w = p - prim["center"]
                x, y = float(np.dot(w, prim["e1"])), float(np.dot(w, prim["e2"]))
                # angle of p's projection on the arc plane (a point on the axis: any angle)
                a = math.atan2(y, x) if (x * x + y * y) > 0.0 else 0.0
                if a < 0.0 or a > prim["angle"]:
                    # outside the arc's span: the nearer end, measured in angle around
                    d_start = abs(math.remainder(a, 2.0 * math.pi))
                    d_end = abs(math.remainder(a - prim["angle"], 2.0 * math.pi))
                    a = 0.0 if d_start <= d_end else prim["angle"]
                c, tan = self._arc_point(prim, a)
                s = self._prim_s[i] + prim["radius"] * a
            d = float(np.linalg.norm(p - c))
            if d < best[0]:
                best = (d, c, s, tan)
        return np.array(best[1], dtype=float), float(best[2]), np.array(best[3], dtype=float)

    # ------------------------------------------------------------------ links
    def segment_distance(self, a: Any, b: Any) -> float:
        """The largest distance from a point of segment ab past the entry plane to the
        centerline polyline :attr:`vertices` (exact, not sampled).

        Only the part of ab past the entry plane counts (the segment is clipped at the
        plane); a segment entirely before the plane returns -inf (the max over an empty
        set), so that ``radius - r - segment_distance`` is +inf there.
        """
        a = check_finite_array("a", a, (3,))
        b = check_finite_array("b", b, (3,))
        return float(self._segment_distances(a[None, :], b[None, :])[0])

    def clearance(self, arm: SnakeArm, q: Any) -> tuple[np.ndarray, float]:
        """(per_link (n,), minimum): bore radius - link radius - :meth:`segment_distance`
        of each link at configuration q; +inf for links entirely before the entry
        plane; negative where a link cuts the wall."""
        return self.clearance_of_points(arm.joint_points(q), arm.link_radii)

    def clearance_of_points(self, P: Any, radii: Any) -> tuple[np.ndarray, float]:
        """:meth:`clearance` from joint points P (n+1, 3) in B and link radii (scalar or (n,))."""
        P = _points("P", P)
        if P.shape[0] < 2:
            raise ValueError(f"P needs at least 2 points, got {P.shape[0]}")
        n = P.shape[0] - 1
        r = check_finite_array("radii", radii)
        if r.ndim == 0:
            r = np.full(n, float(r))
        if r.shape != (n,):
            raise ValueError(f"radii must be a scalar or have shape ({n},), got {r.shape}")
        per_link = self._radius - r - self._segment_distances(P[:-1], P[1:])
        return per_link, float(np.min(per_link))

    # ------------------------------------------------------------------ the exact max-min
    def _segment_distances(self, A: ArrayLike, B: ArrayLike) -> np.ndarray:
        """Exact max over each segment (A[i], B[i]), clipped at the entry plane, of the
        distance to the polyline; -inf for segments entirely before the plane."""
        return segment_max_distances(
            np.ascontiguousarray(A, dtype=float),
            np.ascontiguousarray(B, dtype=float),
            self._entry_point,
            self._entry_normal,
            self._vertices,
            self._directions,
            self._piece_lengths,
        )


def transported_frames(pipe: Pipe, s: Any, y_hint: Any, stations: Any = None) -> np.ndarray:
    """Rotations R (N, 3, 3) along ``pipe`` at arc lengths s: x = the unit tangent,
    carried without twist (parallel transport) from the mouth, where y is ``y_hint``
    made normal to the entry direction (another axis if it is parallel to it).

    Between consecutive stations (the requested s and ``stations``, by default every
    line/arc boundary of the centerline) the frame turns by the smallest rotation
    taking one tangent to the next; on a line or within one planar arc that is exact
    parallel transport. The package's one transport of frames along a pipe.
    """
    s = check_finite_array("s", s)
    y_hint = check_finite_array("y_hint", y_hint, (3,))
    extra = pipe.breakpoints if stations is None else check_finite_array("stations", stations)
    x0 = pipe.point_at(0.0)[1]
    y0 = y_hint - np.dot(y_hint, x0) * x0
    if np.linalg.norm(y0) < 1e-6:
        for trial in np.eye(3):
            y0 = trial - np.dot(trial, x0) * x0
            if np.linalg.norm(y0) > 0.5:
                break
    y0 /= np.linalg.norm(y0)
    frame = np.column_stack([x0, y0, np.cross(x0, y0)])
    at_s = np.clip(s, 0.0, pipe.length)
    at = {}
    tangent = x0
    for si in np.unique(np.concatenate([extra, at_s])):
        t = pipe.point_at(si)[1]
        frame = smallest_rotation(tangent, t) @ frame
        tangent = t
        at[si] = frame
    return np.array([at[si] for si in at_s])


def _points(name: str, P: ArrayLike) -> np.ndarray:
    P = check_finite_array(name, P)
    if P.ndim == 1:
        P = P[None, :]
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {P.shape}")
    return P


_finite_scalar = finite_scalar


def _positive(name: str, value: Any) -> float:
    v = _finite_scalar(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return v
