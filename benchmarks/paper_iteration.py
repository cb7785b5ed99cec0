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
Not a test: the table is what docs/paper_iteration.md quotes.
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=60)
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


if __name__ == "__main__":
    main()
