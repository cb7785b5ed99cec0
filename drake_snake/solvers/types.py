"""The problem and result types of every solver (§2.1 task modes, §4.2 obstacles)."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from drake_snake.arm import SnakeArm, check_finite_array
from drake_snake.solvers.kinematics import as_c, bend_straight

if TYPE_CHECKING:
    from drake_snake.pipe import Pipe

__all__ = ["MODES", "IkResult", "MethodOutput", "Obstacles", "Problem", "Status"]

#: the task modes: the tip point; + the tool x axis (pointing); + the roll about it
MODES = ("position", "pointing", "pose")
#: 0.01 mm and 0.01 deg, the paper's tolerances
DEFAULT_TOL_POSITION = 1e-5
DEFAULT_TOL_ORIENTATION = float(np.radians(0.01))
#: default iteration caps per mode (each iteration is one forward + backward sweep
#: for the FABRIK family, one linearisation for DLS)
DEFAULT_MAX_ITERATIONS = {"position": 200, "pointing": 300, "pose": 400}


class Status(enum.Enum):
    """How a solve ended (ARCHITECTURE.md, "Statuses")."""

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

    def __post_init__(self) -> None:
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
    def empty(cls) -> Obstacles:
        return cls(np.zeros((0, 3)), np.zeros((0, 3)))

    def __len__(self) -> int:
        return self.points.shape[0]

    def signed_distances(self, P: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """For each link k (segment P[k], P[k+1], radius radii[k]): min over rows of
        the surface-to-link signed distance; +inf where there is no row."""
        n_links = P.shape[0] - 1
        if len(self) == 0:
            return np.full(n_links, np.inf)
        if np.any(self.links >= n_links):
            raise ValueError(f"obstacles.links names a link beyond the arm's {n_links}")
        h = (P @ self.normals.T) - np.sum(self.normals * self.points, axis=1)  # (npts, m)
        seg = np.minimum(h[:-1], h[1:])  # a segment's lowest point is an end point
        links = cast(np.ndarray, self.links)  # an array after __post_init__
        binds = (links[None, :] < 0) | (links[None, :] == np.arange(n_links)[:, None])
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
    pipe: Pipe | None = None
    clearance_margin: float = 0.0
    obstacles: Obstacles | None = None
    options: Any = None  # the method's options dataclass (options.py)
    #: the packed constraint arrays of the kernels (constraints.pack_constraints)
    cons: tuple = ()

    @property
    def p_target(self) -> np.ndarray:
        return self.X_BT[:3, 3]

    def kernel_args(self) -> tuple:
        """The plain arrays the FABRIK-family kernels take: (q start, link lengths,
        q_lower, q_upper, target point, target rotation, constraints)."""
        arm = self.arm
        lo, hi = as_c(arm.q_lower), as_c(arm.q_upper)
        return (
            bend_straight(as_c(self.q0), lo, hi),
            as_c(arm.link_lengths),
            lo,
            hi,
            as_c(self.p_target),
            as_c(self.X_BT[:3, :3]),
            self.cons,
        )

    def reach_status(self) -> Status | None:
        """UNREACHABLE when the target lies beyond the stretched arm."""
        if np.linalg.norm(self.p_target) > self.arm.length:
            return Status.UNREACHABLE
        return None


@dataclass(frozen=True)
class MethodOutput:
    """What a method returns: its best q, the iterations used, and optionally a status
    it knows better than the error check (UNREACHABLE, OBSTRUCTED)."""

    q: np.ndarray
    iterations: int
    status: Status | None = None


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
    clearance: float = float("inf")
    q_raw: np.ndarray | None = None

    @property
    def success(self) -> bool:
        """Converged: within both tolerances (and clear of the pipe and obstacles)."""
        return self.status is Status.CONVERGED
