"""The obstacle gauntlet (§4.2, obstacle half-spaces): helix-like targets with one wall
through the bulge of the free answer, each case certified feasible independently.

numpy only. :func:`family` draws the cases (the paper arm's FK of q = [a, b] per module,
a uniform in [0.1, 0.4], b in [-0.4, 0.4]; one half-space whose plane passes through the
free answer's bulge, the point of its body farthest from the base-tip chord, at a
fraction in [0.4, 0.8] of that height, facing the chord; margins uniform in [2, 6] mm);
``benchmarks/obstacle_certify.py`` certifies them with Drake IK + SNOPT (the plane as
constraints on the sampled body) and writes :data:`CERTIFIED_PATH`, which
:func:`load_certified` reads; :func:`evaluate` solves the certified cases at their
margin and at the margin + :data:`NUDGE`, judged by :func:`sampled_clearance` (dense
sampling of the body by the arm's FK, not the solver's own measure).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.solvers import Obstacles, orientation_error
from drake_snake.solvers.types import DEFAULT_TOL_ORIENTATION, DEFAULT_TOL_POSITION, MODES

__all__ = [
    "CERTIFIED_PATH",
    "DEFAULT_COUNT",
    "DEFAULT_SEED",
    "NUDGE",
    "certified_cases",
    "evaluate",
    "family",
    "load_certified",
    "sampled_clearance",
    "summarise",
]

DEFAULT_SEED = 0
DEFAULT_COUNT = 120
#: the margin change (m) under which a status must not flip
NUDGE = 1e-6
CERTIFIED_PATH = Path(__file__).with_name("data") / "obstacle_gauntlet.npz"


def family(arm: SnakeArm, mode: str, count: int = DEFAULT_COUNT, seed: int = DEFAULT_SEED):
    """The family's cases for ``mode``: yields (X_BT (4, 4), plane point (3,), plane
    normal (3,), margin, q_gen) per case, q_gen = [a, b] per module (the configuration
    the target is the FK of). The wall is placed on ``mode``'s own free answer
    (SCFABRIK without the wall), so the cases differ between modes."""
    from drake_snake.solvers.solver import solve

    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a, b = rng.uniform(0.1, 0.4), rng.uniform(-0.4, 0.4)
        frac, margin = rng.uniform(0.4, 0.8), rng.uniform(0.002, 0.006)
        q_gen = np.tile([a, b], arm.n_modules)
        X = arm.fk(q_gen)
        P = arm.joint_points(solve(arm, X, mode=mode).q)
        chord = P[-1] / np.linalg.norm(P[-1])
        side = P - np.outer(P @ chord, chord)
        k = int(np.argmax(np.linalg.norm(side, axis=1)))
        d = side[k] / np.linalg.norm(side[k])
        yield X, frac * float(side[k] @ d) * d, -d, float(margin), q_gen


def sampled_clearance(arm: SnakeArm, q: Any, point: Any, normal: Any, samples: int = 16) -> float:
    """The clearance (m) of configuration q to the half-space wall through ``point`` with
    outward unit ``normal``: the least signed distance of ``samples`` points along every
    link (the body polyline by the arm's FK) minus that link's radius."""
    P = arm.joint_points(np.asarray(q, float))
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    t = np.linspace(0.0, 1.0, samples)
    worst = math.inf
    for k in range(len(P) - 1):
        S = P[k] + np.outer(t, P[k + 1] - P[k])
        worst = min(worst, float(np.min((S - point) @ n)) - float(arm.link_radii[k]))
    return worst


def load_certified(path: str | Path | None = None) -> dict[str, Any]:
    """The certified obstacle gauntlet: a dict with ``arm`` (the paper arm), ``seed``,
    ``count``, ``extra`` (how much tighter than the margin the certifier posed the wall,
    m) and per mode a dict of arrays over the family's cases: ``X`` (n, 4, 4),
    ``point`` (n, 3), ``normal`` (n, 3), ``margin`` (n,), ``feasible`` (n,) bool (a
    configuration meeting the target to the default tolerances and clear of the wall
    by the margin + ``extra`` was found), ``q`` (n, nq; the certifier's configuration,
    NaN where none)."""
    path = CERTIFIED_PATH if path is None else Path(path)
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    out: dict[str, Any] = {
        "arm": SnakeArm.paper(),
        "seed": int(data["seed"]),
        "count": int(data["count"]),
        "extra": float(data["extra"]),
    }
    for mode in MODES:
        out[mode] = {
            k: data[f"{mode}_{k}"] for k in ("X", "point", "normal", "margin", "feasible", "q")
        }
        out[mode]["feasible"] = out[mode]["feasible"].astype(bool)
    return out


def certified_cases(certified: dict[str, Any], mode: str, count: int | None = None) -> np.ndarray:
    """Indices of the certified cases of ``mode`` (the first ``count`` of them)."""
    idx = np.nonzero(certified[mode]["feasible"])[0]
    return idx if count is None else idx[:count]


def evaluate(
    certified: dict[str, Any], mode: str, count: int | None = None, **solve_options: Any
) -> list[dict[str, Any]]:
    """SCFABRIK (``drake_snake.solve``; ``solve_options`` passed on) on the certified
    cases of ``mode`` (the first ``count``), each at its margin and at the margin +
    :data:`NUDGE`: one dict per case with ``index``, ``status``, ``nudged_status``,
    ``solved_clear`` (CONVERGED, the arm's FK within the default tolerances and
    :func:`sampled_clearance` at least the margin), ``clearance`` (sampled),
    ``iterations``, ``seconds`` (the solve at the margin)."""
    from drake_snake.solvers.solver import solve

    arm = certified["arm"]
    data = certified[mode]
    rows = []
    for i in certified_cases(certified, mode, count):
        X, point, normal, margin = (
            data["X"][i],
            data["point"][i],
            data["normal"][i],
            data["margin"][i],
        )
        obstacles = Obstacles(point[None], normal[None])
        t0 = time.perf_counter()
        res = solve(
            arm, X, mode=mode, obstacles=obstacles, clearance_margin=float(margin), **solve_options
        )
        dt = time.perf_counter() - t0
        nudged = solve(
            arm, X, mode=mode, obstacles=obstacles, clearance_margin=float(margin) + NUDGE,
            **solve_options,
        )  # fmt: skip
        T = arm.fk(res.q)
        met = np.linalg.norm(T[:3, 3] - X[:3, 3]) <= DEFAULT_TOL_POSITION and (
            mode == "position"
            or orientation_error(mode, T[:3, :3], X[:3, :3]) <= DEFAULT_TOL_ORIENTATION
        )
        clear = sampled_clearance(arm, res.q, point, normal)
        rows.append(
            {
                "index": int(i),
                "status": res.status.name,
                "nudged_status": nudged.status.name,
                "solved_clear": bool(res.success and met and clear >= margin - 1e-9),
                "clearance": clear,
                "iterations": int(res.iterations),
                "seconds": dt,
            }
        )
    return rows


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The figures of :func:`evaluate`'s rows: cases, solved clear (count and fraction),
    status flips under the nudge, the statuses, the median and largest solve time (s)
    and iterations."""
    n = len(rows)
    statuses: dict[str, int] = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    t = np.array([r["seconds"] for r in rows]) if rows else np.zeros(0)
    return {
        "cases": n,
        "solved_clear": sum(r["solved_clear"] for r in rows),
        "solved_frac": sum(r["solved_clear"] for r in rows) / n if n else None,
        "flips": sum(r["status"] != r["nudged_status"] for r in rows),
        "statuses": statuses,
        "t_med_ms": 1e3 * float(np.median(t)) if n else None,
        "t_max_ms": 1e3 * float(np.max(t)) if n else None,
        "iterations_max": max((r["iterations"] for r in rows), default=0),
        "failed": [r["index"] for r in rows if not r["solved_clear"]],
    }
