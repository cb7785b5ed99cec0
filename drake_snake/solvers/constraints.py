"""Environment projection step of the reaching passes (§4.2): pipe bore and obstacle half-spaces.

The constraints reach the compiled kernels as a tuple of plain arrays (see
:func:`pack_constraints`), so that one kernel serves free space, a pipe and
SceneGraph-derived obstacles alike.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake.solvers._jit import as_c, jit

__all__ = ["pack_constraints", "project_joint_point"]


_PACKED = {}
_PACKED_MAX = 16


def pack_constraints(arm, pipe=None, obstacles=None, margin=0.0):
    """The constraint arrays for the kernels (cached: a controller re-solves with the
    same arm, pipe and margin at every step).

    See :func:`_pack` for the layout.
    """
    key = (id(arm), id(pipe), id(obstacles), float(margin))
    hit = _PACKED.get(key)
    if hit is not None and hit[0] is arm and hit[1] is pipe and hit[2] is obstacles:
        return hit[3]
    packed = _pack(arm, pipe, obstacles, margin)
    if len(_PACKED) >= _PACKED_MAX:
        _PACKED.pop(next(iter(_PACKED)))
    # the objects are kept with the entry, so their ids cannot be reused meanwhile
    _PACKED[key] = (arm, pipe, obstacles, packed)
    return packed


def _pack(arm, pipe, obstacles, margin):
    """The constraint arrays for the kernels.

    Returns (pipe_verts (m,3), piece_lengths (m-1,), pipe_entry (3,), pipe_normal (3,),
    free_r (n+1,),
    hs_points (h,3), hs_normals (h,3), hs_offset (n+1,), hs_link (h,)). Joint point k
    is shared by links k-1 and k, so it gets the larger of their radii; a half-space
    row binds the link hs_link[j] (both its end points), or every link when -1.
    """
    r = arm.link_radii
    r_pt = np.empty(arm.n_modules + 1)
    r_pt[0] = r[0]
    r_pt[-1] = r[-1]
    r_pt[1:-1] = np.maximum(r[:-1], r[1:])
    if pipe is not None:
        verts = as_c(pipe.vertices)
        seg_len = as_c(np.linalg.norm(np.diff(verts, axis=0), axis=1))
        entry = as_c(pipe.entry_point)
        normal = as_c(pipe.entry_normal)
        free_r = as_c(pipe.radius - r_pt - margin)
    else:
        verts = np.zeros((0, 3))
        seg_len = np.zeros(0)
        entry = np.zeros(3)
        normal = np.array([1.0, 0.0, 0.0])
        free_r = np.full(arm.n_modules + 1, np.inf)
    if obstacles is not None and len(obstacles):
        hs_p = as_c(obstacles.points)
        hs_n = as_c(obstacles.normals)
        hs_link = np.ascontiguousarray(obstacles.links, dtype=np.int64)
    else:
        hs_p = np.zeros((0, 3))
        hs_n = np.zeros((0, 3))
        hs_link = np.zeros(0, dtype=np.int64)
    hs_off = as_c(r_pt + margin)
    return verts, seg_len, entry, normal, free_r, hs_p, hs_n, hs_off, hs_link


@jit
def row_binds_point(link, k):
    """A half-space row for ``link`` (-1: all) binds joint point k, an end of links
    k-1 and k."""
    return link < 0 or link == k or link == k - 1


@jit
def _closest_on_polyline(verts, seg_len, p, out):
    """Closest point of the polyline to p (written to out); returns the distance.
    A piece farther than best + its length from its first vertex cannot be closer."""
    best = np.inf
    for j in range(verts.shape[0] - 1):
        ax, ay, az = verts[j, 0], verts[j, 1], verts[j, 2]
        e2 = (p[0] - ax) ** 2 + (p[1] - ay) ** 2 + (p[2] - az) ** 2
        if best < np.inf and e2 >= (best + seg_len[j]) ** 2:
            continue
        dx, dy, dz = verts[j + 1, 0] - ax, verts[j + 1, 1] - ay, verts[j + 1, 2] - az
        dd = dx * dx + dy * dy + dz * dz
        t = ((p[0] - ax) * dx + (p[1] - ay) * dy + (p[2] - az) * dz) / dd
        t = min(1.0, max(0.0, t))
        cx, cy, cz = ax + t * dx, ay + t * dy, az + t * dz
        e = math.sqrt((p[0] - cx) ** 2 + (p[1] - cy) ** 2 + (p[2] - cz) ** 2)
        if e < best:
            best = e
            out[0], out[1], out[2] = cx, cy, cz
    return best


@jit
def project_joint_point(p, k, cons, c):
    """Move joint point p (index k) into the free space, in place; True if it moved.

    Pipe: a point past the entry plane farther than free_r[k] from the centerline
    goes radially back to the free bore. Half-spaces: a point closer than
    hs_off[k] to an obstacle plane is pushed out along its normal. c (3,) is scratch.
    """
    verts, seg_len, entry, normal, free_r, hs_p, hs_n, hs_off, hs_link = cons
    moved = False
    if verts.shape[0] >= 2:
        h = (p[0] - entry[0]) * normal[0] + (p[1] - entry[1]) * normal[1]
        h += (p[2] - entry[2]) * normal[2]
        if h > 0.0:
            d = _closest_on_polyline(verts, seg_len, p, c)
            lim = free_r[k]
            if d > lim:
                s = lim / d if lim > 0.0 else 0.0
                for i in range(3):
                    p[i] = c[i] + s * (p[i] - c[i])
                moved = True
    for j in range(hs_p.shape[0]):
        if not row_binds_point(hs_link[j], k):
            continue
        g = (p[0] - hs_p[j, 0]) * hs_n[j, 0] + (p[1] - hs_p[j, 1]) * hs_n[j, 1]
        g += (p[2] - hs_p[j, 2]) * hs_n[j, 2]
        if g < hs_off[k]:
            for i in range(3):
                p[i] += (hs_off[k] - g) * hs_n[j, i]
            moved = True
    return moved
