"""The paper's geometric iteration alone (method "improved", §3.1 Alg. 2) by iteration count.

    python benchmarks/paper_iteration.py              # 60 targets per set
    python benchmarks/paper_iteration.py --count 200

For each arm (the paper's 10 x 200 mm arm with no joint limits, +-80 deg and +-45 deg)
and mode (pointing: position + pointing, the setting of Table III; pose: + roll), the
targets are FK of joint vectors uniform within +-45 deg (fixed seed: reachable by every
arm) and the solve is cold (straight start). A target counts as converged when
``IkResult.status`` is CONVERGED at the paper's tolerances (0.01 mm, 0.01 deg), with at
most N forward / pointing / backward sweeps. The traditional FABRIK (the last link put
along the pointing directly, §2.2-2.3) is measured beside it. Also printed: the median
and largest |q| of the converged answers (Table III reports the largest joint angle).
``--alg3`` adds a pure reading of Alg. 3 for the pose (each iteration: the roll error
updates the winding angle, Eq. 2-3; one Alg. 2 sweep of the virtual arm, Eq. 4-5; the
real arm wound around it, Figs. 5-7, and made exact by one backward pass). It drives
the compiled kernels directly, so it imports solver internals.
Not a test: the table is what docs/ARCHITECTURE.md ("The paper's iteration alone") quotes.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from drake_snake import SnakeArm, solve
from drake_snake.solvers import Status

ITERATIONS = (15, 50, 200, 1000)
SEED = 20240


def paper_arm(limit_deg):
    """The Table II arm with symmetric limits (None: no limits, every joint +-180 deg)."""
    lim = math.pi if limit_deg is None else math.radians(limit_deg)
    return SnakeArm(10, 0.2, 0.0275, -lim, lim)


def targets(count, seed=SEED, limit_deg=45.0):
    rng = np.random.default_rng(seed)
    src = paper_arm(limit_deg)
    return [src.fk(q) for q in rng.uniform(src.q_lower, src.q_upper, size=(count, src.nq))]


def rate(arm, Xs, mode, method, n_iter):
    ok, qmax = 0, []
    for X in Xs:
        r = solve(arm, X, mode=mode, method=method, max_iterations=n_iter)
        if r.status is Status.CONVERGED:
            ok += 1
            qmax.append(np.degrees(np.max(np.abs(r.q))))
    return ok, qmax


def alg3_iterations(arm, X, n_max, radius=0.07):
    """Sweeps a pure Alg. 3 needs to reach the pose (None: not within n_max)."""
    from drake_snake.solvers.constraints import pack_constraints
    from drake_snake.solvers.kinematics import (
        bend_straight,
        chain_frames,
        chain_from_q,
        signed_roll,
        task_errors,
    )
    from drake_snake.solvers.pointing import POINT_ROTATE
    from drake_snake.solvers.reaching import backward_reach, forward_reach
    from drake_snake.solvers.virtual_arm import merge_joints, winding_profile, wound_points

    n = arm.n_modules
    a, lo, hi = arm.link_lengths.copy(), arm.q_lower.copy(), arm.q_upper.copy()
    cons = pack_constraints(arm, None, None, 0.0)
    wide_hi = np.tile([math.pi, math.pi / 2], n)  # the virtual arm has no joint limits
    wide_lo = -wide_hi
    target, R_t = X[:3, 3].copy(), np.ascontiguousarray(X[:3, :3])
    qv, q = bend_straight(np.zeros(2 * n), wide_lo, wide_hi), np.zeros(2 * n)
    rho, phi, av = np.empty(n + 1), np.empty(n + 1), np.empty(n)
    Pv, V, N = np.empty((n + 1, 3)), np.empty((n + 1, 3)), np.empty((n + 1, 3))
    Fv, Rv, R = np.empty((n, 3, 3)), np.empty((3, 3)), np.empty((3, 3))
    v3, m33 = np.empty((6, 3)), np.empty((3, 3, 3))
    theta = 0.0
    for it in range(1, n_max + 1):
        winding_profile(a, radius, theta, rho, phi, av)
        chain_from_q(qv, av, Pv, Rv)
        forward_reach(Pv, av, wide_lo, wide_hi, target, R_t, POINT_ROTATE, Rv, cons, v3, m33)
        backward_reach(Pv, av, wide_lo, wide_hi, qv, Rv, cons, v3, m33)
        chain_frames(qv, av, V, Fv)
        wound_points(V, Fv, rho, phi, N)
        merge_joints(N, a)
        backward_reach(N, a, lo, hi, q, R, cons, v3, m33)
        e_p, e_o = task_errors(N, R, target, R_t, 2)
        if e_p <= 1e-5 and e_o <= math.radians(0.01):
            return it
        theta += signed_roll(R, R_t)  # Eq. 2-3: theta = theta_t + delta theta
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=60)
    ap.add_argument("--alg3", action="store_true", help="add the pure Alg. 3 rows (pose)")
    args = ap.parse_args(argv)
    Xs = targets(args.count)
    print(f"{args.count} FK-random targets (q uniform in +-45 deg), cold start, 0.01 mm / 0.01 deg")
    print("| method | mode | joint limits | " + " | ".join(f"N = {n}" for n in ITERATIONS) + " |")
    print("|---|---|---|" + "---|" * len(ITERATIONS))
    for limit in (None, 80.0, 45.0):
        arm = paper_arm(limit)
        name = "none" if limit is None else f"+-{limit:.0f} deg"
        for mode, method in (
            ("pointing", "improved"),
            ("pointing", "fabrik"),
            ("pose", "improved"),
        ):
            cells = []
            for n in ITERATIONS:
                ok, qmax = rate(arm, Xs, mode, method, n)
                extra = (
                    f" (max abs q median {np.median(qmax):.0f} deg)" if qmax and n == 1000 else ""
                )
                cells.append(f"{ok}/{len(Xs)}{extra}")
            print(f"| {method} | {mode} | {name} | " + " | ".join(cells) + " |", flush=True)
        if args.alg3:
            its = [alg3_iterations(arm, X, ITERATIONS[-1]) for X in Xs]
            cells = [
                f"{sum(1 for i in its if i is not None and i <= n)}/{len(Xs)}" for n in ITERATIONS
            ]
            print(f"| pure Alg. 3 | pose | {name} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
