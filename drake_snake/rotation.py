"""Rotation helpers (numpy): elementary rotations, roll-pitch-yaw, Rodrigues, poses.

Conventions: right-handed, active rotations, radians; ``rpy_matrix`` is Drake's
RollPitchYaw, R = Rz(yaw) Ry(pitch) Rx(roll) (fixed x, y, z axes).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "axis_angle_matrix",
    "pose_from_xyz_rpy",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_matrix",
    "smallest_rotation",
]


def rot_x(a: float) -> np.ndarray:
    """Rotation by angle a about the x axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation by angle a about the y axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation by angle a about the z axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(rpy: ArrayLike) -> np.ndarray:
    """Drake roll-pitch-yaw (roll, pitch, yaw about fixed x, y, z): Rz(y) Ry(p) Rx(r)."""
    r, p, y = (float(v) for v in np.asarray(rpy, dtype=float))
    return rot_z(y) @ rot_y(p) @ rot_x(r)


def axis_angle_matrix(axis: ArrayLike, angle: float) -> np.ndarray:
    """Rotation of ``angle`` about ``axis`` (Rodrigues); the identity for a zero axis."""
    w = np.asarray(axis, dtype=float)
    L = float(np.linalg.norm(w))
    if L < 1e-12:
        return np.eye(3)
    k = w / L
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def smallest_rotation(u: ArrayLike, v: ArrayLike) -> np.ndarray:
    """The smallest rotation taking the direction u onto the direction v (a half turn
    about an axis normal to u when they are opposite)."""
    a = np.asarray(u, dtype=float)
    b = np.asarray(v, dtype=float)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    w = np.cross(a, b)
    s = float(np.linalg.norm(w))
    c = float(np.dot(a, b))
    if s < 1e-12:
        if c > 0.0:
            return np.eye(3)
        trial = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        return axis_angle_matrix(np.cross(a, trial), math.pi)
    return axis_angle_matrix(w, math.atan2(s, c))


def pose_from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike, name: str = "pose") -> np.ndarray:
    """4x4 pose from a translation and Drake roll-pitch-yaw (see :func:`rpy_matrix`);
    ValueError naming ``name`` unless both are 3 finite numbers."""
    from drake_snake.arm import check_finite_array  # arm.py imports this module

    p = check_finite_array(f"{name} xyz", xyz, (3,))
    angles = check_finite_array(f"{name} rpy", rpy, (3,))
    X = np.eye(4)
    X[:3, :3] = rpy_matrix(angles)
    X[:3, 3] = p
    return X
