"""The pipe of paper §3.2 / §4.2 / §5.3: a centerline polyline with a bore radius.

numpy only (no Drake); the exact link clearance is a numba kernel, like the solver's.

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

import numba
import numpy as np

from drake_snake.arm import check_finite_array, finite_scalar

__all__ = ["DEFAULT_CHORD_TOLERANCE", "MIN_POINT_SPACING", "Pipe"]

#: Largest distance (m) between a blended arc and the polyline that samples it.
DEFAULT_CHORD_TOLERANCE = 1e-4
#: Consecutive centerline points closer than this (m) are "repeated" (a ValueError).
MIN_POINT_SPACING = 1e-9
# turns sharper than this (rad from straight) fold the pipe back on itself
_MAX_TURN = math.pi - 1e-6
# turns flatter than this are straight: no arc is inserted
_MIN_TURN = 1e-12


def _readonly(arr):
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

    def __init__(self, centerline, radius, blend_radius=0.0, chord_tolerance=None):
        pts = check_finite_array("centerline", centerline)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"centerline must have shape (k, 3), got {pts.shape}")
        if pts.shape[0] < 2:
            raise ValueError(f"centerline needs at least 2 points, got {pts.shape[0]}")
        seg = np.diff(pts, axis=0)
        seg_len = np.linalg.norm(seg, axis=1)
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
    def _build_primitives(pts, dirs, seg_len, turns, blend):
        """The smooth centerline as lines and arcs (an arc per corner when blending)."""
        k = pts.shape[0]
        # tangent length of the arc at each interior vertex: R tan(turn / 2)
        tangent = np.zeros(k)
        if blend > 0.0:
            tangent[1:-1] = np.where(turns > _MIN_TURN, blend * np.tan(0.5 * turns), 0.0)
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

    def _sample_primitives(self):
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
    def _arc_point(prim, a):
        c, s = math.cos(a), math.sin(a)
        R = prim["radius"]
        p = prim["center"] + R * (c * prim["e1"] + s * prim["e2"])
        t = -s * prim["e1"] + c * prim["e2"]
        return p, t

    # ------------------------------------------------------------------ properties
    @property
    def radius(self):
        """Bore radius (m)."""
        return self._radius

    @property
    def blend_radius(self):
        """Corner arc radius (m); 0 for a sharp polyline."""
        return self._blend_radius

    @property
    def chord_tolerance(self):
        """Largest deviation (m) of :attr:`vertices` from the blended arcs."""
        return self._chord_tolerance

    @property
    def centerline(self):
        """The centerline points as given, (k, 3), read-only."""
        return self._input_points

    @property
    def vertices(self):
        """The polyline every distance is measured to, (m, 3), read-only (after blending)."""
        return self._vertices

    @property
    def directions(self):
        """Unit direction of each polyline piece ``vertices[j] -> vertices[j+1]``, (m-1, 3)."""
        return self._directions

    @property
    def piece_lengths(self):
        """Length of each polyline piece, (m-1,)."""
        return self._piece_lengths

    @property
    def entry_point(self):
        """The pipe's mouth: the first centerline point, (3,), read-only."""
        return self._entry_point

    @property
    def entry_normal(self):
        """Unit normal of the entry plane (the first segment's direction), (3,), read-only."""
        return self._entry_normal

    @property
    def length(self):
        """Arc length of the (smooth) centerline (m)."""
        return self._length

    @property
    def breakpoints(self):
        """Arc lengths where the smooth centerline's lines and arcs begin and end
        (0 and :attr:`length` included), read-only."""
        return self._prim_s

    def __repr__(self):
        return (
            f"Pipe(radius={self._radius:.4g} m, length={self._length:.4g} m, "
            f"{self._input_points.shape[0]} points, blend_radius={self._blend_radius:.4g} m)"
        )

    def transformed(self, X_AB):
        """The same pipe expressed in frame A, given the 4x4 pose X_AB of its frame B."""
        X = check_finite_array("X_AB", X_AB, (4, 4))
        pts = self._input_points @ X[:3, :3].T + X[:3, 3]
        return Pipe(pts, self._radius, self._blend_radius, self._chord_tolerance)

    # ------------------------------------------------------------------ checks
    def check_arm(self, arm, margin=0.0):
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
    def entry_distance(self, P):
        """Signed distance of points (N, 3) (or one (3,)) to the entry plane; < 0 is before it."""
        P = np.asarray(P, dtype=float)
        return (P - self._entry_point) @ self._entry_normal

    def _closest_on_polyline(self, P):
        """For points (N, 3): (distance (N,), closest point (N, 3), piece index (N,))."""
        a = self._vertices[:-1]
        u = self._directions
        w = P[:, None, :] - a[None, :, :]  # (N, m-1, 3)
        s = np.clip(np.einsum("nmk,mk->nm", w, u), 0.0, self._piece_lengths)
        c = a[None, :, :] + s[:, :, None] * u[None, :, :]
        d2 = np.sum((P[:, None, :] - c) ** 2, axis=2)
        j = np.argmin(d2, axis=1)
        idx = np.arange(P.shape[0])
        return np.sqrt(d2[idx, j]), c[idx, j], j

    def distance(self, P):
        """Distance of points (N, 3) (or one (3,)) to the centerline polyline :attr:`vertices`."""
        P = check_finite_array("P", P)
        one = P.ndim == 1
        P2 = _points("P", P)
        d = self._closest_on_polyline(P2)[0]
        return float(d[0]) if one else d

    def project_point(self, p, free_radius):
        """p moved to the nearest point of the free bore (points within ``free_radius`` of
        the centerline) when it is past the entry plane and farther out; else p unchanged."""
        p = check_finite_array("p", p, (3,))
        return self.project_points(p[None, :], free_radius)[0]

    def project_points(self, P, free_radii):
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
        d, c, _ = self._closest_on_polyline(P)
        move = (self.entry_distance(P) >= 0.0) & (d > r)
        out = P.copy()
        if np.any(move):
            scale = r[move] / d[move]
            out[move] = c[move] + scale[:, None] * (P[move] - c[move])
        return out

    # ------------------------------------------------------------------ arc length
    def point_at(self, s):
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

    def closest_point(self, p):
        """(c, s, tangent): the closest point c of the smooth centerline to p, its arc
        length s and the unit tangent there (for a sharp corner, the tangent of the
        piece that attains the minimum)."""
        p = check_finite_array("p", p, (3,))
        best = (np.inf, None, 0.0, None)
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
        return best[1].copy(), float(best[2]), np.array(best[3], dtype=float)

    # ------------------------------------------------------------------ links
    def segment_distance(self, a, b):
        """The largest distance from a point of segment ab past the entry plane to the
        centerline polyline :attr:`vertices` (exact, not sampled).

        Only the part of ab past the entry plane counts (the segment is clipped at the
        plane); a segment entirely before the plane returns -inf (the max over an empty
        set), so that ``radius - r - segment_distance`` is +inf there.
        """
        a = check_finite_array("a", a, (3,))
        b = check_finite_array("b", b, (3,))
        return float(self._segment_distances(a[None, :], b[None, :])[0])

    def clearance(self, arm, q):
        """(per_link (n,), minimum): bore radius - link radius - :meth:`segment_distance`
        of each link at configuration q; +inf for links entirely before the entry
        plane; negative where a link cuts the wall."""
        return self.clearance_of_points(arm.joint_points(q), arm.link_radii)

    def clearance_of_points(self, P, radii):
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
    def _segment_distances(self, A, B):
        """Exact max over each segment (A[i], B[i]), clipped at the entry plane, of the
        distance to the polyline; -inf for segments entirely before the plane."""
        return _segment_max_distances(
            np.ascontiguousarray(A, dtype=float),
            np.ascontiguousarray(B, dtype=float),
            self._entry_point,
            self._entry_normal,
            self._vertices,
            self._directions,
            self._piece_lengths,
        )


def _points(name, P):
    P = check_finite_array(name, P)
    if P.ndim == 1:
        P = P[None, :]
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {P.shape}")
    return P


_finite_scalar = finite_scalar


def _positive(name, value):
    v = _finite_scalar(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return v


# ---------------------------------------------------------------------- the exact max-min kernel
# Compiled with numba (as the solver kernels are): the exact clearance is evaluated by
# every solve, so it must cost microseconds, not a Python loop over polyline pieces.
_jit = numba.njit(cache=True, nogil=True)

#: interval halvings before a node is solved by all pairs regardless
_MAX_DEPTH = 40
#: a node with at most this many candidate pieces is solved by all pairs
_LEAF_PIECES = 3
#: after this many nodes every further node is solved by all pairs (bounds the work)
_NODE_BUDGET = 4096


@_jit
def _piece_d2(px, py, pz, verts, dirs, lens, j):
    """Squared distance of the point (px, py, pz) to polyline piece j."""
    wx = px - verts[j, 0]
    wy = py - verts[j, 1]
    wz = pz - verts[j, 2]
    s = wx * dirs[j, 0] + wy * dirs[j, 1] + wz * dirs[j, 2]
    if s < 0.0:
        s = 0.0
    elif s > lens[j]:
        s = lens[j]
    rx = wx - s * dirs[j, 0]
    ry = wy - s * dirs[j, 1]
    rz = wz - s * dirs[j, 2]
    return rx * rx + ry * ry + rz * rz


@_jit
def _envelope2(a, e, t, verts, dirs, lens, S, ns):
    """min over the pieces S[:ns] of the squared distance at the point a + t e."""
    px = a[0] + t * e[0]
    py = a[1] + t * e[1]
    pz = a[2] + t * e[2]
    best = np.inf
    for k in range(ns):
        d = _piece_d2(px, py, pz, verts, dirs, lens, S[k])
        if d < best:
            best = d
    return best


@_jit
def _piece_quadratics(a, e, verts, dirs, lens, Q, Iv, S, ns):
    """d_j^2(a + t e) = Q[j, r, 0] t^2 + Q[j, r, 1] t + Q[j, r, 2] for t in Iv[j, r].

    Region r of piece j: 0 = the projection falls before the piece's start (distance
    to the start vertex), 1 = beside the piece (distance to its line, from the
    perpendicular components, which avoids cancellation), 2 = past its end.
    The projection parameter s(t) = s0 + t s1 is linear in t, so each region is an
    interval of t; an empty one is [inf, -inf]. Only the pieces S[:ns] are filled in.
    """
    ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    for k in range(ns):
        j = S[k]
        ux, uy, uz = dirs[j, 0], dirs[j, 1], dirs[j, 2]
        w0x, w0y, w0z = a[0] - verts[j, 0], a[1] - verts[j, 1], a[2] - verts[j, 2]
        w1x, w1y, w1z = a[0] - verts[j + 1, 0], a[1] - verts[j + 1, 1], a[2] - verts[j + 1, 2]
        s0 = w0x * ux + w0y * uy + w0z * uz
        s1 = e[0] * ux + e[1] * uy + e[2] * uz
        Q[j, 0, 0] = ee
        Q[j, 0, 1] = 2.0 * (w0x * e[0] + w0y * e[1] + w0z * e[2])
        Q[j, 0, 2] = w0x * w0x + w0y * w0y + w0z * w0z
        Q[j, 2, 0] = ee
        Q[j, 2, 1] = 2.0 * (w1x * e[0] + w1y * e[1] + w1z * e[2])
        Q[j, 2, 2] = w1x * w1x + w1y * w1y + w1z * w1z
        px, py, pz = w0x - s0 * ux, w0y - s0 * uy, w0z - s0 * uz
        qx, qy, qz = e[0] - s1 * ux, e[1] - s1 * uy, e[2] - s1 * uz
        Q[j, 1, 0] = qx * qx + qy * qy + qz * qz
        Q[j, 1, 1] = 2.0 * (px * qx + py * qy + pz * qz)
        Q[j, 1, 2] = px * px + py * py + pz * pz
        for r in range(3):
            Iv[j, r, 0] = np.inf
            Iv[j, r, 1] = -np.inf
        if s1 > 0.0:
            tb0 = -s0 / s1
            tb1 = (lens[j] - s0) / s1
            Iv[j, 0, 0], Iv[j, 0, 1] = -np.inf, tb0
            Iv[j, 1, 0], Iv[j, 1, 1] = tb0, tb1
            Iv[j, 2, 0], Iv[j, 2, 1] = tb1, np.inf
        elif s1 < 0.0:
            tb0 = -s0 / s1
            tb1 = (lens[j] - s0) / s1
            Iv[j, 2, 0], Iv[j, 2, 1] = -np.inf, tb1
            Iv[j, 1, 0], Iv[j, 1, 1] = tb1, tb0
            Iv[j, 0, 0], Iv[j, 0, 1] = tb0, np.inf
        else:
            r = 0 if s0 < 0.0 else (2 if s0 > lens[j] else 1)
            Iv[j, r, 0], Iv[j, r, 1] = -np.inf, np.inf


@_jit
def _region_min(Q, Iv, j, r, t1, t2):
    """Smallest value of region r of piece j's quadratic on [t1, t2] (inf if disjoint)."""
    lo = max(Iv[j, r, 0], t1)
    hi = min(Iv[j, r, 1], t2)
    if lo > hi:
        return np.inf
    qa, qb, qc = Q[j, r, 0], Q[j, r, 1], Q[j, r, 2]
    v = min((qa * lo + qb) * lo + qc, (qa * hi + qb) * hi + qc)
    if qa > 0.0:
        tv = -qb / (2.0 * qa)
        if lo < tv < hi:
            v = min(v, (qa * tv + qb) * tv + qc)
    return v


@_jit
def _quadratic_roots(qa, qb, qc):
    """Real roots of qa t^2 + qb t + qc (NaN where missing), cancellation-free.

    A slightly negative discriminant (round-off at a tangency) counts as zero; an
    identically zero polynomial has no isolated roots (NaN, NaN).
    """
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        if disc > -1e-12 * (qb * qb + 4.0 * abs(qa * qc)):
            disc = 0.0
        else:
            return np.nan, np.nan
    sq = math.sqrt(disc)
    q = -0.5 * (qb + sq) if qb >= 0.0 else -0.5 * (qb - sq)
    r1 = q / qa if qa != 0.0 else np.nan
    r2 = qc / q if q != 0.0 else np.nan
    return r1, r2


@_jit
def _leaf2(a, e, t1, t2, best, ub2, verts, dirs, lens, Q, Iv, S, ns):
    """Exact max of the envelope of pieces S[:ns] on the open interval (t1, t2).

    Candidates: every region breakpoint (where two coinciding pieces may part) and
    every crossing of two regions of different pieces. A crossing whose value cannot
    beat ``best`` (or exceeds the bound ub2, so it is not on the envelope) is skipped
    before the envelope is evaluated.
    """
    for k in range(ns):
        j = S[k]
        for r in range(3):
            for side in range(2):
                t = Iv[j, r, side]
                if t1 < t < t2:
                    v = _envelope2(a, e, t, verts, dirs, lens, S, ns)
                    if v > best:
                        best = v
    tol = 1e-9 * ub2 + 1e-30
    for k1 in range(ns):
        i = S[k1]
        for ri in range(3):
            lo_i = max(Iv[i, ri, 0], t1)
            hi_i = min(Iv[i, ri, 1], t2)
            if lo_i > hi_i:
                continue
            for k2 in range(k1 + 1, ns):
                j = S[k2]
                for rj in range(3):
                    lo = max(lo_i, Iv[j, rj, 0])
                    hi = min(hi_i, Iv[j, rj, 1])
                    if lo > hi:
                        continue
                    da = Q[i, ri, 0] - Q[j, rj, 0]
                    db = Q[i, ri, 1] - Q[j, rj, 1]
                    dc = Q[i, ri, 2] - Q[j, rj, 2]
                    r1, r2 = _quadratic_roots(da, db, dc)
                    eps = 1e-9 * (1.0 + hi - lo)
                    for root in (r1, r2):
                        if not (lo - eps <= root <= hi + eps):  # also rejects NaN
                            continue
                        t = min(max(root, lo), hi)
                        vi = (Q[i, ri, 0] * t + Q[i, ri, 1]) * t + Q[i, ri, 2]
                        if vi <= best - tol or vi > ub2 + tol:
                            continue
                        v = _envelope2(a, e, t, verts, dirs, lens, S, ns)
                        if v > best:
                            best = v
    return best


@_jit
def _max_min_dist2(a, e, tlo, thi, verts, dirs, lens, Q, Iv, sets, counts, st1, st2, std):
    """max over t in [tlo, thi] of f(t)^2, f(t) = min_j dist(a + t e, piece j); exact.

    Each d_j^2 is convex and piecewise quadratic in t (see _piece_quadratics), f is
    their lower envelope, convex wherever one piece is the minimum; so the maximum is
    at an end of [tlo, thi], at a crossing d_i = d_j of two different pieces, or at a
    breakpoint where two coinciding pieces part. Branch and bound over t-intervals
    keeps the candidate pieces few: on [t1, t2], ub = min_j max(d_j(t1), d_j(t2))
    bounds max f (each d_j is convex), and a piece whose smallest value there
    exceeds ub is never the minimum, so it drops out of the interval's halves too.
    An interval with one piece left is decided by its ends; one with few pieces (or
    at the depth / node budget) by all its pieces' crossings (_leaf2). The root's
    candidate pieces are sets[0, :counts[0]] (see _candidate_pieces).
    """
    best = -1.0
    st1[0], st2[0], std[0] = tlo, thi, 1
    top = 1
    nodes = 0
    while top > 0:
        top -= 1
        t1, t2, d = st1[top], st2[top], std[top]
        nodes += 1
        n_par = counts[d - 1]
        p1x, p1y, p1z = a[0] + t1 * e[0], a[1] + t1 * e[1], a[2] + t1 * e[2]
        p2x, p2y, p2z = a[0] + t2 * e[0], a[1] + t2 * e[1], a[2] + t2 * e[2]
        tm = 0.5 * (t1 + t2)
        pmx, pmy, pmz = a[0] + tm * e[0], a[1] + tm * e[1], a[2] + tm * e[2]
        f1 = np.inf
        f2 = np.inf
        fm = np.inf
        ub2 = np.inf
        for k in range(n_par):
            j = sets[d - 1, k]
            d1 = _piece_d2(p1x, p1y, p1z, verts, dirs, lens, j)
            d2 = _piece_d2(p2x, p2y, p2z, verts, dirs, lens, j)
            f1 = min(f1, d1)
            f2 = min(f2, d2)
            fm = min(fm, _piece_d2(pmx, pmy, pmz, verts, dirs, lens, j))
            ub2 = min(ub2, max(d1, d2))
        # the midpoint value raises the bar early, so that more intervals are cut
        best = max(best, f1, f2, fm)
        if ub2 <= best:
            continue  # nothing on this interval can beat the best end value
        ns = 0
        for k in range(n_par):
            j = sets[d - 1, k]
            mn = np.inf
            mag = 0.0
            for r in range(3):
                mn = min(mn, _region_min(Q, Iv, j, r, t1, t2))
                mag = max(mag, abs(Q[j, r, 0]) + abs(Q[j, r, 1]) + abs(Q[j, r, 2]))
            # round-off slack: keeping a piece too many costs time, dropping one is wrong
            if mn <= ub2 + 1e-9 * ub2 + 1e-13 * mag:
                sets[d, ns] = j
                ns += 1
        counts[d] = ns
        if ns <= 1:
            continue
        if ns <= _LEAF_PIECES or d >= _MAX_DEPTH or nodes >= _NODE_BUDGET or t2 - t1 < 1e-12:
            best = _leaf2(a, e, t1, t2, best, ub2, verts, dirs, lens, Q, Iv, sets[d], ns)
            continue
        st1[top], st2[top], std[top] = tm, t2, d + 1
        st1[top + 1], st2[top + 1], std[top + 1] = t1, tm, d + 1
        top += 2
    return best


@_jit
def _candidate_pieces(a, e, tlo, thi, verts, dirs, lens, S):
    """The pieces that can be the nearest to some point of the clipped segment, into S.

    With ub = min_j max(d_j(tlo), d_j(thi)) (an upper bound of max f, each d_j being
    convex), a piece whose distance to the whole segment is surely above ub is never
    the nearest; the test uses the cheap lower bound |midpoint - midpoint| - both
    half lengths. Returns the number kept.
    """
    m = lens.shape[0]
    p1x, p1y, p1z = a[0] + tlo * e[0], a[1] + tlo * e[1], a[2] + tlo * e[2]
    p2x, p2y, p2z = a[0] + thi * e[0], a[1] + thi * e[1], a[2] + thi * e[2]
    ub2 = np.inf
    for j in range(m):
        d1 = _piece_d2(p1x, p1y, p1z, verts, dirs, lens, j)
        d2 = _piece_d2(p2x, p2y, p2z, verts, dirs, lens, j)
        ub2 = min(ub2, max(d1, d2))
    # round-off slack: keeping a piece too many costs time, dropping one is wrong
    ub = math.sqrt(ub2) * (1.0 + 1e-9) + 1e-12
    cx, cy, cz = a[0] + 0.5 * e[0], a[1] + 0.5 * e[1], a[2] + 0.5 * e[2]
    half = 0.5 * math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    ns = 0
    for j in range(m):
        h = 0.5 * lens[j]
        dx = verts[j, 0] + h * dirs[j, 0] - cx
        dy = verts[j, 1] + h * dirs[j, 1] - cy
        dz = verts[j, 2] + h * dirs[j, 2] - cz
        if math.sqrt(dx * dx + dy * dy + dz * dz) - half - h <= ub:
            S[ns] = j
            ns += 1
    return ns


@_jit
def _segment_max_distances(A, B, entry, normal, verts, dirs, lens):
    """For each segment A[i] -> B[i]: the exact largest distance from its part past the
    entry plane to the polyline (verts, dirs, lens); -inf if no part is past it."""
    n = A.shape[0]
    m = lens.shape[0]
    out = np.empty(n)
    Q = np.empty((m, 3, 3))
    Iv = np.empty((m, 3, 2))
    sets = np.empty((_MAX_DEPTH + 1, m), dtype=np.int64)
    counts = np.zeros(_MAX_DEPTH + 1, dtype=np.int64)
    size = 2 * _MAX_DEPTH + 4
    st1 = np.empty(size)
    st2 = np.empty(size)
    std = np.empty(size, dtype=np.int64)
    e = np.empty(3)
    for i in range(n):
        ha = 0.0
        hb = 0.0
        for c in range(3):
            ha += (A[i, c] - entry[c]) * normal[c]
            hb += (B[i, c] - entry[c]) * normal[c]
            e[c] = B[i, c] - A[i, c]
        if ha < 0.0 and hb < 0.0:
            out[i] = -np.inf
            continue
        tlo, thi = 0.0, 1.0
        if ha < 0.0:
            tlo = min(1.0, ha / (ha - hb))
        elif hb < 0.0:
            thi = max(0.0, ha / (ha - hb))
        ns = _candidate_pieces(A[i], e, tlo, thi, verts, dirs, lens, sets[0])
        counts[0] = ns
        _piece_quadratics(A[i], e, verts, dirs, lens, Q, Iv, sets[0], ns)
        best = _max_min_dist2(
            A[i], e, tlo, thi, verts, dirs, lens, Q, Iv, sets, counts, st1, st2, std
        )
        out[i] = math.sqrt(max(best, 0.0))
    return out
