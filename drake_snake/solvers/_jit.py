"""Small vector helpers for the compiled (numba) FABRIK kernels."""

from __future__ import annotations

import math

import numba
import numpy as np

#: every kernel is compiled once and cached on disk beside the package;
# error_model="numpy": a degenerate division yields inf/nan (never kept as the best q)
# instead of raising from inside a kernel
jit = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")


@jit
def norm3(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@jit
def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def cross3(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@jit
def rotation_between(u, v, R):
    """R (3x3) = the smallest rotation taking unit u to unit v (any axis if antiparallel)."""
    w0 = u[1] * v[2] - u[2] * v[1]
    w1 = u[2] * v[0] - u[0] * v[2]
    w2 = u[0] * v[1] - u[1] * v[0]
    c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if s < 1e-12:
        if c > 0.0:
            for i in range(3):
                for j in range(3):
                    R[i, j] = 1.0 if i == j else 0.0
            return
        # antiparallel: half turn about any axis perpendicular to u
        if abs(u[0]) < 0.9:
            w0, w1, w2 = 0.0, -u[2], u[1]
        else:
            w0, w1, w2 = u[2], 0.0, -u[0]
        s = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        w0 /= s
        w1 /= s
        w2 /= s
        s = 0.0
        c = -1.0
    else:
        w0 /= s
        w1 /= s
        w2 /= s
    t = 1.0 - c
    R[0, 0] = c + t * w0 * w0
    R[0, 1] = t * w0 * w1 - s * w2
    R[0, 2] = t * w0 * w2 + s * w1
    R[1, 0] = t * w0 * w1 + s * w2
    R[1, 1] = c + t * w1 * w1
    R[1, 2] = t * w1 * w2 - s * w0
    R[2, 0] = t * w0 * w2 - s * w1
    R[2, 1] = t * w1 * w2 + s * w0
    R[2, 2] = c + t * w2 * w2


@jit
def rotate_points_about(P, start, stop, pivot, R):
    """P[start:stop] <- pivot + R (P - pivot), in place."""
    for j in range(start, stop):
        x = P[j, 0] - pivot[0]
        y = P[j, 1] - pivot[1]
        z = P[j, 2] - pivot[2]
        P[j, 0] = pivot[0] + R[0, 0] * x + R[0, 1] * y + R[0, 2] * z
        P[j, 1] = pivot[1] + R[1, 0] * x + R[1, 1] * y + R[1, 2] * z
        P[j, 2] = pivot[2] + R[2, 0] * x + R[2, 1] * y + R[2, 2] * z


def as_c(a):
    """A C-contiguous float64 copy (the kernels index rows directly)."""
    return np.ascontiguousarray(a, dtype=np.float64)
