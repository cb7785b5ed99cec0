"""§4.2: the environment (pipe bore, obstacle half-spaces): one free-space predicate.

The predicate (:func:`constraint_depth`) serves the projection of the reaching passes,
the refinement's rows and the violation measure; :func:`exact_clearance` measures a
configuration exactly.

The constraints reach the compiled kernels as a named tuple of plain arrays
(:class:`Constraints`, made by :func:`pack_constraints`), so that one kernel serves
free space, a pipe and SceneGraph-derived obstacles alike.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from drake_snake._jit import jit, jit_leaf
from drake_snake.pipe_clearance import closest_on_polyline, min_segment_clearance
from drake_snake.solvers.kinematics import as_c, chain_from_q

__all__ = [
    "Constraints",
    "check_depth",
    "constraint_depth",
    "exact_clearance",
    "pack_constraints",
    "project_joint_point",
    "signed_depth",
]


#: the environment as the kernels read it (numba takes a named tuple as a struct):
#: the pipe's centerline polyline ``verts`` (m, 3), its unit ``dirs`` (m-1, 3) and
#: ``lens`` (m-1,), the entry plane's point ``entry`` (3,) and unit ``normal`` (3,);
#: the free bore radius of each joint point ``free_r`` (n+1,) and of each link
#: ``bore`` (n,); the obstacle half-spaces ``hs_points`` (h, 3), ``hs_normals`` (h, 3),
#: the distance each joint point keeps from them ``hs_offset`` (n+1,), the link each
#: binds ``hs_link`` (h,), and the link radii ``link_r`` (n,)
Constraints = namedtuple(
    "Constraints",
    "verts dirs lens entry normal free_r bore hs_points hs_normals hs_offset hs_link link_r",
)


def pack_constraints(arm, pipe=None, obstacles=None, margin=0.0):
    """The :class:`Constraints` of an arm with a pipe and obstacles, for the kernels.

    ``free_r[k]`` is the free bore radius of joint point k (pipe radius - the larger
    radius of links k-1 and k - margin), ``bore[k]`` the pipe radius - link k's radius
    (for the exact clearance); ``hs_offset[k]`` the distance joint point k keeps from
    an obstacle plane; a half-space row binds the link hs_link[j] (both its end
    points), or every link when -1. Without a pipe, verts is empty and the radii inf.
    """
    r = arm.link_radii
    n_links = r.shape[0]
    r_pt = np.empty(n_links + 1)
    r_pt[0] = r[0]
    r_pt[-1] = r[-1]
    r_pt[1:-1] = np.maximum(r[:-1], r[1:])
    if pipe is not None:
        verts = as_c(pipe.vertices)
        dirs = as_c(pipe.directions)
        lens = as_c(pipe.piece_lengths)
        entry = as_c(pipe.entry_point)
        normal = as_c(pipe.entry_normal)
        free_r = as_c(pipe.radius - r_pt - margin)
        bore = as_c(pipe.radius - r)
    else:
        verts = np.zeros((0, 3))
        dirs = np.zeros((0, 3))
        lens = np.zeros(0)
        entry = np.zeros(3)
        normal = np.array([1.0, 0.0, 0.0])
        free_r = np.full(n_links + 1, np.inf)
        bore = np.full(n_links, np.inf)
    if obstacles is not None and len(obstacles):
        hs_p = as_c(obstacles.points)
        hs_n = as_c(obstacles.normals)
        hs_link = np.array(obstacles.links, dtype=np.int64)
    else:
        hs_p = np.zeros((0, 3))
        hs_n = np.zeros((0, 3))
        hs_link = np.zeros(0, dtype=np.int64)
    hs_off = as_c(r_pt + margin)
    return Constraints(
        verts, dirs, lens, entry, normal, free_r, bore, hs_p, hs_n, hs_off, hs_link, as_c(r)
    )


@jit
def free_space(n):
    """The :class:`Constraints` of free space for n links: no pipe and no obstacle, so
    the kernels never read the radii and offsets."""
    return Constraints(
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
        np.full(n + 1, np.inf),
        np.full(n, np.inf),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        np.zeros(n + 1),
        np.zeros(0, dtype=np.int64),
        np.zeros(n),
    )


@jit
def held_off(cons, d):
    """``cons`` with the check points held d (m) farther from the wall and the obstacle
    planes than it asks: the free radii reduced by d, the obstacle offsets raised by d."""
    return Constraints(
        cons.verts, cons.dirs, cons.lens, cons.entry, cons.normal, cons.free_r - d, cons.bore,
        cons.hs_points, cons.hs_normals, cons.hs_offset + d, cons.hs_link, cons.link_r,
    )  # fmt: skip


@jit
def has_environment(cons):
    """A pipe or at least one obstacle half-space (else every point is free)."""
    return cons.verts.shape[0] >= 2 or cons.hs_link.shape[0] > 0


@jit_leaf
def row_binds_point(link, k):
    """A half-space row for ``link`` (-1: all) binds joint point k, an end of links
    k-1 and k."""
    return link < 0 or link == k or link == k - 1


@jit_leaf
def signed_depth(p, which, lim, off, cons, push):
    """The free-space predicate, signed: how deep point p is in constraint ``which`` (0:
    the pipe bore, free radius ``lim``; 1 + j: obstacle half-space j, kept ``off``
    away): > 0 inside the wall by that much, <= 0 free by that much (-inf before the
    pipe's entry plane, or without a pipe). Writes into push the unit direction that
    takes p away from the wall (towards the centerline, or along the plane normal).
    """
    verts, dirs, lens, entry, normal, free_r, bore, hs_p, hs_n, hs_off, hs_link, link_r = cons
    if which == 0:
        if verts.shape[0] < 2:
            return -np.inf
        h = (p[0] - entry[0]) * normal[0] + (p[1] - entry[1]) * normal[1]
        h += (p[2] - entry[2]) * normal[2]
        if h <= 0.0:
            return -np.inf
        d = closest_on_polyline(verts, dirs, lens, p, push)
        if d < 1e-12:
            return -lim
        for i in range(3):
            push[i] = (push[i] - p[i]) / d
        return d - lim
    j = which - 1
    g = (p[0] - hs_p[j, 0]) * hs_n[j, 0] + (p[1] - hs_p[j, 1]) * hs_n[j, 1]
    g += (p[2] - hs_p[j, 2]) * hs_n[j, 2]
    for i in range(3):
        push[i] = hs_n[j, i]
    return off - g


@jit_leaf
def constraint_depth(p, which, lim, off, cons, push):
    """The free-space predicate: how deep point p violates constraint ``which`` (0: the
    pipe bore, free radius ``lim``; 1 + j: obstacle half-space j, kept ``off`` away).

    Returns the depth (m, > 0 when violated, else 0) and writes into push the unit
    direction that takes p back (towards the centerline, or along the plane normal).
    A point before the pipe's entry plane is outside the pipe (free).
    """
    depth = signed_depth(p, which, lim, off, cons, push)
    return depth if depth > 0.0 else 0.0


@jit_leaf
def project_joint_point(p, k, cons, push):
    """Move joint point p (index k) into the free space, in place; True if it moved.

    Pipe: radially back to the free bore; half-spaces: out along the normal, in turn.
    push (3,) is scratch.
    """
    free_r, hs_off, hs_link = cons.free_r, cons.hs_offset, cons.hs_link
    moved = False
    for which in range(1 + hs_link.shape[0]):
        if which > 0 and not row_binds_point(hs_link[which - 1], k):
            continue
        depth = constraint_depth(p, which, free_r[k], hs_off[k], cons, push)
        if depth > 0.0:
            for i in range(3):
                p[i] += depth * push[i]
            moved = True
    return moved


@jit_leaf
def check_point(P, k, cons, m):
    """Check point k into m (odd k: the midpoint of link k // 2, or, for a link that
    crosses the pipe's entry plane, the point just past the plane, where the link's
    part in the pipe comes nearest the wall; even k: joint point k // 2), with its free
    bore radius, its obstacle offset, and how many modules move it. Returns (free
    radius, offset, moving modules)."""
    verts, entry, normal = cons.verts, cons.entry, cons.normal
    free_r, hs_off = cons.free_r, cons.hs_offset
    i = k // 2
    if k % 2 == 1:
        t = 0.5
        if verts.shape[0] >= 2:
            ha = 0.0
            hb = 0.0
            for j in range(3):
                ha += (P[i, j] - entry[j]) * normal[j]
                hb += (P[i + 1, j] - entry[j]) * normal[j]
            if ha <= 0.0 < hb:
                t = min(1.0, ha / (ha - hb) + 1e-7)
            elif hb <= 0.0 < ha:
                t = max(0.0, ha / (ha - hb) - 1e-7)
        for j in range(3):
            m[j] = (1.0 - t) * P[i, j] + t * P[i + 1, j]
        return min(free_r[i], free_r[i + 1]), max(hs_off[i], hs_off[i + 1]), i + 1
    for j in range(3):
        m[j] = P[i, j]
    return free_r[i], hs_off[i], i


@jit_leaf
def check_point_binds(link, k):
    """A half-space row of ``link`` (-1: every link) binds check point k (odd: the
    midpoint of link k // 2; even: joint point k // 2)."""
    i = k // 2
    if k % 2 == 1:
        return link < 0 or link == i
    return row_binds_point(link, i)


@jit_leaf
def check_depth(m, k, which, lim, off, cons, push):
    """:func:`signed_depth` of check point k (at m, with the free radius lim and the
    offset off of :func:`check_point`) in constraint ``which``; -inf where that
    constraint does not bind check point k (:func:`check_point_binds`)."""
    if which > 0 and not check_point_binds(cons.hs_link[which - 1], k):
        return -np.inf
    return signed_depth(m, which, lim, off, cons, push)


#: check-point penetration (m) that counts as clear of the wall and obstacles
VIOLATION_TOL = 1e-9


@jit
def violation(P, cons):
    """Total depth (m) by which the check points (:func:`check_point`) leave the free
    space; 0 when all are clear."""
    if not has_environment(cons):
        return 0.0
    hs_link = cons.hs_link
    n = P.shape[0] - 1
    total = 0.0
    push = np.empty(3)
    m = np.empty(3)
    for k in range(1, 2 * n + 1):
        lim, off, _ = check_point(P, k, cons, m)
        for which in range(1 + hs_link.shape[0]):
            depth = check_depth(m, k, which, lim, off, cons, push)
            if depth > 0.0:
                total += depth
    return total


@jit
def config_violation(q, a, cons):
    """:func:`violation` of the configuration q."""
    P = np.empty((a.shape[0] + 1, 3))
    R = np.empty((3, 3))
    chain_from_q(q, a, P, R)
    return violation(P, cons)


@jit
def exact_clearance(P, cons):
    """The exact minimum clearance (m) of the links (segments P[k] P[k+1]) to the pipe
    wall and the obstacle planes; +inf without either, negative where a link cuts in."""
    verts, dirs, lens, entry, normal, free_r, bore, hs_p, hs_n, hs_off, hs_link, link_r = cons
    n = P.shape[0] - 1
    c = math.inf
    if verts.shape[0] >= 2:
        c = min_segment_clearance(P[:-1], P[1:], bore, entry, normal, verts, dirs, lens)
    for j in range(hs_p.shape[0]):
        for k in range(n):
            if hs_link[j] >= 0 and hs_link[j] != k:
                continue
            h0 = 0.0
            h1 = 0.0
            for i in range(3):
                h0 += (P[k, i] - hs_p[j, i]) * hs_n[j, i]
                h1 += (P[k + 1, i] - hs_p[j, i]) * hs_n[j, i]
            # a segment's lowest point over a plane is an end point
            c = min(c, min(h0, h1) - link_r[k])
    return c
