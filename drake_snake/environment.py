"""SceneGraph's signed distances between the arm and its environment (paper §4.2, §5.3-5.4).

What the controller (:class:`drake_snake.controller.ScfabrikController`) and the runs of
:mod:`drake_snake.demo` measure on a scene that :mod:`drake_snake.scene` built:
:class:`EnvironmentQuery` asks SceneGraph for the signed distance of each arm geometry
to the environment geometries that can come within the query distance, pair by pair
(the pairwise query does not apply collision filters; pairs that SceneGraph filters are
skipped unless named query-only). Which pairs can come that close is decided first by
a compiled bound (a capsule about each arm geometry against a box about each other
geometry), so SceneGraph is asked about a few pairs of the hundreds of wall pieces.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Mapping
from typing import Any, NamedTuple

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Role, Sphere

from drake_snake._jit import jit

__all__ = [
    "EnvironmentPair",
    "EnvironmentQuery",
    "clearance_from_query",
    "clearances_from_query",
    "environment_pairs",
]

#: Slack (m) of the pre-test that picks the pairs SceneGraph is asked about.
CANDIDATE_SLACK = 1e-4
#: Bound of the golden-section steps of that pre-test (each shrinks the bracket by 0.618).
GOLDEN_ITERATIONS = 40


class EnvironmentPair(NamedTuple):
    """One arm-to-environment pair of SceneGraph's signed-distance query (world frame)."""

    other_id: object  # GeometryId of the non-arm geometry
    distance: float  # signed distance (m), < 0 in penetration
    p_WC: object  # witness point on the other geometry, (3,), or None
    nhat_W: object  # unit normal from the other geometry toward the arm, (3,), or None
    arm_id: object  # GeometryId of the arm's geometry


def _segment_bound(shape: Any) -> tuple[float, float] | None:
    """(half length of a core segment along the frame's z, radius) of a capsule that
    contains ``shape``; None for shapes without a bound here (always queried)."""
    if isinstance(shape, (Capsule, Cylinder)):
        return 0.5 * shape.length(), shape.radius()
    if isinstance(shape, Sphere):
        return 0.0, shape.radius()
    h = _box_bound(shape)
    return None if h is None else (0.0, float(np.linalg.norm(h)))


def _box_bound(shape: Any) -> np.ndarray | None:
    """Half sizes (3,) of a box about the frame's origin, aligned with its axes, that
    contains ``shape``; None for shapes without a bound here."""
    if isinstance(shape, Box):
        return 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    if isinstance(shape, Sphere):
        return np.full(3, shape.radius())
    if isinstance(shape, (Capsule, Cylinder)):
        r = shape.radius()
        extra = r if isinstance(shape, Capsule) else 0.0
        return np.array([r, r, 0.5 * shape.length() + extra])
    if isinstance(shape, Ellipsoid):
        return np.array([shape.a(), shape.b(), shape.c()])
    return None


@jit
def _point_box_distance(x: float, y: float, z: float, hx: float, hy: float, hz: float) -> float:
    dx = max(abs(x) - hx, 0.0)
    dy = max(abs(y) - hy, 0.0)
    dz = max(abs(z) - hz, 0.0)
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@jit
def _segment_box_distance(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float,
    hx: float, hy: float, hz: float,
) -> float:  # fmt: skip
    """The distance from the segment a b to the box |x| <= h (both in the box's frame),
    minimised along the segment (a convex function there) by golden section until the
    bracket's span is within CANDIDATE_SLACK: then at most half the slack above the
    minimum (the distance is 1-Lipschitz along the segment)."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    seg = math.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    lo, hi = 0.0, 1.0
    for _ in range(GOLDEN_ITERATIONS):
        if (hi - lo) * seg <= CANDIDATE_SLACK:
            break
        t1 = hi - g * (hi - lo)
        t2 = lo + g * (hi - lo)
        f1 = _point_box_distance(
            ax + t1 * (bx - ax), ay + t1 * (by - ay), az + t1 * (bz - az), hx, hy, hz
        )
        f2 = _point_box_distance(
            ax + t2 * (bx - ax), ay + t2 * (by - ay), az + t2 * (bz - az), hx, hy, hz
        )
        if f1 <= f2:
            hi = t2
        else:
            lo = t1
    t = 0.5 * (lo + hi)
    return _point_box_distance(
        ax + t * (bx - ax), ay + t * (by - ay), az + t * (bz - az), hx, hy, hz
    )


@jit
def _entry_depth(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float,
    hx: float, hy: float, hz: float, r: float,
) -> float:  # fmt: skip
    """A bound of how deep a capsule (core segment a b, radius r) that may enter the box
    |x| <= h can penetrate it: the two shapes' widths along the box's thinnest axis,
    plus CANDIDATE_SLACK."""
    if hx <= hy and hx <= hz:
        width = 2.0 * hx + abs(bx - ax)
    elif hy <= hz:
        width = 2.0 * hy + abs(by - ay)
    else:
        width = 2.0 * hz + abs(bz - az)
    return width + 2.0 * r + CANDIDATE_SLACK


@jit
def _near_pairs(
    A: np.ndarray,
    B: np.ndarray,
    r_arm: np.ndarray,
    R: np.ndarray,
    p: np.ndarray,
    h: np.ndarray,
    allowed: np.ndarray,
    max_distance: float,
    rows: np.ndarray,
    cols: np.ndarray,
    bounds: np.ndarray,
    lazy: np.ndarray,
    arm_exact: np.ndarray,
    exact: np.ndarray,
    ends: np.ndarray,
    cheap: np.ndarray,
) -> int:
    """The pairs (capsule i: segment A[i] B[i], radius r_arm[i]; the shape inside box
    j: pose R[j], p[j], half sizes h[j]) that may lie within max_distance +
    CANDIDATE_SLACK, in row-major order: returns their count n and writes rows[:n],
    cols[:n] and bounds[:n], a lower bound of each pair's distance: the segment's
    distance to the box (a convex function along the segment, minimised by golden
    section) less the radius, less CANDIDATE_SLACK; a segment that may enter the
    box gets minus the two shapes' widths along the box's thinnest axis (the deepest
    the capsule can then penetrate), less CANDIDATE_SLACK. Unbounded shapes (inf
    sizes) get -inf (always asked). A pair whose bounding spheres (the segment's
    middle and half length plus the radius; the box's centre and half diagonal) are
    farther apart than that is left out first.

    The pairs of the boxes j with ``lazy[j]`` (those of which only the nearest is
    asked about) come after the others, and only those that can be the nearest: a
    first bound from the separation along the box's axes (no larger than the
    golden-section bound) is kept for each (in ``ends`` and ``cheap``), and the
    pairs whose first bound exceeds an upper bound of the nearest one's distance (the
    distance of the segment's middle to a box that is the shape, ``exact[j]``, less
    the radius of a capsule or sphere, ``arm_exact[i]``, where that is within
    max_distance), by more than CANDIDATE_SLACK, are left out before their golden
    section: a pair asked about in the order of the bounds until one exceeds the
    smallest distance found could not be one of them."""
    n = 0
    m = 0  # lazy pairs, their first bounds in cheap[:m]
    upper = math.inf
    for i in range(A.shape[0]):
        mx = 0.5 * (A[i, 0] + B[i, 0])
        my = 0.5 * (A[i, 1] + B[i, 1])
        mz = 0.5 * (A[i, 2] + B[i, 2])
        half = 0.5 * math.sqrt(
            (B[i, 0] - A[i, 0]) ** 2 + (B[i, 1] - A[i, 1]) ** 2 + (B[i, 2] - A[i, 2]) ** 2
        )
        for j in range(p.shape[0]):
            if not allowed[i, j]:
                continue
            hx, hy, hz = h[j, 0], h[j, 1], h[j, 2]
            if not (math.isfinite(hx + hy + hz) and math.isfinite(r_arm[i])):
                if lazy[j]:
                    ends[m, 0], ends[m, 1], cheap[m] = i, j, -math.inf
                    m += 1
                else:
                    rows[n], cols[n], bounds[n] = i, j, -math.inf
                    n += 1
                continue
            # bounding spheres: their gap bounds the distance from below
            far = (
                max_distance + r_arm[i] + CANDIDATE_SLACK + half
                + math.sqrt(hx * hx + hy * hy + hz * hz)
            )  # fmt: skip
            dx, dy, dz = mx - p[j, 0], my - p[j, 1], mz - p[j, 2]
            if dx * dx + dy * dy + dz * dz > far * far:
                continue
            # the end points in the box's frame
            ax = ay = az = bx = by = bz = 0.0
            for k in range(3):
                da = A[i, k] - p[j, k]
                db = B[i, k] - p[j, k]
                ax += R[j, k, 0] * da
                ay += R[j, k, 1] * da
                az += R[j, k, 2] * da
                bx += R[j, k, 0] * db
                by += R[j, k, 1] * db
                bz += R[j, k, 2] * db
            reach = max_distance + r_arm[i] + CANDIDATE_SLACK
            # separation along the box's axes: a lower bound of the distance
            sx = max(min(ax, bx) - hx, -hx - max(ax, bx))
            sy = max(min(ay, by) - hy, -hy - max(ay, by))
            sz = max(min(az, bz) - hz, -hz - max(az, bz))
            if sx > reach or sy > reach or sz > reach:
                continue
            if lazy[j]:
                sep = max(sx, sy, sz, 0.0)
                if sep <= 0.5 * CANDIDATE_SLACK:
                    b0 = -_entry_depth(ax, ay, az, bx, by, bz, hx, hy, hz, r_arm[i])
                else:
                    b0 = sep - r_arm[i] - CANDIDATE_SLACK
                if exact[j] and arm_exact[i]:
                    u = (
                        _point_box_distance(
                            0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz), hx, hy, hz
                        )
                        - r_arm[i]
                    )
                    if u <= max_distance and u < upper:
                        upper = u
                ends[m, 0], ends[m, 1], cheap[m] = i, j, b0
                m += 1
                continue
            n = _keep_pair(ax, ay, az, bx, by, bz, hx, hy, hz, r_arm[i], reach, i, j,
                           rows, cols, bounds, n)  # fmt: skip
    for k in range(m):
        i, j = ends[k, 0], ends[k, 1]
        if cheap[k] > upper + CANDIDATE_SLACK:
            continue
        if cheap[k] == -math.inf:
            rows[n], cols[n], bounds[n] = i, j, -math.inf
            n += 1
            continue
        ax = ay = az = bx = by = bz = 0.0
        for c in range(3):
            da = A[i, c] - p[j, c]
            db = B[i, c] - p[j, c]
            ax += R[j, c, 0] * da
            ay += R[j, c, 1] * da
            az += R[j, c, 2] * da
            bx += R[j, c, 0] * db
            by += R[j, c, 1] * db
            bz += R[j, c, 2] * db
        reach = max_distance + r_arm[i] + CANDIDATE_SLACK
        n = _keep_pair(ax, ay, az, bx, by, bz, h[j, 0], h[j, 1], h[j, 2], r_arm[i], reach,
                       i, j, rows, cols, bounds, n)  # fmt: skip
    return n


@jit
def _keep_pair(
    ax: float, ay: float, az: float, bx: float, by: float, bz: float,
    hx: float, hy: float, hz: float, r: float, reach: float, i: int, j: int,
    rows: np.ndarray, cols: np.ndarray, bounds: np.ndarray, n: int,
) -> int:  # fmt: skip
    """Writes pair (i, j) at n with its golden-section bound when the segment (in the
    box's frame) lies within ``reach`` of the box; the new count."""
    d = _segment_box_distance(ax, ay, az, bx, by, bz, hx, hy, hz)
    if d > reach:
        return n
    bound = d - r - CANDIDATE_SLACK
    if d <= 0.5 * CANDIDATE_SLACK:
        bound = -_entry_depth(ax, ay, az, bx, by, bz, hx, hy, hz, r)
    rows[n], cols[n], bounds[n] = i, j, bound
    return n + 1


class EnvironmentQuery:
    """SceneGraph's signed-distance pairs between the arm and every other proximity
    geometry, within a distance, asked pair by pair for the pairs that can be that
    close: a capsule about each arm geometry against a box about each other geometry,
    whose separation along any of the box's axes bounds their distance from below.

    The result is SceneGraph's ``ComputeSignedDistancePairwiseClosestPoints`` on those
    pairs, except that pairs SceneGraph filters are skipped only when the other
    geometry is not in ``query_only`` (the query-only wall pieces, whose contact with
    the arm is filtered). The geometry index (shapes, anchored poses, filters) is
    rebuilt whenever SceneGraph's proximity geometry changes.
    """

    def __init__(self, arm_ids: Iterable[Any], query_only: Iterable[Any] = ()) -> None:
        self._arm_ids = frozenset(arm_ids)
        self._query_only = frozenset(query_only)
        self._version = None
        self._count = -1

    def _index(self, query_object: Any) -> None:
        inspector = query_object.inspector()
        version = inspector.geometry_version()
        count = inspector.num_geometries()
        if (
            self._version is not None
            and count == self._count
            and self._version.IsSameAs(version, Role.kProximity)
        ):
            return
        # in id order, so that the pairs (and the solver's rows) come in a fixed order
        ids = sorted(inspector.GetAllGeometryIds(Role.kProximity), key=lambda g: g.get_value())
        arm = [g for g in ids if g in self._arm_ids]
        env = [g for g in ids if g not in self._arm_ids]
        self._arm = arm
        self._env = env
        self._arm_half = np.zeros(len(arm))
        self._arm_r = np.full(len(arm), np.inf)
        # whether the shape is its bounding capsule (a ball about its middle lies inside)
        self._arm_exact = np.zeros(len(arm), dtype=bool)
        for i, g in enumerate(arm):
            shape = inspector.GetShape(g)
            b = _segment_bound(shape)
            if b is not None:
                self._arm_half[i], self._arm_r[i] = b
            self._arm_exact[i] = isinstance(shape, (Capsule, Sphere))
        world = inspector.world_frame_id()
        self._env_h = np.full((len(env), 3), np.inf)
        self._env_R = np.tile(np.eye(3), (len(env), 1, 1))
        self._env_p = np.zeros((len(env), 3))
        self._env_dynamic = []
        # whether the shape is its bounding box
        self._env_exact = np.zeros(len(env), dtype=bool)
        for j, g in enumerate(env):
            shape = inspector.GetShape(g)
            h = _box_bound(shape)
            if h is not None:
                self._env_h[j] = h
            self._env_exact[j] = isinstance(shape, Box)
            if inspector.GetFrameId(g) == world:
                X = query_object.GetPoseInWorld(g)
                self._env_R[j] = X.rotation().matrix()
                self._env_p[j] = X.translation()
            else:
                self._env_dynamic.append(j)
        allowed = np.ones((len(arm), len(env)), dtype=bool)
        for i, a in enumerate(arm):
            for j, g in enumerate(env):
                if g not in self._query_only and inspector.CollisionFiltered(a, g):
                    allowed[i, j] = False
        self._allowed = allowed
        self._rows = np.zeros(allowed.size, dtype=np.int64)
        self._cols = np.zeros(allowed.size, dtype=np.int64)
        self._bounds = np.zeros(allowed.size)
        self._ends = np.zeros((allowed.size, 2), dtype=np.int64)
        self._cheap = np.zeros(allowed.size)
        self._no_lazy = np.zeros(len(env), dtype=bool)
        self._version = version
        self._count = count
        self._member_set: Collection[Any] | None = None

    def candidates(self, query_object: Any, max_distance: float) -> list[tuple[Any, Any, float]]:
        """(arm_id, other_id, lower bound of their distance) for the pairs that may lie
        within ``max_distance``."""
        rows, cols, bounds = self._candidate_arrays(query_object, max_distance)
        arm, env = self._arm, self._env
        return [
            (arm[i], env[j], b)
            for i, j, b in zip(rows.tolist(), cols.tolist(), bounds.tolist(), strict=True)
        ]

    def _candidate_arrays(
        self, query_object: Any, max_distance: float, nearest: Collection[Any] = frozenset()
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The candidate pairs as (rows, cols, bounds): indices into the arm's and the
        environment's geometries (in id order) and the lower bounds of their distances;
        of the pairs with a geometry in ``nearest``, only those that can be the nearest
        of them (after the others, see :func:`_near_pairs`)."""
        self._index(query_object)
        if not self._arm or not self._env:
            return self._rows[:0], self._cols[:0], self._bounds[:0]
        for j in self._env_dynamic:
            X = query_object.GetPoseInWorld(self._env[j])
            self._env_R[j] = X.rotation().matrix()
            self._env_p[j] = X.translation()
        # each core segment: the frame's origin -+ half its length along the frame's z
        X = np.array([query_object.GetPoseInWorld(g).GetAsMatrix34() for g in self._arm])
        half_z = self._arm_half[:, None] * X[:, :, 2]
        A = X[:, :, 3] - half_z
        B = X[:, :, 3] + half_z
        n = _near_pairs(
            A,
            B,
            self._arm_r,
            self._env_R,
            self._env_p,
            self._env_h,
            self._allowed,
            float(max_distance),
            self._rows,
            self._cols,
            self._bounds,
            self._members(nearest) if nearest else self._no_lazy,
            self._arm_exact,
            self._env_exact,
            self._ends,
            self._cheap,
        )
        return self._rows[:n], self._cols[:n], self._bounds[:n]

    def _members(self, ids: Collection[Any]) -> np.ndarray:
        """Whether each environment geometry (in id order) is in ``ids`` (kept for the
        last set asked about, until the geometry index is rebuilt)."""
        if self._member_set is not ids:
            self._member_set = ids
            self._member_mask = np.array([g in ids for g in self._env], dtype=bool)
        return self._member_mask

    def pairs(
        self,
        query_object: Any,
        max_distance: float,
        distance_only: Collection[Any] = frozenset(),
        nearest_only: bool = False,
    ) -> list[EnvironmentPair]:
        """:class:`EnvironmentPair` list as :func:`environment_pairs` returns it.

        With ``nearest_only``, of the pairs with a geometry in ``distance_only`` only
        those that can be the nearest are asked about: in the order of their lower
        bounds, until the next bound exceeds the smallest distance SceneGraph has
        reported (so the minimum over them is still SceneGraph's, exactly)."""
        if not math.isfinite(max_distance) or max_distance < 0.0:
            raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
        out: list[EnvironmentPair] = []
        rows, cols, bounds = self._candidate_arrays(
            query_object, max_distance, distance_only if nearest_only else frozenset()
        )
        if not rows.size:
            return out
        arm, env = self._arm, self._env
        if nearest_only:
            later = self._members(distance_only)[cols]
            now = np.flatnonzero(~later)
            later = np.flatnonzero(later)
        else:
            now, later = np.arange(rows.size), rows[:0]
        for k in now.tolist():
            self._ask(query_object, arm[rows[k]], env[cols[k]], max_distance, distance_only, out)
        best = math.inf
        # in the order of their bounds (ties in candidate order)
        for k in later[np.argsort(bounds[later], kind="stable")].tolist():
            if bounds[k] > best:
                break
            e = self._ask(
                query_object, arm[rows[k]], env[cols[k]], max_distance, distance_only, out
            )
            if e is not None:
                best = min(best, e.distance)
        return out

    @staticmethod
    def _ask(
        query_object: Any,
        arm: Any,
        other: Any,
        max_distance: float,
        distance_only: Collection[Any],
        out: list[EnvironmentPair],
    ) -> EnvironmentPair | None:
        pair = query_object.ComputeSignedDistancePairClosestPoints(arm, other)
        distance = float(pair.distance)
        if distance > max_distance:
            return None
        if other in distance_only:
            e = EnvironmentPair(other, distance, None, None, arm)
        else:
            if pair.id_A == arm:
                p_OC, nhat_W = pair.p_BCb, np.asarray(pair.nhat_BA_W)
            else:
                p_OC, nhat_W = pair.p_ACa, -np.asarray(pair.nhat_BA_W)
            p_WC = query_object.GetPoseInWorld(other) @ np.asarray(p_OC)
            e = EnvironmentPair(other, distance, p_WC, nhat_W, arm)
        out.append(e)
        return e


def environment_pairs(
    query_object: Any,
    arm_ids: Iterable[Any],
    max_distance: float,
    distance_only: Collection[Any] = frozenset(),
    query_only: Iterable[Any] = (),
) -> list[EnvironmentPair]:
    """SceneGraph's signed-distance pairs between the arm and everything else.

    Returns a list of :class:`EnvironmentPair`: the witness point on the non-arm
    geometry in world and the unit normal pointing from it toward the arm
    (SceneGraph's ``nhat_BA_W`` points from B toward A: kept when the arm is A,
    negated when the arm is B). Pairs within the arm are skipped, and so are pairs
    SceneGraph filters unless the other geometry is in ``query_only``. For geometries
    in ``distance_only`` the witness point and normal are None (they cost a pose
    look-up each). See :class:`EnvironmentQuery` (which keeps its geometry index
    between calls).
    """
    return EnvironmentQuery(arm_ids, query_only).pairs(query_object, max_distance, distance_only)


def clearances_from_query(
    query_object: Any,
    arm_ids: Iterable[Any],
    groups: Mapping[str, Iterable[Any]],
    max_distance: float = 1.0,
) -> dict[str, float]:
    """{name: minimum signed distance (m) between the arm and the geometry ids of that
    group}, from one SceneGraph query; +inf for a group with nothing within
    ``max_distance``. The groups' geometries are measured whatever SceneGraph's
    collision filters say."""
    if not math.isfinite(max_distance) or max_distance < 0.0:
        raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
    sets = {name: frozenset(ids) for name, ids in groups.items()}
    out = dict.fromkeys(sets, math.inf)
    if not any(sets.values()):
        return out
    every = frozenset().union(*sets.values())
    for e in EnvironmentQuery(arm_ids, every).pairs(query_object, max_distance, every):
        for name, ids in sets.items():
            if e.other_id in ids and e.distance < out[name]:
                out[name] = e.distance
    return out


def clearance_from_query(
    query_object: Any,
    arm_ids: Iterable[Any],
    among: Iterable[Any] | None = None,
    max_distance: float = 1.0,
) -> float:
    """Minimum signed distance (m) between the arm and the geometries ``among`` (all
    non-arm geometries SceneGraph does not filter, when None); +inf when none is
    within ``max_distance``. The geometries ``among`` are measured whatever
    SceneGraph's collision filters say."""
    if not math.isfinite(max_distance) or max_distance < 0.0:
        raise ValueError(f"max_distance must be finite and >= 0, got {max_distance!r}")
    among = None if among is None else frozenset(among)
    query = EnvironmentQuery(arm_ids, () if among is None else among)
    every = frozenset() if among is None else among
    best = math.inf
    for e in query.pairs(query_object, max_distance, distance_only=every):
        if (among is None or e.other_id in among) and e.distance < best:
            best = e.distance
    return best
