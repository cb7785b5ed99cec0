"""Quick look at the DLS and Drake-IK baselines on random reachable targets.

    python benchmarks/baselines_quick.py                 # 200 pose targets, default options
    python benchmarks/baselines_quick.py --formulations  # Drake IK formulations side by side

Targets are FK of joint vectors uniform within the paper arm's +-45 deg limits (fixed
seed), solved cold from the straight arm; success is ``IkResult.success`` at the
default tolerances (0.01 mm, 0.01 deg). Prints success rate and the median / p95 wall
time per solve. Not a test: the numbers depend on the machine. Standalone (public API
only); ``drake-snake bench`` compares every method on its own sets.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time

import numpy as np

from drake_snake import SnakeArm, solve


def random_set(arm, count, seed):
    """Tool poses of joint vectors uniform within the arm's limits (reachable)."""
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))]


def measure(arm, targets, mode, method, **options):
    """Success rate, median and p95 seconds per solve of one method over the targets."""
    ok = 0
    times = []
    for X in targets:
        t0 = time.perf_counter()
        res = solve(arm, X, mode=mode, method=method, **options)
        times.append(time.perf_counter() - t0)
        ok += res.success
    return ok / len(targets), float(np.median(times)), float(np.percentile(times, 95))


def report(label, stats):
    rate, median, p95 = stats
    print(
        f"{label:<40s} success {100 * rate:6.1f}%   median {1e3 * median:8.1f} ms   "
        f"p95 {1e3 * p95:8.1f} ms",
        flush=True,
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", type=int, default=200, help="number of targets")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--mode", default="pose", choices=("position", "pointing", "pose"))
    parser.add_argument(
        "--formulations",
        action="store_true",
        help="compare the Drake IK formulations instead of the methods",
    )
    parser.add_argument("--methods", default=None, help="comma-separated methods to run")
    args = parser.parse_args(argv)
    # IPOPT warns through Drake's logger on every iteration-limit stop; pydrake sets
    # the logger up on import, so import it before quietening it
    import pydrake.common  # noqa: F401

    logging.getLogger("drake").setLevel(logging.ERROR)
    arm = SnakeArm.paper()
    targets = random_set(arm, args.n, args.seed)
    print(f"{args.n} random reachable {args.mode} targets, paper arm, cold start", flush=True)
    # the first Drake solve builds and caches the plant; keep that out of the timings
    solve(arm, targets[0], mode=args.mode, method="drake_ik_snopt")
    if args.formulations:
        from drake_snake.solvers.baselines.drake_ik import FORMULATIONS

        for method in (args.methods or "drake_ik_snopt,drake_ik_ipopt").split(","):
            for formulation in FORMULATIONS:
                stats = measure(arm, targets, args.mode, method, formulation=formulation)
                report(f"{method} {formulation}", stats)
    else:
        for method in (args.methods or "dls,drake_ik_snopt,drake_ik_ipopt").split(","):
            report(method, measure(arm, targets, args.mode, method))
    return 0


if __name__ == "__main__":
    sys.exit(main())
