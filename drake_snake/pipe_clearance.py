"""§4.2 / §5.3: the compiled pipe distances (point to centerline, exact link clearance).

The exact clearance of a link is the largest distance from a point of the segment
(past the entry plane) to the polyline, found by branch and bound over the segment
parameter; it is evaluated by every solve in a pipe, so it must cost microseconds.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit, jit_leaf

__all__ = [
    "closest_on_polyline",
    "closest_points_on_polyline",
    "min_segment_clearance",
    "segment_max_distances",
]

#: interval halvings before a node is solved by all pairs regardless
_MAX_DEPTH = 40
#: a node with at most this many candidate pieces is solved by all pairs
_LEAF_PIECES = 3
#: after this many nodes every further node is solved by all pairs (bounds the work)
_NODE_BUDGET = 4096


@jit_leaf
def piece_projection(px, py, pz, verts, dirs, lens, j):
    """(squared distance, arc parameter s in [0, lens[j]]) of the point (px, py, pz) to
    polyline piece j: the one point-to-polyline distance of the package."""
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
    return rx * rx + ry * ry + rz * rz, s


@jit_leaf
def _piece_d2(px, py, pz, verts, dirs, lens, j):
    """Squared distance of the point (px, py, pz) to polyline piece j."""
    return piece_projection(px, py, pz, verts, dirs, lens, j)[0]


@jit_leaf
def closest_on_polyline(verts, dirs, lens, p, out):
    """Closest point of the polyline to p (written to out); returns the distance.
    A piece farther than best + its length from its first vertex cannot be closer."""
    best2 = np.inf
    best = np.inf
    jb = -1
    sb = 0.0
    for j in range(lens.shape[0]):
        e2 = (p[0] - verts[j, 0]) ** 2 + (p[1] - verts[j, 1]) ** 2 + (p[2] - verts[j, 2]) ** 2
        if jb >= 0 and e2 >= (best + lens[j]) ** 2:
            continue
        d2, s = piece_projection(p[0], p[1], p[2], verts, dirs, lens, j)
        if d2 < best2:
            best2, jb, sb = d2, j, s
            best = math.sqrt(d2)
    for i in range(3):
        out[i] = verts[jb, i] + sb * dirs[jb, i]
    return best


@jit_leaf
def closest_points_on_polyline(P, verts, dirs, lens, D, C):
    """:func:`closest_on_polyline` for every row of P: distances into D, points into C."""
    for i in range(P.shape[0]):
        D[i] = closest_on_polyline(verts, dirs, lens, P[i], C[i])


@jit_leaf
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


@jit_leaf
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


@jit_leaf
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


@jit_leaf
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


@jit_leaf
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


@jit_leaf
def _max_min_dist2(a, e, tlo, thi, floor, verts, dirs, lens, Q, Iv, sets, counts, st1, st2, std):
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

    ``floor`` (squared) is a value already known to be reached elsewhere: intervals
    that cannot exceed it are cut, and the result is ``floor`` itself when nothing on
    [tlo, thi] exceeds it (pass -1 for the plain maximum). Any larger result is the
    same exact maximum as without a floor.
    """
    best = floor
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


#: pieces per bounding sphere of the clearance's pruning
_GROUP = 8


@jit_leaf
def _piece_groups(verts, gc, gr):
    """Bounding spheres (centres gc, radii gr) of the runs of _GROUP consecutive pieces,
    the radii padded against round-off; the number of groups."""
    m = verts.shape[0] - 1
    ng = (m + _GROUP - 1) // _GROUP
    for g in range(ng):
        j0 = g * _GROUP
        j1 = min(m, j0 + _GROUP)
        for c in range(3):
            gc[g, c] = 0.5 * (verts[j0, c] + verts[j1, c])
        r2 = 0.0
        for j in range(j0, j1 + 1):
            dx = verts[j, 0] - gc[g, 0]
            dy = verts[j, 1] - gc[g, 1]
            dz = verts[j, 2] - gc[g, 2]
            r2 = max(r2, dx * dx + dy * dy + dz * dz)
        gr[g] = math.sqrt(r2) * (1.0 + 1e-9) + 1e-12
    return ng


@jit_leaf
def _group_lb2(px, py, pz, gc, gr, g):
    """A lower bound of the squared distance of a point to every piece of group g."""
    dx = px - gc[g, 0]
    dy = py - gc[g, 1]
    dz = pz - gc[g, 2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz) - gr[g]
    return d * d if d > 0.0 else 0.0


@jit_leaf
def _segment_bounds2(a, e, tlo, thi, verts, dirs, lens, gc, gr, ng, L):
    """(lb2, ub2, ub2_halves): bounds of max f^2 on [tlo, thi], the values being those
    of one pass over every piece.

    lb2 = the largest of f^2 at tlo, thi and the midpoint (values f takes);
    ub2 = min_j max(d_j(tlo), d_j(thi))^2 (each d_j is convex, f <= d_j);
    ub2_halves = the same bound taken on each half, the larger of the two (or ub2 if
    that is smaller). A group of
    pieces (:func:`_piece_groups`) whose bounding sphere shows that none of its pieces
    can lower any of the four minima is skipped (the nearest group to the midpoint
    first, so the minima start low). L (ng, 3) is scratch.
    """
    p1x, p1y, p1z = a[0] + tlo * e[0], a[1] + tlo * e[1], a[2] + tlo * e[2]
    p2x, p2y, p2z = a[0] + thi * e[0], a[1] + thi * e[1], a[2] + thi * e[2]
    tm = 0.5 * (tlo + thi)
    pmx, pmy, pmz = a[0] + tm * e[0], a[1] + tm * e[1], a[2] + tm * e[2]
    g0 = 0
    for g in range(ng):
        L[g, 0] = _group_lb2(p1x, p1y, p1z, gc, gr, g)
        L[g, 1] = _group_lb2(p2x, p2y, p2z, gc, gr, g)
        L[g, 2] = _group_lb2(pmx, pmy, pmz, gc, gr, g)
        if L[g, 2] < L[g0, 2]:
            g0 = g
    f1 = np.inf
    f2 = np.inf
    fm = np.inf
    ub2 = np.inf
    ub_lo = np.inf
    ub_hi = np.inf
    m = lens.shape[0]
    for k in range(ng):
        g = g0 if k == 0 else (k - 1 if k <= g0 else k)
        l1, l2, lm = L[g, 0], L[g, 1], L[g, 2]
        if (
            l1 > f1 and l2 > f2 and lm > fm and max(l1, l2) > ub2
            and max(l1, lm) > ub_lo and max(lm, l2) > ub_hi
        ):  # fmt: skip
            continue
        for j in range(g * _GROUP, min(m, (g + 1) * _GROUP)):
            d1 = _piece_d2(p1x, p1y, p1z, verts, dirs, lens, j)
            d2 = _piece_d2(p2x, p2y, p2z, verts, dirs, lens, j)
            dm = _piece_d2(pmx, pmy, pmz, verts, dirs, lens, j)
            f1 = min(f1, d1)
            f2 = min(f2, d2)
            fm = min(fm, dm)
            ub2 = min(ub2, max(d1, d2))
            ub_lo = min(ub_lo, max(d1, dm))
            ub_hi = min(ub_hi, max(dm, d2))
    return max(f1, f2, fm), ub2, min(ub2, max(ub_lo, ub_hi))


@jit_leaf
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
    return _pieces_within(a, e, ub2, verts, dirs, lens, S)


@jit_leaf
def _pieces_within(a, e, ub2, verts, dirs, lens, S):
    """The pieces (into S) whose distance to the segment a -> a + e can be at most
    sqrt(ub2), by the bound |midpoint - midpoint| - both half lengths; their number."""
    return _grouped_pieces_within(a, e, ub2, verts, dirs, lens, S, verts, lens, 0)


@jit_leaf
def _grouped_pieces_within(a, e, ub2, verts, dirs, lens, S, gc, gr, ng):
    """:func:`_pieces_within`, the same pieces in the same order, skipping the groups
    of pieces (:func:`_piece_groups`, ng of them; ng = 0: no groups) whose bounding
    sphere fails the same bound."""
    m = lens.shape[0]
    # round-off slack: keeping a piece too many costs time, dropping one is wrong
    ub = math.sqrt(ub2) * (1.0 + 1e-9) + 1e-12
    cx, cy, cz = a[0] + 0.5 * e[0], a[1] + 0.5 * e[1], a[2] + 0.5 * e[2]
    half = 0.5 * math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    ns = 0
    for g in range(max(ng, 1)):
        j0, j1 = 0, m
        if ng > 0:
            dx = gc[g, 0] - cx
            dy = gc[g, 1] - cy
            dz = gc[g, 2] - cz
            if math.sqrt(dx * dx + dy * dy + dz * dz) - half - gr[g] > ub:
                continue
            j0, j1 = g * _GROUP, min(m, (g + 1) * _GROUP)
        ns = _pieces_in(cx, cy, cz, half, ub, j0, j1, verts, dirs, lens, S, ns)
    return ns


@jit_leaf
def _pieces_in(cx, cy, cz, half, ub, j0, j1, verts, dirs, lens, S, ns):
    """The pieces j0 <= j < j1 within the bound of :func:`_pieces_within` appended to
    S[ns:]; the new count."""
    for j in range(j0, j1):
        h = 0.5 * lens[j]
        dx = verts[j, 0] + h * dirs[j, 0] - cx
        dy = verts[j, 1] + h * dirs[j, 1] - cy
        dz = verts[j, 2] + h * dirs[j, 2] - cz
        if math.sqrt(dx * dx + dy * dy + dz * dz) - half - h <= ub:
            S[ns] = j
            ns += 1
    return ns


@jit
def _work_arrays(m):
    """The scratch of :func:`_max_min_dist2` for a polyline of m pieces: (Q, Iv, sets,
    counts, st1, st2, std), see :func:`_piece_quadratics` and the interval stack."""
    Q = np.empty((m, 3, 3))
    Iv = np.empty((m, 3, 2))
    sets = np.empty((_MAX_DEPTH + 1, m), dtype=np.int64)
    counts = np.zeros(_MAX_DEPTH + 1, dtype=np.int64)
    size = 2 * _MAX_DEPTH + 4
    st1 = np.empty(size)
    st2 = np.empty(size)
    std = np.empty(size, dtype=np.int64)
    return Q, Iv, sets, counts, st1, st2, std


@jit
def segment_max_distances(A, B, entry, normal, verts, dirs, lens):
    """For each segment A[i] -> B[i]: the exact largest distance from its part past the
    entry plane to the polyline (verts, dirs, lens); -inf if no part is past it."""
    n = A.shape[0]
    m = lens.shape[0]
    out = np.empty(n)
    Q, Iv, sets, counts, st1, st2, std = _work_arrays(m)
    e = np.empty(3)
    for i in range(n):
        past, tlo, thi = _past_entry(A[i], B[i], entry, normal, e)
        if not past:
            out[i] = -np.inf
            continue
        ns = _candidate_pieces(A[i], e, tlo, thi, verts, dirs, lens, sets[0])
        counts[0] = ns
        _piece_quadratics(A[i], e, verts, dirs, lens, Q, Iv, sets[0], ns)
        best = _max_min_dist2(
            A[i], e, tlo, thi, -1.0, verts, dirs, lens, Q, Iv, sets, counts, st1, st2, std
        )
        out[i] = math.sqrt(max(best, 0.0))
    return out


@jit_leaf
def _past_entry(a, b, entry, normal, e):
    """The part of segment a -> b past the entry plane: (any part past it, tlo, thi) in
    the segment parameter; writes b - a into e."""
    ha = 0.0
    hb = 0.0
    for c in range(3):
        ha += (a[c] - entry[c]) * normal[c]
        hb += (b[c] - entry[c]) * normal[c]
        e[c] = b[c] - a[c]
    if ha < 0.0 and hb < 0.0:
        return False, 0.0, 1.0
    tlo, thi = 0.0, 1.0
    if ha < 0.0:
        tlo = min(1.0, ha / (ha - hb))
    elif hb < 0.0:
        thi = max(0.0, ha / (ha - hb))
    return True, tlo, thi


#: relative slack below a link's known excess at which the other links are bounded
_FLOOR_SLACK = 1e-9


@jit
def min_segment_clearance(A, B, bore, entry, normal, verts, dirs, lens):
    """min over the segments A[k] -> B[k] with a part past the entry plane of
    bore[k] - (that part's exact largest distance to the polyline); +inf if none.

    The same value as the minimum of bore - :func:`segment_max_distances`, found with
    less work: every segment's distance is first bounded from its ends and midpoint
    (one pass over the pieces), the segments are then solved from the likeliest
    minimum on, and each one only as far as it could still lower the minimum (a
    segment whose upper bound cannot is skipped; the branch and bound of one that can
    cuts every interval that cannot). The minimum found is always a segment's own
    exact value, computed exactly as by :func:`segment_max_distances`.
    """
    n = A.shape[0]
    m = lens.shape[0]
    past = np.zeros(n, dtype=np.bool_)
    lo_t = np.empty(n)
    hi_t = np.empty(n)
    lb = np.empty(n)
    ub2s = np.empty(n)
    tight = np.empty(n)
    E = np.empty((n, 3))
    gc = np.empty(((m + _GROUP - 1) // _GROUP, 3))
    gr = np.empty(gc.shape[0])
    ng = _piece_groups(verts, gc, gr)
    L = np.empty((ng, 3))
    g = -np.inf  # a lower bound of max_k (dist_k - bore_k), reached by some segment
    for i in range(n):
        ok, tlo, thi = _past_entry(A[i], B[i], entry, normal, E[i])
        past[i], lo_t[i], hi_t[i] = ok, tlo, thi
        lb[i] = -np.inf
        if ok:
            lb2, ub2s[i], tight[i] = _segment_bounds2(
                A[i], E[i], tlo, thi, verts, dirs, lens, gc, gr, ng, L
            )
            lb[i] = math.sqrt(lb2) - bore[i]
            g = max(g, lb[i])
    if g == -np.inf:
        return np.inf
    order = np.argsort(-lb)
    Q, Iv, sets, counts, st1, st2, std = _work_arrays(m)
    c = np.inf
    for i in order:
        if not past[i]:
            continue
        # segment i matters only where its distance exceeds bore[i] + g (a segment
        # that cannot is skipped: its clearance is at least -g, which some segment
        # reaches); the floor sits a little below that, so that the segment that
        # reaches g is solved
        r = bore[i] + g
        floor = r * r * (1.0 - _FLOOR_SLACK) if r > 0.0 else -1.0
        if tight[i] <= floor:
            continue
        a, e = A[i], E[i]
        ns = _grouped_pieces_within(a, e, ub2s[i], verts, dirs, lens, sets[0], gc, gr, ng)
        counts[0] = ns
        _piece_quadratics(a, e, verts, dirs, lens, Q, Iv, sets[0], ns)
        best = _max_min_dist2(
            a, e, lo_t[i], hi_t[i], floor, verts, dirs, lens, Q, Iv, sets, counts, st1, st2,
            std,
        )  # fmt: skip
        if best > floor:
            ci = bore[i] - math.sqrt(max(best, 0.0))
            c = min(c, ci)
            g = max(g, -ci)
    return c
