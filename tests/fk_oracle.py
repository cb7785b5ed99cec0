"""An independent forward kinematics for the tests (the contract of paper §2.1 as
SnakeArm documents it, written again from scratch): module k turns by q[2k] about z
(yaw), then by q[2k+1] about the new y (pitch), then moves link_length[k] along x."""

from __future__ import annotations

import math

import numpy as np


def _rz(t):
    return np.array(
        [[math.cos(t), -math.sin(t), 0.0], [math.sin(t), math.cos(t), 0.0], [0, 0, 1.0]]
    )


def _ry(t):
    return np.array(
        [[math.cos(t), 0.0, math.sin(t)], [0, 1.0, 0], [-math.sin(t), 0.0, math.cos(t)]]
    )


def tool_pose(link_lengths, q):
    """(R_BT, p_BT) of the tool in the base frame."""
    R = np.eye(3)
    p = np.zeros(3)
    for k, a in enumerate(link_lengths):
        R = R @ _rz(q[2 * k]) @ _ry(q[2 * k + 1])
        p = p + a * R[:, 0]
    return R, p


def errors(link_lengths, q, X_BT, mode):
    """Position error (m) and the mode's orientation error (rad), by chord formulas
    (an angle t between unit vectors has chord 2 sin(t/2); two rotations t apart
    differ by 2 sqrt(2) sin(t/2) in the Frobenius norm)."""
    R, p = tool_pose(link_lengths, q)
    e_p = float(np.linalg.norm(p - X_BT[:3, 3]))
    if mode == "position":
        return e_p, 0.0
    if mode == "pointing":
        chord = np.linalg.norm(R[:, 0] - X_BT[:3, 0])
        return e_p, 2.0 * math.asin(min(1.0, chord / 2.0))
    chord = np.linalg.norm(R - X_BT[:3, :3])
    return e_p, 2.0 * math.asin(min(1.0, chord / (2.0 * math.sqrt(2.0))))


def joint_points(link_lengths, q):
    """The base, every Hooke-joint point and the tip in the base frame, (n + 1, 3)."""
    R = np.eye(3)
    P = [np.zeros(3)]
    for k, a in enumerate(link_lengths):
        R = R @ _rz(q[2 * k]) @ _ry(q[2 * k + 1])
        P.append(P[-1] + a * R[:, 0])
    return np.array(P)


def half_space_clearance(link_lengths, link_radii, q, points, normals, links):
    """Smallest signed distance (m) from a link's surface to the half-spaces that bind
    it (row i binds link links[i], or every link when -1); a capsule link is clear of a
    half-space when both its end points are at least its radius inside."""
    P = joint_points(link_lengths, q)
    best = math.inf
    for p, n, link in zip(points, normals, links, strict=True):
        n = n / np.linalg.norm(n)
        for k in range(len(link_lengths)):
            if link in (-1, k):
                d = min(float(n @ (P[k] - p)), float(n @ (P[k + 1] - p))) - link_radii[k]
                best = min(best, d)
    return best
