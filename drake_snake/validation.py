"""Argument validation shared by the arm models and the solvers (no Drake, no kernels)."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = [
    "JointSpace",
    "as_pose_matrix",
    "check_angle",
    "check_feed_range",
    "check_finite_array",
    "finite_scalar",
    "is_real",
]

_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_I3 = np.eye(3)


def check_finite_array(name: str, value: Any, shape: tuple | None = None) -> np.ndarray:
    """Return ``value`` as a float array, raising ValueError naming ``name`` on bad input."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        arr = value
    else:
        try:
            is_complex = np.iscomplexobj(value)
        except (TypeError, ValueError):
            is_complex = False  # not array-like at all: the conversion below names it
        if is_complex:
            raise ValueError(f"{name} must be real, got complex values")
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name} must be numeric: {exc}") from None
    if shape is not None:
        if arr.ndim != len(shape) or any(
            s is not None and a != s for a, s in zip(arr.shape, shape, strict=True)
        ):
            dims = ["N" if s is None else str(s) for s in shape]
            want = "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"
            raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    # a finite sum means every entry is finite (NaN and inf propagate); only when it is
    # not is the exact, slower test needed (a sum can overflow on huge finite values)
    if not math.isfinite(float(arr.sum())) and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def _det3(R: np.ndarray) -> float:
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def finite_scalar(name: str, value: Any) -> float:
    """``value`` as a finite float, raising ValueError naming ``name`` otherwise."""
    if isinstance(value, (bool, str, bytes)):
        # float("0.14") would pass: a number given as text is a mistake upstream
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def as_pose_matrix(name: str, X: Any, tol: float = 1e-6) -> np.ndarray:
    """A 4x4 homogeneous matrix from a 4x4 array or a pydrake RigidTransform, validated."""
    if hasattr(X, "GetAsMatrix4"):
        X = X.GetAsMatrix4()
    X = check_finite_array(name, X, (4, 4))
    R = X[:3, :3]
    if np.max(np.abs(X[3] - _LAST_ROW)) > tol:
        raise ValueError(f"{name} last row must be [0, 0, 0, 1]")
    if np.max(np.abs(R.T @ R - _I3)) > tol or _det3(R) < 0.0:
        raise ValueError(f"{name} rotation is not orthonormal (tolerance {tol})")
    return X.copy()


def check_feed_range(value: Any) -> tuple[float, float]:
    """A base feed's (lo, hi) in m as floats; ValueError unless a finite pair, lo <= hi."""
    arr = check_finite_array("feed_range", value)
    if arr.shape != (2,):
        raise ValueError(f"feed_range must be a (lo, hi) pair or None, got shape {arr.shape}")
    if arr[0] > arr[1]:
        raise ValueError(f"feed_range lo must not exceed hi, got {tuple(arr.tolist())}")
    return (float(arr[0]), float(arr[1]))


class JointSpace:
    """What every arm model shares: its joint limits, base pose and base feed, and the
    checks of q and the feed against them (``_lo``, ``_hi``, ``_X_WB``, ``_feed_range``
    and ``nq`` are the model's)."""

    _lo: np.ndarray
    _hi: np.ndarray
    _X_WB: np.ndarray
    _feed_range: tuple[float, float] | None

    @property
    def nq(self) -> int:
        raise NotImplementedError

    @property
    def q_lower(self) -> np.ndarray:
        return self._lo

    @property
    def q_upper(self) -> np.ndarray:
        return self._hi

    @property
    def X_WB(self) -> np.ndarray:
        return self._X_WB

    @property
    def feed_range(self) -> tuple[float, float] | None:
        """(lo, hi) of the base feed (m), or None for a fixed base."""
        return self._feed_range

    @property
    def has_feed(self) -> bool:
        return self._feed_range is not None

    def _limits_text(self) -> str:
        """ "q in [lo, hi] deg" and the feed range, for the models' reprs."""
        feed = (
            ""
            if self._feed_range is None
            else ", feed in [{:.4g}, {:.4g}] m".format(*self._feed_range)
        )
        lo, hi = np.degrees(self._lo.min()), np.degrees(self._hi.max())
        return f"q in [{lo:.4g}, {hi:.4g}] deg{feed}"

    def check_q(self, q: Any, name: str = "q") -> np.ndarray:
        """Return q as a float array of shape (nq,), raising ValueError otherwise."""
        return check_finite_array(name, q, (self.nq,))

    def check_feed(self, feed: float, name: str = "feed") -> float:
        """Return the feed as a float; ValueError unless finite (and 0 for a fixed base).

        A feed outside ``feed_range`` is accepted, as q outside the limits is by ``fk``.
        """
        f = finite_scalar(name, feed)
        if self._feed_range is None and f != 0.0:
            raise ValueError(f"{name} must be 0 for an arm without a feed, got {feed!r}")
        return f

    def within_limits(self, q: Any, tol: float = 0.0) -> bool:
        """True when every joint is within [q_lower - tol, q_upper + tol]."""
        q = self.check_q(q)
        return bool(np.all(q >= self._lo - tol) and np.all(q <= self._hi + tol))

    def clip(self, q: Any) -> np.ndarray:
        """q clipped into the joint limits."""
        return np.clip(self.check_q(q), self._lo, self._hi)


def is_real(value: Any) -> bool:
    """A real number (numpy scalars too), not a bool or a string."""
    return not isinstance(value, bool) and isinstance(value, numbers.Real)


def _radians_hint(name: str, value: float, deg_field: bool) -> str:
    """The hint for an angle that reads like degrees."""
    hint = f"{name} is in radians: did you mean {value:g} deg = {math.radians(value):.3g}?"
    return hint + (f" (or give {name}_deg: {value:g})" if deg_field else "")


def check_angle(
    name: str, value: Any, upper: float, lower: float | None = None, deg_field: bool = True
) -> float:
    """``value`` as a float in [lower, upper] rad (lower defaults to -upper); out of
    range, a ValueError naming ``name`` and, when the value reads as degrees, the
    radians it would be (and, with ``deg_field``, the scenario's ``<name>_deg``)."""
    v = finite_scalar(name, value)
    lo = -upper if lower is None else lower
    if lo <= v <= upper:
        return v
    in_range = lo <= math.radians(v) <= upper
    hint = _radians_hint(name, v, deg_field) if in_range else ""
    raise ValueError(
        f"{name} must lie in [{lo:.6g}, {upper:.6g}] rad, got {v!r}" + (f"; {hint}" if hint else "")
    )
