"""The options of each solver method: frozen dataclasses, fields documented, defaults here.

An unknown or misspelt option is a ValueError naming it (:func:`options_for`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

__all__ = [
    "DlsOptions",
    "DrakeIkLeanOptions",
    "DrakeIkOptions",
    "FabrikOptions",
    "ImprovedOptions",
    "ScfabrikOptions",
    "MethodOptions",
    "TwoLayerOptions",
    "options_for",
]

#: the Drake IK formulations (see solvers/baselines/drake_ik.py): "constraint",
#: "cost", "points", and "a+b" (a, then b warm-started from a's result)
DRAKE_IK_FORMULATIONS = ("constraint", "cost", "points", "cost+points", "cost+constraint")


def _is_number(v: object) -> bool:
    return not isinstance(v, bool) and isinstance(v, numbers.Real)


@dataclass(frozen=True)
class ScfabrikOptions:
    """Options of SCFABRIK (Alg. 3).

    ``local_only``: only the local refinement from q0, no global attempts (the first
    try of a tracking step, Alg. 4). ``prefer_continuity``: when warm-started, try
    every attempt and keep the converged configuration nearest q0 (a tracking step's
    last resort). ``winding``: False leaves out the pose attempt that winds the arm
    around its virtual arm (§3.2), to measure what it contributes.
    """

    local_only: bool = False
    prefer_continuity: bool = False
    winding: bool = True

    #: the method has a warm local step (Alg. 4 tracks with it)
    has_local_step: ClassVar[bool] = True

    def __post_init__(self) -> None:
        for name in ("local_only", "prefer_continuity", "winding"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")

    def local_step(self) -> ScfabrikOptions:
        """The options of a tracking step's local try."""
        return dataclasses.replace(self, local_only=True, prefer_continuity=False)

    def continuity_step(self) -> ScfabrikOptions:
        """The options of a tracking step's last resort."""
        return dataclasses.replace(self, local_only=False, prefer_continuity=True)


@dataclass(frozen=True)
class ImprovedOptions:
    """The paper's geometric iteration alone (Alg. 1/2 with §4.1 limits); no options."""

    has_local_step: ClassVar[bool] = False


@dataclass(frozen=True)
class FabrikOptions:
    """Traditional FABRIK (§2.2); no options."""

    has_local_step: ClassVar[bool] = False


@dataclass(frozen=True)
class TwoLayerOptions:
    """The two-layer FABRIK of §2.3; no options."""

    has_local_step: ClassVar[bool] = False


@dataclass(frozen=True)
class DlsOptions:
    """Damped least squares. ``length_scale`` (m): weight of the orientation rows, None
    for the arm's mean link length; ``seed``: of the restarts' random starts."""

    length_scale: float | None = None
    seed: int = 0

    has_local_step: ClassVar[bool] = False

    def __post_init__(self) -> None:
        ls = self.length_scale
        if ls is not None and (not _is_number(ls) or not math.isfinite(ls) or ls <= 0.0):
            raise ValueError(f"length_scale must be a positive finite number, got {ls!r}")
        s = self.seed
        if isinstance(s, bool) or not hasattr(s, "__index__") or int(s) < 0:
            raise ValueError(f"seed must be a non-negative integer, got {s!r}")


@dataclass(frozen=True)
class DrakeIkOptions:
    """Drake InverseKinematics. ``formulation``: one of DRAKE_IK_FORMULATIONS;
    ``regularization`` / ``presolve_regularization`` (1/rad^2): weights of the pull
    toward q0 in the last and the earlier phases; ``solver_options``: a dict of SNOPT or
    IPOPT options (over the defaults in baselines/drake_ik.py)."""

    formulation: str = "cost+points"
    regularization: float = 1e-3
    presolve_regularization: float = 1e2
    solver_options: Mapping[str, Any] = field(default_factory=dict)

    has_local_step: ClassVar[bool] = False

    def __post_init__(self) -> None:
        if self.formulation not in DRAKE_IK_FORMULATIONS:
            raise ValueError(
                f"formulation must be one of {DRAKE_IK_FORMULATIONS}, got {self.formulation!r}"
            )
        for name in ("regularization", "presolve_regularization"):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v) or v < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not isinstance(self.solver_options, Mapping):
            raise ValueError(
                f"solver_options must be a dict, got {type(self.solver_options).__name__}"
            )


@dataclass(frozen=True)
class DrakeIkLeanOptions:
    """Drake InverseKinematics + SNOPT, the program built once (baselines/drake_ik_lean.py).
    ``major_step_limit``: SNOPT's "Major step limit" (its default, 2, lets the first
    quasi-Newton step jump into a corner of the joint box); ``major_feasibility_tolerance``:
    SNOPT's "Major feasibility tolerance" (the orientation constraint bounds a trace,
    quadratic in the angle, so its default 1e-6 would accept ~0.06 deg)."""

    major_step_limit: float = 0.2
    major_feasibility_tolerance: float = 1e-9

    has_local_step: ClassVar[bool] = False

    def __post_init__(self) -> None:
        for name in ("major_step_limit", "major_feasibility_tolerance"):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v) or v <= 0.0:
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")


#: the options object of any method
MethodOptions = (
    ScfabrikOptions
    | ImprovedOptions
    | FabrikOptions
    | TwoLayerOptions
    | DlsOptions
    | DrakeIkOptions
    | DrakeIkLeanOptions
)

#: method name -> its options class
OPTIONS: dict[str, type[MethodOptions]] = {
    "scfabrik": ScfabrikOptions,
    "improved": ImprovedOptions,
    "fabrik": FabrikOptions,
    "two_layer": TwoLayerOptions,
    "dls": DlsOptions,
    "drake_ik_snopt": DrakeIkOptions,
    "drake_ik_ipopt": DrakeIkOptions,
    "drake_ik_lean": DrakeIkLeanOptions,
}


def options_for(method: str, options: MethodOptions | None = None, **kwargs: Any) -> MethodOptions:
    """The validated options object of ``method``: ``options`` (an instance of the
    method's class, or None for the defaults) with ``kwargs`` replaced; an unknown
    keyword is a ValueError naming it."""
    cls = OPTIONS[method]
    if options is None:
        options = cls()
    elif not isinstance(options, cls):
        raise ValueError(
            f"options must be a {cls.__name__} for method {method!r}, got {type(options).__name__}"
        )
    if kwargs:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            have = ", ".join(sorted(known)) or "none"
            raise ValueError(
                f"unknown option {unknown[0]!r} for method {method!r} (its options: {have})"
            )
        options = dataclasses.replace(options, **kwargs)
    return options
