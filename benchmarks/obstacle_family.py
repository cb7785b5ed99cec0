"""The obstacle family: how often SCFABRIK solves a helix-like target clear of one wall
through the bulge of its free answer, and how often the status flips when the margin
moves by 1e-6 m.

Targets: the paper arm's FK of q = [a, b] per module, a uniform in [0.1, 0.4], b in
[-0.4, 0.4]; the wall: a half-space through the free answer's bulge at a fraction in
[0.4, 0.8] of its height (the bulge's point farthest from the base-tip chord), facing
the chord; margins uniform in [2, 6] mm. No independent certifier runs here: a miss
may be a case that no clear configuration meets.

    python benchmarks/obstacle_family.py [--count 120] [--seed 0]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_snake import Obstacles, SnakeArm, solve


def family(arm, mode, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a, b = rng.uniform(0.1, 0.4), rng.uniform(-0.4, 0.4)
        frac, margin = rng.uniform(0.4, 0.8), rng.uniform(0.002, 0.006)
        X = arm.fk(np.tile([a, b], arm.n_modules))
        P = arm.joint_points(solve(arm, X, mode=mode).q)
        chord = P[-1] / np.linalg.norm(P[-1])
        side = P - np.outer(P @ chord, chord)
        k = int(np.argmax(np.linalg.norm(side, axis=1)))
        d = side[k] / np.linalg.norm(side[k])
        yield X, Obstacles(np.array([frac * float(side[k] @ d) * d]), np.array([-d])), margin


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=120)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    arm = SnakeArm.paper()
    print(f"load {os.getloadavg()[0]:.2f}; {args.count} cases, seed {args.seed}")
    for mode in ("pose", "pointing", "position"):
        t0 = time.perf_counter()
        solved = flips = 0
        statuses = {}
        for X, obstacles, margin in family(arm, mode, args.count, args.seed):
            res = solve(arm, X, mode=mode, obstacles=obstacles, clearance_margin=margin)
            nudged = solve(arm, X, mode=mode, obstacles=obstacles, clearance_margin=margin + 1e-6)
            solved += res.success
            flips += res.status is not nudged.status
            statuses[res.status.name] = statuses.get(res.status.name, 0) + 1
        print(
            f"{mode}: solved clear {solved}/{args.count}; status flips under +1e-6 m margin "
            f"{flips}/{args.count}; statuses {statuses}; {time.perf_counter() - t0:.1f} s"
        )


if __name__ == "__main__":
    main()
