"""The solver API: ``solve(arm, X_BT_target, ...) -> IkResult`` over numpy arrays (no Drake).

Every method of the registry receives a validated :class:`Problem` and returns a
:class:`MethodOutput`; this module measures the errors by forward kinematics of
the returned q, decides the final :class:`Status`, and guarantees that the q it
returns is finite and within the joint limits.
"""

from __future__ import annotations

import enum
import importlib
import math
from dataclasses import dataclass, field

import numpy as np

from drake_snake.arm import SnakeArm, as_pose_matrix, check_finite_array

__all__ = [
    "METHODS",
    "MODES",
    "IkResult",
    "MethodOutput",
    "Obstacles",
    "Problem",
    "Status",
    "orientation_error",
    "solve",
]

MODES = ("position", "pointing", "pose")

#: method name -> "module:function"; modules are imported on first use, so that
#: only the ``drake_ik`` baseline pulls in Drake.
METHODS = {
    "scfabrik": "drake_snake.solvers.virtual_arm:solve_scfabrik",
    "fabrik": "drake_snake.solvers.fabrik:solve_fabrik",
    "improved": "drake_snake.solvers.pointing:solve_improved",
    "two_layer": "drake_snake.solvers.two_layer:solve_two_layer",
    "dls": "drake_snake.solvers.jacobian:solve_dls",
    "drake_ik": "drake_snake.solvers.drake_ik:solve_drake_ik_snopt",
    "drake_ik_snopt": "drake_snake.solvers.drake_ik:solve_drake_ik_snopt",
    "drake_ik_ipopt": "drake_snake.solvers.drake_ik:solve_drake_ik_ipopt",
}

#: default iteration caps per mode (each iteration is one forward + backward sweep
#: for the FABRIK family, one linearisation for DLS).
#: 0.01 deg, the paper's orientation tolerance
DEFAULT_TOL_ORIENTATION = float(np.radians(0.01))
DEFAULT_MAX_ITERATIONS = {"position": 200, "pointing": 300, "pose": 400}


class Status(enum.Enum):
    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    UNREACHABLE = "unreachable"
    OBSTRUCTED = "obstructed"


@dataclass(frozen=True)
class Obstacles:
    """Half-space constraints from nearby obstacles (e.g. SceneGraph witness points).

    Row i says: every point of link ``links[i]`` (a segment of radius
    ``link_radius``) must satisfy ``dot(normals[i], x - points[i]) >= link_radius +
    margin``; ``links[i] = -1`` (the default) binds every link. ``points`` lie on the
    obstacle surface, ``normals`` are unit vectors pointing away from the obstacle,
    both in the arm's base frame B. A segment satisfies a half-space constraint
    exactly when both its end points do, so the solvers enforce these constraints on
    the joint points. A witness pair from SceneGraph is a linearisation that holds
    near the link it was measured for: give that link's index.
    """

    points: np.ndarray
    normals: np.ndarray
    links: np.ndarray | None = None

    def __post_init__(self):
        p = check_finite_array("obstacles.points", self.points, (None, 3))
        n = check_finite_array("obstacles.normals", self.normals, (p.shape[0], 3))
        norms = np.linalg.norm(n, axis=1)
        if np.any(norms < 1e-9):
            raise ValueError("obstacles.normals must be non-zero")
        if self.links is None:
            links = np.full(p.shape[0], -1, dtype=np.int64)
        else:
            links = np.asarray(self.links)
            if links.shape != (p.shape[0],) or not np.issubdtype(links.dtype, np.integer):
                raise ValueError(
                    f"obstacles.links must be {p.shape[0]} integer link indices (-1: all)"
                )
            links = links.astype(np.int64)
            if np.any(links < -1):
                raise ValueError("obstacles.links must be >= -1")
        object.__setattr__(self, "points", p)
        object.__setattr__(self, "normals", n / norms[:, None])
        object.__setattr__(self, "links", links)

    @classmethod
    def empty(cls):
        return cls(np.zeros((0, 3)), np.zeros((0, 3)))

    def __len__(self):
        return self.points.shape[0]

    def signed_distances(self, P, radii):
        """For each link k (segment P[k], P[k+1], radius radii[k]): min over rows of
        the surface-to-link signed distance; +inf where there is no row."""
        n_links = P.shape[0] - 1
        if len(self) == 0:
            return np.full(n_links, np.inf)
        if np.any(self.links >= n_links):
            raise ValueError(f"obstacles.links names a link beyond the arm's {n_links}")
        h = (P @ self.normals.T) - np.sum(self.normals * self.points, axis=1)  # (npts, m)
        seg = np.minimum(h[:-1], h[1:])  # a segment's lowest point is an end point
        binds = (self.links[None, :] < 0) | (self.links[None, :] == np.arange(n_links)[:, None])
        seg = np.where(binds, seg, np.inf)
        return np.min(seg, axis=1) - radii


@dataclass(frozen=True)
class Problem:
    """A validated IK problem handed to a method implementation."""

    arm: SnakeArm
    X_BT: np.ndarray  # (4, 4) target; in position mode only the translation matters
    mode: str
    q0: np.ndarray  # (nq,), within limits
    tol_position: float
    tol_orientation: float
    max_iterations: int
    pipe: object = None
    clearance_margin: float = 0.0
    obstacles: Obstacles | None = None
    options: dict = field(default_factory=dict)

    @property
    def p_target(self):
        return self.X_BT[:3, 3]


@dataclass(frozen=True)
class MethodOutput:
    """What a method returns: its best q, the iterations used, and optionally a status
    it knows better than the error check (UNREACHABLE, OBSTRUCTED)."""

    q: np.ndarray
    iterations: int
    status: Status | None = None
    #: the exact clearance of q, when the method already measured it with the same
    #: Pipe/Obstacles (saves finish() a second measurement); None otherwise
    clearance: float | None = None


@dataclass(frozen=True)
class IkResult:
    """The outcome of :func:`solve`. Errors are measured by ``arm.fk(q)``.

    ``orientation_error`` is 0 in position mode, the angle between the tool x axis
    and the target's in pointing mode, and the angle of the full rotation error in
    pose mode (radians). ``clearance`` is the minimum pipe/obstacle clearance over
    the constrained links (m), +inf when there is no pipe or obstacle. ``q_raw`` is
    the method's own q before the final clip into the joint limits (``q`` is that
    clip), so that a method's respect of the limits can be checked.
    """

    q: np.ndarray
    status: Status
    position_error: float
    orientation_error: float
    iterations: int
    mode: str
    method: str
    within_limits: bool
    clearance: float = float("inf")
    q_raw: np.ndarray | None = None

    @property
    def success(self):
        return self.status is Status.CONVERGED and self.within_limits


def orientation_error(mode, R_actual, R_target):
    """Orientation error (rad) for a mode: 0, pointing-axis angle, or full rotation angle."""
    if mode == "position":
        return 0.0
    if mode == "pointing":
        (a0, a1, a2), (b0, b1, b2) = R_actual[:, 0].tolist(), R_target[:, 0].tolist()
        c = a0 * b0 + a1 * b1 + a2 * b2
        s = math.sqrt(
            (a1 * b2 - a2 * b1) ** 2 + (a2 * b0 - a0 * b2) ** 2 + (a0 * b1 - a1 * b0) ** 2
        )
        return math.atan2(s, c)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (R_actual.T @ R_target).tolist()
    # the angle from both the trace and the skew part: accurate near 0 and near pi
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    s = 0.5 * math.sqrt((r21 - r12) ** 2 + (r02 - r20) ** 2 + (r10 - r01) ** 2)
    return math.atan2(s, c)


def _target_matrix(mode, X_BT_target):
    if mode == "position":
        if hasattr(X_BT_target, "GetAsMatrix4"):
            X_BT_target = X_BT_target.GetAsMatrix4()
        arr = np.asarray(X_BT_target, dtype=float) if not isinstance(X_BT_target, str) else None
        if arr is not None and arr.shape == (3,):
            p = check_finite_array("X_BT_target", arr, (3,))
            X = np.eye(4)
            X[:3, 3] = p
            return X
        if arr is not None and arr.shape == (4, 4):
            # only the translation matters; the rotation need not be orthonormal
            p = check_finite_array("X_BT_target", arr, (4, 4))[:3, 3]
            X = np.eye(4)
            X[:3, 3] = p
            return X
        raise ValueError(
            "X_BT_target must be a 3-vector, a 4x4 matrix or a RigidTransform in position mode"
        )
    if mode == "pointing":
        # the roll is free: accept any 4x4 with a non-zero x axis, re-orthonormalise
        if hasattr(X_BT_target, "GetAsMatrix4"):
            X_BT_target = X_BT_target.GetAsMatrix4()
        X = check_finite_array("X_BT_target", X_BT_target, (4, 4)).copy()
        x = X[:3, 0]
        nx = np.linalg.norm(x)
        if nx < 1e-9:
            raise ValueError("X_BT_target pointing axis (rotation column 0) is zero")
        X[:3, :3] = _frame_from_x(x / nx, X[:3, 1])
        return as_pose_matrix("X_BT_target", X)
    return as_pose_matrix("X_BT_target", X_BT_target)


def _frame_from_x(x, y_hint):
    """A right-handed frame whose x axis is x, with y as close to y_hint as possible."""
    y = y_hint - np.dot(y_hint, x) * x
    if np.linalg.norm(y) < 1e-9:
        trial = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
        y = trial - np.dot(trial, x) * x
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


_LOADED = {}


def _load_method(method):
    fn = _LOADED.get(method)
    if fn is None:
        if method not in METHODS:
            raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
        module_name, fn_name = METHODS[method].split(":")
        fn = _LOADED[method] = getattr(importlib.import_module(module_name), fn_name)
    return fn


def measured_clearance(problem, q):
    """Exact minimum clearance (m) of q's constrained links to the problem's pipe and
    obstacles; +inf without either."""
    if problem.pipe is None and (problem.obstacles is None or not len(problem.obstacles)):
        return float("inf")
    P = problem.arm.joint_points(q)
    radii = problem.arm.link_radii
    c = float("inf")
    if problem.pipe is not None:
        c = float(problem.pipe.clearance_of_points(P, radii)[1])
    if problem.obstacles is not None and len(problem.obstacles):
        c = min(c, float(np.min(problem.obstacles.signed_distances(P, radii))))
    return c


def solve(
    arm,
    X_BT_target,
    mode="pose",
    q0=None,
    method="scfabrik",
    tol_position=1e-5,
    tol_orientation=DEFAULT_TOL_ORIENTATION,
    max_iterations=None,
    pipe=None,
    clearance_margin=0.0,
    obstacles=None,
    **options,
):
    """Solve the inverse kinematics of ``arm`` for a tool target in the base frame.

    ``mode``: "position" (tip point), "pointing" (+ tool x axis) or "pose" (+ roll).
    ``q0=None`` starts from the straight arm. ``pipe`` (a :class:`drake_snake.Pipe`)
    and ``obstacles`` (an :class:`Obstacles` or an (points, normals) pair) are
    constraints on the links, with ``clearance_margin`` metres to spare.
    Returns an :class:`IkResult`; bad input is a ValueError.
    """
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    fn = _load_method(method)
    X = _target_matrix(mode, X_BT_target)
    if q0 is None:
        q0 = np.zeros(arm.nq)
    q0 = arm.clip(arm.check_q(q0, "q0"))
    for name, value in (("tol_position", tol_position), ("tol_orientation", tol_orientation)):
        if not np.isfinite(value) or value <= 0.0:
            raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    if max_iterations is None:
        max_iterations = DEFAULT_MAX_ITERATIONS[mode]
    if (
        isinstance(max_iterations, bool)
        or int(max_iterations) != max_iterations
        or max_iterations < 1
    ):
        raise ValueError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    if not np.isfinite(clearance_margin) or clearance_margin < 0.0:
        raise ValueError(f"clearance_margin must be finite and >= 0, got {clearance_margin!r}")
    if obstacles is not None and not isinstance(obstacles, Obstacles):
        try:
            points, normals = obstacles
        except (TypeError, ValueError):
            raise ValueError("obstacles must be an Obstacles or a (points, normals) pair") from None
        obstacles = Obstacles(points, normals)
    if obstacles is not None and len(obstacles) and np.max(obstacles.links) >= arm.n_modules:
        raise ValueError(f"obstacles.links must name links 0..{arm.n_modules - 1} (or -1)")
    if pipe is not None:
        pipe.check_arm(arm, clearance_margin)
    problem = Problem(
        arm=arm,
        X_BT=X,
        mode=mode,
        q0=q0,
        tol_position=float(tol_position),
        tol_orientation=float(tol_orientation),
        max_iterations=int(max_iterations),
        pipe=pipe,
        clearance_margin=float(clearance_margin),
        obstacles=obstacles,
        options=dict(options),
    )
    out = fn(problem)
    return finish(problem, out, method)


def finish(problem, out, method):
    """Measure a method's output by FK and decide its status (shared by all methods)."""
    arm = problem.arm
    q = np.asarray(out.q, dtype=float).reshape(-1)
    if q.shape != (arm.nq,) or not np.all(np.isfinite(q)):
        # a method must never hand back NaN; fall back to the start rather than leak it
        q = problem.q0.copy()
    # round-off can leave a method a hair outside; the q returned is the clipped one
    q_in = q
    q = np.clip(q, arm.q_lower, arm.q_upper)
    unclipped = bool(np.array_equal(q, q_in))
    within = True  # by the clip above: the q returned is always within the limits
    X = arm.fk(q)
    dx, dy, dz = (X[:3, 3] - problem.p_target).tolist()
    pos_err = math.sqrt(dx * dx + dy * dy + dz * dz)
    ori_err = orientation_error(problem.mode, X[:3, :3], problem.X_BT[:3, :3])
    clearance = out.clearance
    if clearance is None or not unclipped:
        clearance = measured_clearance(problem, q)
    met = pos_err <= problem.tol_position and ori_err <= problem.tol_orientation
    clear = clearance >= problem.clearance_margin - 1e-9
    if met and clear:
        status = Status.CONVERGED
    elif out.status in (Status.UNREACHABLE, Status.OBSTRUCTED):
        status = out.status
    elif met and not clear:
        status = Status.OBSTRUCTED
    elif np.linalg.norm(problem.p_target) > arm.length:
        status = Status.UNREACHABLE
    else:
        status = Status.MAX_ITERATIONS
    return IkResult(
        q=q,
        status=status,
        position_error=pos_err,
        orientation_error=ori_err,
        iterations=int(out.iterations),
        mode=problem.mode,
        method=method,
        within_limits=within,
        clearance=clearance,
        q_raw=q_in.copy(),
    )
