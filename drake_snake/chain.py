"""§2.1 generalised: a serial chain of revolute joints, each with its own axis and the
fixed transform to the next, exactly as a MultibodyPlant holds them.

The paper's arm (:class:`drake_snake.SnakeArm`) is the special case of two coincident
orthogonal axes per module; this model also covers single-axis modules with links
between them and any twist from one axis to the next, universal joints (two axes at
one point), welded bodies between joints (folded into the fixed transforms), any axis
order and sign, an odd joint count, unequal links and a tool anywhere on the last
body. The kinematics (:func:`chain_fk_into`) are compiled; the class validates and
packs.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

import drake_snake
from drake_snake._jit import jit
from drake_snake.validation import JointSpace, as_pose_matrix, check_feed_range, check_finite_array

__all__ = ["SerialChain", "chain_fk_into", "chain_frames_into"]

#: a joint axis must have a norm within this of 1 (it is normalised exactly)
AXIS_NORM_TOL = 1e-6


@jit
def _rotate_about(M: np.ndarray, w: np.ndarray, U: np.ndarray, k: int, c: float, s: float) -> None:
    """M <- M R(u, angle) in place for the unit u = U[k], with w = M u and (c, s) the
    angle's cosine and sine: M R = c M + s M [u]x + (1 - c) w u^T (Rodrigues)."""
    t = 1.0 - c
    u0, u1, u2 = U[k, 0], U[k, 1], U[k, 2]
    for i in range(3):
        m0, m1, m2 = M[i, 0], M[i, 1], M[i, 2]
        # row i of M [u]x: (m1 u2 - m2 u1, m2 u0 - m0 u2, m0 u1 - m1 u0)
        M[i, 0] = c * m0 + s * (m1 * u2 - m2 * u1) + t * w[i] * u0
        M[i, 1] = c * m1 + s * (m2 * u0 - m0 * u2) + t * w[i] * u1
        M[i, 2] = c * m2 + s * (m0 * u1 - m1 * u0) + t * w[i] * u2


@jit
def _advance(M: np.ndarray, p: np.ndarray, X: np.ndarray, k: int) -> None:
    """(M, p) <- (M, p) X[k] in place, for the rigid transforms X (m, 4, 4) (indexed,
    not sliced: a view per call costs reference counting in the inner loops)."""
    for i in range(3):
        p[i] += M[i, 0] * X[k, 0, 3] + M[i, 1] * X[k, 1, 3] + M[i, 2] * X[k, 2, 3]
    for i in range(3):
        m0, m1, m2 = M[i, 0], M[i, 1], M[i, 2]
        for j in range(3):
            M[i, j] = m0 * X[k, 0, j] + m1 * X[k, 1, j] + m2 * X[k, 2, j]


@jit
def _axis_in(M: np.ndarray, U: np.ndarray, k: int, w: np.ndarray) -> None:
    """w = M U[k]: joint k's axis in the frame M is expressed in."""
    for i in range(3):
        w[i] = M[i, 0] * U[k, 0] + M[i, 1] * U[k, 1] + M[i, 2] * U[k, 2]


@jit
def chain_fk_into(
    q: np.ndarray,
    X_PJ: np.ndarray,
    axes: np.ndarray,
    X_JT: np.ndarray,
    P: np.ndarray,
    W: np.ndarray,
    R: np.ndarray,
) -> None:
    """Forward kinematics of the chain into preallocated arrays: P (n+1, 3) the joint
    origins and the tool origin in B, W (n, 3) the joint axes in B, R (3, 3) the tool
    rotation R_BT. X_PJ[j] is joint j's frame in the frame of joint j-1 after its
    rotation (B for j = 0), axes[j] its unit axis in that frame, X_JT (1, 4, 4) the
    tool in the last joint's rotated frame. (Scalars and R only: no allocation, as
    this runs in every step of the refinement.)"""
    n = q.shape[0]
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    px, py, pz = 0.0, 0.0, 0.0
    for k in range(n + 1):
        X = X_JT if k == n else X_PJ
        kk = 0 if k == n else k
        t0, t1, t2 = X[kk, 0, 3], X[kk, 1, 3], X[kk, 2, 3]
        px += R[0, 0] * t0 + R[0, 1] * t1 + R[0, 2] * t2
        py += R[1, 0] * t0 + R[1, 1] * t1 + R[1, 2] * t2
        pz += R[2, 0] * t0 + R[2, 1] * t1 + R[2, 2] * t2
        for i in range(3):
            m0, m1, m2 = R[i, 0], R[i, 1], R[i, 2]
            for j in range(3):
                R[i, j] = m0 * X[kk, 0, j] + m1 * X[kk, 1, j] + m2 * X[kk, 2, j]
        P[k, 0], P[k, 1], P[k, 2] = px, py, pz
        if k == n:
            break
        u0, u1, u2 = axes[k, 0], axes[k, 1], axes[k, 2]
        w0 = R[0, 0] * u0 + R[0, 1] * u1 + R[0, 2] * u2
        w1 = R[1, 0] * u0 + R[1, 1] * u1 + R[1, 2] * u2
        w2 = R[2, 0] * u0 + R[2, 1] * u1 + R[2, 2] * u2
        W[k, 0], W[k, 1], W[k, 2] = w0, w1, w2
        c, s = math.cos(q[k]), math.sin(q[k])
        t = 1.0 - c
        for i in range(3):
            m0, m1, m2 = R[i, 0], R[i, 1], R[i, 2]
            wi = w0 if i == 0 else (w1 if i == 1 else w2)
            R[i, 0] = c * m0 + s * (m1 * u2 - m2 * u1) + t * wi * u0
            R[i, 1] = c * m1 + s * (m2 * u0 - m0 * u2) + t * wi * u1
            R[i, 2] = c * m2 + s * (m0 * u1 - m1 * u0) + t * wi * u2


@jit
def chain_frames_into(
    q: np.ndarray, X_PJ: np.ndarray, axes: np.ndarray, X_JT: np.ndarray, out: np.ndarray
) -> None:
    """out[k] = X_BJ_k (4x4): joint k's frame after its rotation, for every joint; out[n]
    is the tool X_BT (X_JT of shape (1, 4, 4))."""
    n = q.shape[0]
    p = np.zeros(3)
    R = np.eye(3)
    w = np.empty(3)
    for k in range(n + 1):
        if k == n:
            _advance(R, p, X_JT, 0)
        else:
            _advance(R, p, X_PJ, k)
            _axis_in(R, axes, k, w)
            _rotate_about(R, w, axes, k, math.cos(q[k]), math.sin(q[k]))
        for i in range(3):
            for j in range(3):
                out[k, i, j] = R[i, j]
            out[k, i, 3] = p[i]
            out[k, 3, i] = 0.0
        out[k, 3, 3] = 1.0


def _per_joint(name: str, value: ArrayLike, n: int, positive: bool = False) -> np.ndarray:
    arr = check_finite_array(name, value)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if positive and np.any(arr <= 0.0):
        raise ValueError(f"{name} must be positive, got {arr.tolist()}")
    return np.array(arr, dtype=np.float64, order="C")


def _frozen(arr: ArrayLike) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64, order="C")
    arr.setflags(write=False)
    return arr


class SerialChain(JointSpace):
    """A serial chain of ``n`` revolute joints with a tool (paper §2.1, generalised).

    Kinematics: starting in the base frame B, for each joint j apply the fixed
    transform ``joint_poses[j]`` (joint j's frame J_j in the previous joint's rotated
    frame; in B for j = 0), then rotate by ``q[j]`` about ``axes[j]`` (a unit vector
    in J_j); after the last joint apply ``tool_pose`` to reach the tool frame T.
    ``pointing_axis`` (a unit vector in T, default its x axis) is the tool direction
    that pointing targets align: a target's ``R_BT @ pointing_axis``. The body is the
    polyline through the joint origins and the tool origin; segment j (joint j's
    origin to the next) has radius ``link_radius[j]``.

    ``joint_lower`` / ``joint_upper`` (rad) are scalars or shape (n,);
    ``feed_range=(lo, hi)`` (m) slides the base along B's x axis, as for SnakeArm;
    ``joint_names`` (optional) name the joints in q order for messages.
    """

    def __init__(
        self,
        joint_poses: ArrayLike,
        axes: ArrayLike,
        tool_pose: Any,
        link_radius: ArrayLike,
        joint_lower: ArrayLike,
        joint_upper: ArrayLike,
        X_WB: Any = None,
        feed_range: Any = None,
        pointing_axis: ArrayLike = (1.0, 0.0, 0.0),
        joint_names: Any = None,
    ) -> None:
        X_PJ = check_finite_array("joint_poses", joint_poses)
        if X_PJ.ndim != 3 or X_PJ.shape[1:] != (4, 4) or X_PJ.shape[0] < 1:
            raise ValueError(f"joint_poses must have shape (n, 4, 4) with n >= 1, got {X_PJ.shape}")
        n = X_PJ.shape[0]
        for j in range(n):
            as_pose_matrix(f"joint_poses[{j}]", X_PJ[j])
        u = check_finite_array("axes", axes, (n, 3))
        norms = np.linalg.norm(u, axis=1)
        if np.any(np.abs(norms - 1.0) > AXIS_NORM_TOL):
            j = int(np.argmax(np.abs(norms - 1.0)))
            raise ValueError(f"axes[{j}] must be a unit vector, got norm {norms[j]:.6g}")
        self._n = n
        self._X_PJ = _frozen(X_PJ)
        self._axes = _frozen(u / norms[:, None])
        self._X_JT = _frozen(as_pose_matrix("tool_pose", tool_pose))
        self._r = _frozen(_per_joint("link_radius", link_radius, n, positive=True))
        self._lo = _frozen(_per_joint("joint_lower", joint_lower, n))
        self._hi = _frozen(_per_joint("joint_upper", joint_upper, n))
        if np.any(self._lo > self._hi):
            j = int(np.argmax(self._lo > self._hi))
            raise ValueError(f"joint_lower[{j}] must not exceed joint_upper[{j}]")
        self._X_WB = _frozen(np.eye(4) if X_WB is None else as_pose_matrix("X_WB", X_WB))
        self._feed_range = None if feed_range is None else check_feed_range(feed_range)
        v = check_finite_array("pointing_axis", pointing_axis, (3,))
        nv = float(np.linalg.norm(v))
        if not nv > 1e-9:
            raise ValueError("pointing_axis must be a non-zero 3-vector")
        self._u = _frozen(v / nv)
        if joint_names is None:
            joint_names = [f"joint_{j}" for j in range(n)]
        names = [str(s) for s in joint_names]
        if len(names) != n:
            raise ValueError(f"joint_names must name {n} joints, got {len(names)}")
        self._names = tuple(names)
        # the segment lengths are fixed: joint j's origin to the next one's
        d = [np.linalg.norm(X_PJ[j + 1, :3, 3]) for j in range(n - 1)]
        d.append(np.linalg.norm(self._X_JT[:3, 3]))
        self._d = _frozen(d)
        self._reach = float(np.linalg.norm(X_PJ[0, :3, 3]) + np.sum(self._d))
        if not self._reach > 0.0:
            raise ValueError("the chain has no length: every joint and the tool at one point")
        # the kernels' tool frame has its x axis along the pointing axis
        self._R_align = _frozen(_frame_with_x(self._u))
        X_JTk = self._X_JT.copy()
        X_JTk[:3, :3] = X_JTk[:3, :3] @ self._R_align
        self._X_JTk = _frozen(X_JTk)

    # ------------------------------------------------------------------ properties
    @property
    def n_joints(self) -> int:
        return self._n

    @property
    def nq(self) -> int:
        return self._n

    @property
    def joint_poses(self) -> np.ndarray:
        """X_PJ (n, 4, 4): each joint's frame in the previous joint's rotated frame."""
        return self._X_PJ

    @property
    def axes(self) -> np.ndarray:
        """(n, 3): each joint's unit axis in its own frame."""
        return self._axes

    @property
    def tool_pose(self) -> np.ndarray:
        """X_JT: the tool in the last joint's rotated frame."""
        return self._X_JT

    @property
    def pointing_axis(self) -> np.ndarray:
        """The tool's pointing direction, a unit vector in T."""
        return self._u

    @property
    def kernel_tool_pose(self) -> np.ndarray:
        """X_JT with the tool rotated so that its x axis is the pointing axis (what the
        compiled solver works with)."""
        return self._X_JTk

    @property
    def tool_alignment(self) -> np.ndarray:
        """R_TK: the kernels' tool frame K in T (its x axis is the pointing axis)."""
        return self._R_align

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self._names

    @property
    def segment_lengths(self) -> np.ndarray:
        """(n,): the fixed distance from each joint's origin to the next (the last: to
        the tool)."""
        return self._d

    @property
    def link_radii(self) -> np.ndarray:
        return self._r

    @property
    def length(self) -> float:
        """An upper bound of the tool's distance from B's origin (m): the first joint's
        offset plus every segment; a target farther than this is unreachable."""
        return self._reach

    def with_feed_range(self, feed_range: Any) -> SerialChain:
        """This chain with the base feed ``feed_range`` ((lo, hi) in m; None: fixed)."""
        return SerialChain(
            self._X_PJ, self._axes, self._X_JT, self._r, self._lo, self._hi,
            X_WB=self._X_WB, feed_range=feed_range, pointing_axis=self._u,
            joint_names=self._names,
        )  # fmt: skip

    def __repr__(self) -> str:
        return f"SerialChain(n_joints={self._n}, reach={self._reach:.4g} m, {self._limits_text()})"

    def _key(self) -> tuple[Any, ...]:
        return (
            self._n, self._feed_range, self._names, self._X_PJ.tobytes(), self._axes.tobytes(),
            self._X_JT.tobytes(), self._r.tobytes(), self._lo.tobytes(), self._hi.tobytes(),
            self._X_WB.tobytes(), self._u.tobytes(),
        )  # fmt: skip

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SerialChain):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    # ------------------------------------------------------------------ kinematics
    def joint_frames(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """X_BJ_k of every joint after its rotation and the tool X_BT last, (n + 1, 4, 4)."""
        q = np.array(self.check_q(q), dtype=np.float64, order="C")
        f = self.check_feed(feed)
        out = np.empty((self._n + 1, 4, 4))
        chain_frames_into(q, self._X_PJ, self._axes, self._X_JT[None], out)
        if f != 0.0:
            out[:, 0, 3] += f
        return out

    def fk(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """Tool pose X_BT (4x4) in the base frame (at zero feed)."""
        return self.joint_frames(q, feed)[-1]

    def joint_points(self, q: ArrayLike, feed: float = 0.0) -> np.ndarray:
        """The body polyline in B, (n + 1, 3): the joint origins, then the tool origin."""
        return self.joint_frames(q, feed)[:, :3, 3].copy()

    @classmethod
    def from_plant(cls, plant: Any, model_instance: Any, **kwargs: Any) -> SerialChain:
        """The chain of ``model_instance`` in a finalized MultibodyPlant, read by
        :func:`drake_snake.model.chain_from_plant` (its keyword arguments), which the
        package serves with its Drake side on first use: this module imports neither."""
        return cast(Any, drake_snake).chain_from_plant(plant, model_instance, **kwargs)


def _frame_with_x(u: np.ndarray) -> np.ndarray:
    """A rotation whose x column is the unit u (the identity when u is x)."""
    if np.allclose(u, (1.0, 0.0, 0.0), atol=0.0, rtol=0.0):
        return np.eye(3)
    helper = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, u)
    y /= np.linalg.norm(y)
    return np.column_stack([u, y, np.cross(u, y)])
