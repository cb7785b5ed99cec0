"""The hyper-redundant arm of paper §2.1: modules of a Hooke joint (yaw, pitch) and a link."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike

import drake_snake
from drake_snake._jit import jit
from drake_snake.rotation import rot_y, rot_z
from drake_snake.validation import (
    JointSpace,
    as_pose_matrix,
    check_feed_range,
    check_finite_array,
    finite_scalar,
)

if TYPE_CHECKING:
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import ModelInstanceIndex

__all__ = ["SnakeArm", "as_pose_matrix", "check_finite_array", "finite_scalar"]

#: Segment-length tolerance (m) accepted by :meth:`SnakeArm.angles_from_points`.
POINTS_LENGTH_TOL = 1e-6


@jit
def link_frames_into(q: np.ndarray, a: np.ndarray, out: np.ndarray) -> None:
    """out[k] = X_BL_k (4x4) for every link, by the kinematics of :class:`SnakeArm`."""
    r00, r01, r02 = 1.0, 0.0, 0.0
    r10, r11, r12 = 0.0, 1.0, 0.0
    r20, r21, r22 = 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    for k in range(a.shape[0]):
        cy, sy = math.cos(q[2 * k]), math.sin(q[2 * k])
        cp, sp = math.cos(q[2 * k + 1]), math.sin(q[2 * k + 1])
        # M = Rz(yaw) Ry(pitch)
        m00, m01, m02 = cy * cp, -sy, cy * sp
        m10, m11, m12 = sy * cp, cy, sy * sp
        m20, m21, m22 = -sp, 0.0, cp
        n00 = r00 * m00 + r01 * m10 + r02 * m20
        n01 = r00 * m01 + r01 * m11 + r02 * m21
        n02 = r00 * m02 + r01 * m12 + r02 * m22
        n10 = r10 * m00 + r11 * m10 + r12 * m20
        n11 = r10 * m01 + r11 * m11 + r12 * m21
        n12 = r10 * m02 + r11 * m12 + r12 * m22
        n20 = r20 * m00 + r21 * m10 + r22 * m20
        n21 = r20 * m01 + r21 * m11 + r22 * m21
        n22 = r20 * m02 + r21 * m12 + r22 * m22
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = n00, n01, n02, n10, n11, n12, n20, n21, n22
        px += a[k] * r00
        py += a[k] * r10
        pz += a[k] * r20
        out[k, 0, 0], out[k, 0, 1], out[k, 0, 2], out[k, 0, 3] = r00, r01, r02, px
        out[k, 1, 0], out[k, 1, 1], out[k, 1, 2], out[k, 1, 3] = r10, r11, r12, py
        out[k, 2, 0], out[k, 2, 1], out[k, 2, 2], out[k, 2, 3] = r20, r21, r22, pz
        out[k, 3, 0], out[k, 3, 1], out[k, 3, 2], out[k, 3, 3] = 0.0, 0.0, 0.0, 1.0


def _broadcast(name: str, value: ArrayLike, n: int, positive: bool = False) -> np.ndarray:
    arr = check_finite_array(name, value)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if positive and np.any(arr <= 0.0):
        raise ValueError(f"{name} must be positive")
    return arr.copy()


class SnakeArm(JointSpace):
    """A chain of ``n_modules`` Hooke-joint modules (paper §2.1, Table II).

    Kinematics: module k rotates by ``q[2k]`` about the
    current z axis (yaw), then by ``q[2k+1]`` about the new y axis (pitch), then
    translates ``link_length[k]`` along the new x axis. The tool frame T is at the
    tip with the last module's axes; its x axis is the pointing direction and the
    end roll is the rotation about it. Base frame B; ``X_WB`` places it in world.
    Angles in radians, lengths in metres.

    ``joint_lower`` / ``joint_upper`` are a scalar, a (2,) [yaw, pitch] pair,
    or per-joint arrays of shape (2 * n_modules,).

    ``feed_range=(lo, hi)`` (m) gives the arm a base feed: a prismatic joint that
    slides the base along B's x axis, so that the base at feed f sits at
    ``X_WB @ Translation([f, 0, 0])``; ``None`` (the default) is a fixed base. B is
    the base frame at zero feed, and ``fk``, ``joint_points`` and ``link_frames``
    express their results in it for the ``feed=`` they are given.
    """

    def __init__(
        self,
        n_modules: int,
        link_length: ArrayLike,
        link_radius: ArrayLike,
        joint_lower: ArrayLike,
        joint_upper: ArrayLike,
        X_WB: Any = None,
        feed_range: Any = None,
    ) -> None:
        if isinstance(n_modules, bool) or not isinstance(n_modules, (int, np.integer)):
            raise ValueError(f"n_modules must be an integer, got {n_modules!r}")
        if n_modules < 1:
            raise ValueError(f"n_modules must be >= 1, got {n_modules}")
        n = int(n_modules)
        self._n = n
        self._a = _broadcast("link_length", link_length, n, positive=True)
        self._r = _broadcast("link_radius", link_radius, n, positive=True)
        self._lo = self._joint_array("joint_lower", joint_lower)
        self._hi = self._joint_array("joint_upper", joint_upper)
        if np.any(self._lo > self._hi):
            raise ValueError("joint_lower must not exceed joint_upper")
        self._X_WB = np.eye(4) if X_WB is None else as_pose_matrix("X_WB", X_WB)
        self._feed_range = None if feed_range is None else check_feed_range(feed_range)
        for arr in (self._a, self._r, self._lo, self._hi, self._X_WB):
            arr.setflags(write=False)

    def _joint_array(self, name: str, value: ArrayLike) -> np.ndarray:
        arr = check_finite_array(name, value)
        nq = 2 * self._n
        if arr.ndim == 0:
            return np.full(nq, float(arr))
        if arr.shape == (2,):
            return np.tile(arr, self._n)
        if arr.shape == (nq,):
            return arr.copy()
        raise ValueError(f"{name} must be a scalar, shape (2,) or ({nq},), got {arr.shape}")

    @classmethod
    def paper(cls, X_WB: Any = None, feed_range: Any = None) -> SnakeArm:
        """The paper's arm: 10 modules, 200 mm links, 55 mm diameter, +-45 deg joints."""
        lim = np.radians(45.0)
        return cls(10, 0.2, 0.0275, -lim, lim, X_WB=X_WB, feed_range=feed_range)

    # ------------------------------------------------------------------ properties
    @property
    def n_modules(self) -> int:
        return self._n

    @property
    def nq(self) -> int:
        return 2 * self._n

    @property
    def link_lengths(self) -> np.ndarray:
        return self._a

    @property
    def link_radii(self) -> np.ndarray:
        return self._r

    @property
    def length(self) -> float:
        return float(np.sum(self._a))

    def with_feed_range(self, feed_range: Any) -> SnakeArm:
        """This arm with the base feed ``feed_range`` ((lo, hi) in m; None: a fixed base)."""
        return SnakeArm(
            self.n_modules,
            self.link_lengths,
            self.link_radii,
            self.q_lower,
            self.q_upper,
            X_WB=self.X_WB,
            feed_range=feed_range,
        )

    def __repr__(self) -> str:
        return f"SnakeArm(n_modules={self._n}, length={self.length:.4g} m, {self._limits_text()})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SnakeArm):
            return NotImplemented
        return (
            self._n == other._n
            and self._feed_range == other._feed_range
            and all(
                np.array_equal(a, b)
                for a, b in (
                    (self._a, other._a),
                    (self._r, other._r),
                    (self._lo, other._lo),
                    (self._hi, other._hi),
                    (self._X_WB, other._X_WB),
                )
            )
        )

    def __hash__(self) -> int:
        return hash((self._n, self._a.tobytes(), self._feed_range, self._X_WB.tobytes()))

    # ------------------------------------------------------------------ kinematics
    def link_frames(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """Poses X_BL_k of every link frame (at the link's tip), shape (n_modules, 4, 4)."""
        q = self.check_q(q)
        f = self.check_feed(feed)
        out = np.empty((self._n, 4, 4))
        link_frames_into(q, self._a, out)
        if f != 0.0:
            out[:, 0, 3] += f
        return out

    def fk(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """Tool pose X_BT (4x4) in the base frame (at zero feed)."""
        return self.link_frames(q, feed)[-1]

    def joint_points(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """The Hooke-joint points and the tip in B, shape (n_modules + 1, 3); row 0 is the
        base (at ``[feed, 0, 0]``)."""
        frames = self.link_frames(q, feed)
        base = np.zeros(3)
        base[0] = self.check_feed(feed)
        return np.vstack([base, frames[:, :3, 3]])

    def angles_from_points(self, P: ArrayLike, tol: float = POINTS_LENGTH_TOL) -> np.ndarray:
        """The paper's Shape2angle: joint angles whose joint points are P (Alg. 1, line 7).

        P has shape (n_modules + 1, 3) in the base frame with P[0] at the origin.
        Each link direction is expressed in the previous link's frame as
        (cos y cos p, sin y cos p, -sin p), giving yaw y in (-pi, pi] and pitch p
        in [-pi/2, pi/2]. So ``angles_from_points(joint_points(q))`` returns q
        whenever every ``|pitch| < pi/2`` and ``|yaw| < pi``; at the pitch singularity
        ``|pitch| = pi/2`` the yaw is undefined and 0 is returned (the points are still
        reproduced exactly). A segment whose length differs from the arm's by more
        than ``tol`` metres, or P[0] away from the origin by more than ``tol``, is a
        ValueError.
        """
        P = check_finite_array("P", P, (self._n + 1, 3))
        if np.linalg.norm(P[0]) > tol:
            raise ValueError(f"P[0] must be the base origin (within {tol} m)")
        d = np.diff(P, axis=0)
        lengths = np.linalg.norm(d, axis=1)
        bad = np.abs(lengths - self._a) > tol
        if np.any(bad):
            k = int(np.argmax(bad))
            raise ValueError(
                f"P segment {k} has length {lengths[k]:.9g} m, the arm's link is "
                f"{self._a[k]:.9g} m (tolerance {tol} m)"
            )
        q = np.empty(self.nq)
        R = np.eye(3)
        for k in range(self._n):
            v = R.T @ (d[k] / lengths[k])
            horiz = np.hypot(v[0], v[1])
            pitch = np.arctan2(-v[2], horiz)
            yaw = np.arctan2(v[1], v[0]) if horiz > 1e-15 else 0.0
            q[2 * k] = yaw
            q[2 * k + 1] = pitch
            R = R @ rot_z(yaw) @ rot_y(pitch)
        return q

    @classmethod
    def from_plant(
        cls,
        plant: MultibodyPlant,
        model_instance: ModelInstanceIndex,
        link_radius: ArrayLike | None = None,
        scene_graph: SceneGraph | None = None,
        tool_frame: str = "tool",
    ) -> SnakeArm:
        """The arm of ``model_instance`` in a finalized MultibodyPlant: base pose (the weld,
        or the default context), link lengths, joint order and limits, checked against
        the plant's kinematics (:func:`drake_snake.model.arm_from_plant`, which the
        package serves with its Drake side on first use: this module imports neither)."""
        return cast(Any, drake_snake).arm_from_plant(
            plant, model_instance, link_radius, scene_graph, tool_frame
        )
