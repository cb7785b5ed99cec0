"""The winding of paper §3.2 (Eq. 2-5, Figs. 5-7) on a :class:`SnakeArm`: the virtual arm,
the prism around it, the real arm wound on the prism, and the roll that is still missing.

SCFABRIK gets the tool's roll this way (one of its attempts, Alg. 3): the virtual arm,
whose links are the real links shortened by their chords (Eq. 4), is solved for the
tool point and pointing; the real arm is wound around a prism of radius R about it
(joint i at angle i theta / n, Eq. 5; the ends tapered onto the axis, so the real arm
keeps the virtual arm's tip and last link); the winding angle theta turns the end roll,
and the search drives theta by the roll still missing (Eq. 2-3). These functions run
the solver's own compiled kernels (:mod:`drake_snake.solvers.virtual_arm`) on an arm
and a target, for plotting and inspection; :func:`drake_snake.solve` uses them inside.
No Drake import; SI units, the base frame B.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drake_snake.arm import SnakeArm, check_finite_array, finite_scalar
from drake_snake.solvers import virtual_arm as _va
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.kinematics import as_c, bend_straight, chain_frames

__all__ = [
    "WINDING_MAX",
    "WINDING_RADIUS",
    "WINDING_STEP",
    "Winding",
    "WindingSearch",
    "roll_about_x",
    "search",
    "wind",
]

#: the solver's winding search: theta step and range (rad), prism radius in free space (m)
WINDING_STEP = _va.WINDING_STEP
WINDING_MAX = _va.WINDING_MAX
WINDING_RADIUS = _va.WINDING_RADIUS


@dataclass(frozen=True)
class Winding:
    """One evaluation of Alg. 3 at a winding angle (§3.2): the pieces of Figs. 5-7.

    ``q`` is the wound real arm, an exact configuration within the joint limits (its tip
    is near the target, not on it: the solver refines it afterwards); ``roll_error`` the
    signed roll (rad) about the tool x axis still missing at ``q``. ``virtual_points``
    (n + 1, 3) are the virtual arm's joint points, ``virtual_lengths`` (n,) its links
    (Eq. 4) and ``q_virtual`` its joint angles (the warm start of the next evaluation);
    ``wound_points`` (n + 1, 3) the real joints on the prism (Eq. 5, Figs. 5-6) before
    the joints that no longer fit are merged (Fig. 7)."""

    theta: float
    radius: float
    roll_error: float
    q: np.ndarray
    q_virtual: np.ndarray
    virtual_points: np.ndarray
    virtual_lengths: np.ndarray
    wound_points: np.ndarray


@dataclass(frozen=True)
class WindingSearch:
    """What the solver's winding search found (Eq. 2-3): the winding angle ``theta`` of
    least ``|roll_error|`` (rad) over ``evaluations`` evaluations, and its wound arm
    ``q``; ``found`` is False when no evaluation gave a finite roll error."""

    found: bool
    theta: float
    roll_error: float
    evaluations: int
    q: np.ndarray


def _arrays(arm: Any, X_BT: Any) -> tuple[np.ndarray, ...]:
    if not isinstance(arm, SnakeArm):
        raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
    if arm.has_feed:
        raise ValueError("the winding is for an arm with a fixed base (no feed_range)")
    if hasattr(X_BT, "GetAsMatrix4"):
        X_BT = X_BT.GetAsMatrix4()
    X = check_finite_array("X_BT", X_BT, (4, 4))
    R = X[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0.0:
        raise ValueError("X_BT's rotation must be orthonormal and proper")
    a = as_c(arm.link_lengths)
    lo, hi = as_c(arm.q_lower), as_c(arm.q_upper)
    return a, lo, hi, as_c(X[:3, 3]), as_c(R)


def _radius(radius: Any) -> float:
    r = finite_scalar("radius", radius)
    if not r > 0.0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    return r


def wind(
    arm: SnakeArm,
    X_BT: Any,
    theta: float,
    radius: float = WINDING_RADIUS,
    q_virtual: Any = None,
) -> Winding:
    """One evaluation of Alg. 3 (§3.2, Eq. 4-5, Figs. 5-7) at winding angle ``theta``
    (rad) about a prism of ``radius`` (m), the virtual arm warm-started from
    ``q_virtual`` (None: the straight arm, slightly bent); free space."""
    a, lo, hi, p_t, R_t = _arrays(arm, X_BT)
    theta = finite_scalar("theta", theta)
    radius = _radius(radius)
    if q_virtual is None:
        qv = bend_straight(np.zeros(arm.nq), lo, hi)
    else:
        qv = as_c(check_finite_array("q_virtual", q_virtual, (arm.nq,)))
    q = np.empty(arm.nq)
    cons = pack_constraints(arm)
    roll = _va.wind(theta, radius, qv, a, lo, hi, p_t, R_t, cons, q, _va.VIRTUAL_ITERATIONS)
    n = arm.n_modules
    rho, phi, a_virtual = np.empty(n + 1), np.empty(n + 1), np.empty(n)
    _va.winding_profile(a, radius, theta, rho, phi, a_virtual)
    V, F = np.empty((n + 1, 3)), np.empty((n, 3, 3))
    chain_frames(qv, a_virtual, V, F)
    N = np.empty((n + 1, 3))
    _va.wound_points(V, F, rho, phi, N)
    return Winding(theta, radius, float(roll), q, qv, V, a_virtual, N)


def search(
    arm: SnakeArm,
    X_BT: Any,
    radius: float = WINDING_RADIUS,
    step: float = WINDING_STEP,
    max_angle: float = WINDING_MAX,
) -> WindingSearch:
    """The solver's winding search (§3.2, Eq. 2-3) from the straight arm: theta walked
    out from 0 by ``step`` in both directions up to ``max_angle`` (rad) until the roll
    error changes sign, the bracket closed by regula falsi; free space."""
    a, lo, hi, p_t, R_t = _arrays(arm, X_BT)
    radius = _radius(radius)
    step = finite_scalar("step", step)
    max_angle = finite_scalar("max_angle", max_angle)
    if not step > 0.0 or not max_angle >= 0.0 or max_angle / step > 1e4:
        raise ValueError(
            f"step must be positive and max_angle in [0, 1e4 step], got {step!r}, {max_angle!r}"
        )
    q = np.empty(arm.nq)
    q_start = bend_straight(np.zeros(arm.nq), lo, hi)
    cons = pack_constraints(arm)
    found, theta, err, evals = _va.winding_search(
        step, max_angle, radius, q_start, a, lo, hi, p_t, R_t, cons, q
    )
    return WindingSearch(bool(found), float(theta), float(err), int(evals), q)


def roll_about_x(R: Any, R_target: Any) -> float:
    """The signed roll (rad) about the tool x axis that turns R's y axis into R_target's
    (what :attr:`Winding.roll_error` measures), computed in numpy."""
    R = check_finite_array("R", R, (3, 3))
    R_t = check_finite_array("R_target", R_target, (3, 3))
    return math.atan2(float(R_t[:, 1] @ R[:, 2]), float(R_t[:, 1] @ R[:, 1]))
