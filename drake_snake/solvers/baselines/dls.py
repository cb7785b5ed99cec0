"""§1, Table I, ref. [13]: the damped-least-squares Jacobian IK baseline, with joint clamping.

Pure numpy. The geometric Jacobian is analytic: joint ``2k`` (yaw) turns about the z
axis of the frame before module k, joint ``2k+1`` (pitch) about the y axis after that
yaw, both through the module's joint point. The damping is adapted Levenberg-Marquardt
style (smaller after an accepted step, larger after a rejected one), joints that sit at
a limit and are pushed outward are dropped from the step, and each step is clamped to
the limits.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike

from drake_snake.solvers.kinematics import as_c, bend_straight, orientation_error
from drake_snake.solvers.types import MethodOutput, Problem

if TYPE_CHECKING:
    from drake_snake.arm import SnakeArm
    from drake_snake.chain import SerialChain

__all__ = ["geometric_jacobian", "solve_dls"]

#: damping bounds and update factors (lambda has units of m^2, like J J^T)
LAMBDA_INIT = 1e-2
LAMBDA_MIN = 1e-10
LAMBDA_MAX = 1e4
LAMBDA_DOWN = 0.3
LAMBDA_UP = 10.0
#: largest change of any joint in one step (rad): keeps the linearisation honest
MAX_STEP = 0.5
#: a restart is due when the accepted cost has not fallen below STALL_RATIO times
#: its value STALL_WINDOW accepted steps ago; a restart draws q uniformly from the
#: middle RESTART_SPREAD fraction of each joint's range
STALL_WINDOW = 20
STALL_RATIO = 0.5
RESTART_SPREAD = 0.5


def _chain_kinematics(
    chain: SerialChain, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A SerialChain's tool pose (its x axis along the pointing axis, as the solvers'
    targets are), joint axes and joint origins, all in B, by the chain's own FK."""
    frames = chain.joint_frames(q)
    X_BT = frames[-1].copy()
    X_BT[:3, :3] = X_BT[:3, :3] @ chain.tool_alignment
    axes = np.einsum("kij,kj->ki", frames[:-1, :3, :3], chain.axes)
    return X_BT, axes, frames[:-1, :3, 3].copy()


def _kinematics(
    arm: SnakeArm | SerialChain, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link frames, joint points, and the yaw/pitch axes, all in the base frame B."""
    if not hasattr(arm, "link_frames"):
        return _chain_kinematics(arm, q)
    arm = cast("SnakeArm", arm)
    frames = arm.link_frames(q)
    n = arm.n_modules
    R_before = np.empty((n, 3, 3))
    R_before[0] = np.eye(3)
    R_before[1:] = frames[:-1, :3, :3]
    p_joint = np.zeros((n, 3))
    p_joint[1:] = frames[:-1, :3, 3]
    yaw = q[0::2]
    # pitch axis = R_before @ Rz(yaw) @ e_y
    local_y = np.column_stack([-np.sin(yaw), np.cos(yaw), np.zeros(n)])
    axes = np.empty((2 * n, 3))
    axes[0::2] = R_before[:, :, 2]
    axes[1::2] = np.einsum("kij,kj->ki", R_before, local_y)
    points = np.repeat(p_joint, 2, axis=0)
    return frames[-1], axes, points


def geometric_jacobian(arm: SnakeArm, q: ArrayLike) -> np.ndarray:
    """The tool's geometric Jacobian in B, shape (6, nq): rows [linear velocity; angular]."""
    q = arm.check_q(q)
    X_BT, axes, points = _kinematics(arm, q)
    return _jacobian(X_BT, axes, points)


def _jacobian(X_BT: np.ndarray, axes: np.ndarray, points: np.ndarray) -> np.ndarray:
    J = np.empty((6, axes.shape[0]))
    J[:3] = np.cross(axes, X_BT[:3, 3] - points).T
    J[3:] = axes.T
    return J


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector w of a rotation matrix R (so R = exp([w]x)), robust near 0 and pi."""
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = 0.5 * np.linalg.norm(v)
    c = 0.5 * (np.trace(R) - 1.0)
    angle = np.arctan2(s, c)
    if s > 1e-6:
        return v * (angle / (2.0 * s))
    if c > 0.0:
        return 0.5 * v  # near identity: first order is exact enough
    # near pi: R ~ 2 a a^T - I; take the best-conditioned column of (R + I) / 2
    B = 0.5 * (R + np.eye(3))
    i = int(np.argmax(np.diag(B)))
    a = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
    a /= np.linalg.norm(a)
    if np.dot(a, v) < 0.0:
        a = -a
    return angle * a


def _residual(
    problem: Problem, X_BT: np.ndarray, J: np.ndarray, length_scale: float
) -> tuple[np.ndarray, np.ndarray]:
    """Weighted error e and Jacobian rows A with A dq ~ e, for the problem's mode."""
    e_p = problem.p_target - X_BT[:3, 3]
    # a residual longer than the arm cannot be closed by one step: capped at twice the
    # arm's length, its direction kept (a target 1e200 m away would overflow e @ e)
    gap = math.hypot(*e_p.tolist())  # scaled: no overflow
    cap = 2.0 * problem.arm.length
    if gap > cap:
        e_p = e_p * (cap / gap)
    if problem.mode == "position":
        return e_p, J[:3]
    R_a = X_BT[:3, :3]
    R_t = problem.X_BT[:3, :3]
    if problem.mode == "pose":
        # w_B = R_a log(R_a^T R_t): the rotation that takes R_a onto R_t, in B
        w = R_a @ _rotation_log(R_a.T @ R_t)
        e = np.concatenate([e_p, length_scale * w])
        A = np.vstack([J[:3], length_scale * J[3:]])
        return e, A
    # pointing: rotate x_a onto x_t; only the two components normal to x_a matter
    x_a, x_t = R_a[:, 0], R_t[:, 0]
    cross = np.cross(x_a, x_t)
    s = np.linalg.norm(cross)
    angle = np.arctan2(s, float(np.dot(x_a, x_t)))
    axis = cross / s if s > 1e-12 else R_a[:, 1]
    w = angle * axis
    N = R_a[:, 1:].T  # (2, 3): tool y and z axes
    e = np.concatenate([e_p, length_scale * (N @ w)])
    A = np.vstack([J[:3], length_scale * (N @ J[3:])])
    return e, A


def _errors(problem: Problem, X_BT: np.ndarray) -> tuple[float, float]:
    pos = math.hypot(*(X_BT[:3, 3] - problem.p_target).tolist())
    ori = orientation_error(problem.mode, X_BT[:3, :3], problem.X_BT[:3, :3])
    return pos, ori


def _start(problem: Problem) -> np.ndarray:
    q = problem.q0.copy()
    if problem.mode != "position":
        # the straight arm is singular for the roll and poorly conditioned for pointing
        q = bend_straight(as_c(q), as_c(problem.arm.q_lower), as_c(problem.arm.q_upper))
    return q


def _damped_step(
    A: np.ndarray, e: np.ndarray, lam: float, q: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """LM step J^T (J J^T + lam I)^-1 e, dropping joints at a limit that it pushes outward."""
    free = np.ones(A.shape[1], dtype=bool)
    at_lo = q <= lo + 1e-12
    at_hi = q >= hi - 1e-12
    eye = np.eye(A.shape[0])
    dq = np.zeros(A.shape[1])
    for _ in range(4):  # at most a few passes: each removes the newly blocked joints
        Af = A[:, free]
        y = np.linalg.solve(Af @ Af.T + lam * eye, e)
        dq = np.zeros(A.shape[1])
        dq[free] = Af.T @ y
        blocked = free & ((at_lo & (dq < 0.0)) | (at_hi & (dq > 0.0)))
        if not np.any(blocked):
            break
        free &= ~blocked
        if not np.any(free):
            return np.zeros(A.shape[1])
    big = np.max(np.abs(dq))
    if big > MAX_STEP:
        dq *= MAX_STEP / big
    return dq


def solve_dls(problem: Problem) -> MethodOutput:
    """Adaptive damped least squares (Levenberg-Marquardt) with joint clamping and restarts.

    The orientation rows are scaled by a length (option ``length_scale``, default the
    arm's mean link length) so that radians and metres weigh alike. When the damping
    saturates or the error stops shrinking (a local minimum, typically with joints
    pinned at their limits), the iteration restarts from a seeded random q in the
    middle of the joint ranges (option ``seed``, default 0: results are deterministic).
    Stops when the Problem's tolerances are met as :func:`drake_snake.solvers.solver.finish`
    measures them or after ``problem.max_iterations`` trial steps in all; returns the
    best q seen. This baseline ignores ``problem.pipe`` and ``problem.obstacles``:
    ``finish`` reports OBSTRUCTED when the result violates them.
    """
    arm = problem.arm
    lo, hi = arm.q_lower, arm.q_upper
    opts = problem.options
    # the mean link: a module's on a SnakeArm, two joints' on a SerialChain
    modules = getattr(arm, "n_modules", max(1, arm.nq // 2))
    length_scale = arm.length / modules if opts.length_scale is None else opts.length_scale
    rng = np.random.default_rng(int(opts.seed))

    def evaluate(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        X_BT, axes, points = _kinematics(arm, q)
        e, A = _residual(problem, X_BT, _jacobian(X_BT, axes, points), length_scale)
        return e, A, float(e @ e), X_BT

    def converged(X_BT: np.ndarray) -> bool:
        pos, ori = _errors(problem, X_BT)
        return pos <= problem.tol_position and ori <= problem.tol_orientation

    q = _start(problem)
    e, A, cost, X_BT = evaluate(q)
    best_q, best_cost = q, cost
    lam = LAMBDA_INIT
    history = [cost]  # accepted costs since the last (re)start
    iterations = 0
    done = converged(X_BT)
    while not done and iterations < problem.max_iterations:
        iterations += 1
        dq = _damped_step(A, e, lam, q, lo, hi)
        q_new = np.clip(q + dq, lo, hi)
        e_new, A_new, cost_new, X_new = evaluate(q_new)
        stuck = False
        if np.isfinite(cost_new) and cost_new < cost:
            q, e, A, cost, X_BT = q_new, e_new, A_new, cost_new, X_new
            lam = max(lam * LAMBDA_DOWN, LAMBDA_MIN)
            if cost < best_cost:
                best_q, best_cost = q, cost
            done = converged(X_BT)
            history.append(cost)
            stuck = len(history) > STALL_WINDOW and cost > STALL_RATIO * history[-STALL_WINDOW]
        else:
            lam *= LAMBDA_UP
            stuck = lam > LAMBDA_MAX
        if stuck and not done:
            # a fresh seeded start in the middle of the range escapes the pinned basin;
            # jittering the best q itself (tried) mostly falls back into it
            mid = 0.5 * (lo + hi)
            q = np.clip(mid + RESTART_SPREAD * (rng.uniform(lo, hi) - mid), lo, hi)
            e, A, cost, X_BT = evaluate(q)
            lam = LAMBDA_INIT
            history = [cost]
    return MethodOutput(q=best_q, iterations=iterations)
