"""Small rigid nudges of a case, to check that a single case's verdict does not hinge
on floating-point detail (the last bits a different CPU or library build may change):
a test that rests on one hand-picked target asserts its verdict on the nudged copies
too, or a rate over them."""

from __future__ import annotations

import math

import numpy as np

#: the size of a nudge: 1 um of translation, 1 urad of rotation
EPS = 1e-6


def _rotation(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def nudges(eps=EPS):
    """[(name, D)]: the identity and the 12 rigid transforms D (4x4) that move by
    +-eps m along, or turn by +-eps rad about, each axis of the frame the case is
    given in (apply as D @ X to every pose of the case)."""
    out = [("exact", np.eye(4))]
    for axis, name in enumerate("xyz"):
        for sign in (1.0, -1.0):
            D = np.eye(4)
            D[axis, 3] = sign * eps
            out.append((f"{'+' if sign > 0 else '-'}{name}", D))
            D = np.eye(4)
            D[:3, :3] = _rotation(axis, sign * eps)
            out.append((f"{'+' if sign > 0 else '-'}r{name}", D))
    return out
