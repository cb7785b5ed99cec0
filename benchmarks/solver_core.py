"""Issue 3 figures: one method on the paper arm, random reachable targets and a smooth path.

    .venv/bin/python benchmarks/solver_core.py [--count 1000] [--method scfabrik]

A thin caller of :mod:`drake_snake.bench` (the same target sets and row code as
``drake-snake bench``): targets are FK of joint vectors uniform within the limits
(fixed seeds), cold start, in each mode; then the smooth pose path, warm-started.
Success = CONVERGED at 0.01 mm / 0.01 deg with every joint within limits; the
variance is the paper's Eq. 6 (population variance of the joint angles, deg^2).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from drake_snake import SnakeArm, solve
from drake_snake.bench import (
    MAIN_COLUMNS,
    SEED_RANDOM,
    markdown_table,
    max_joint_step_deg,
    random_set,
    run_set,
    smooth_path,
    summarize,
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--path-steps", type=int, default=300)
    parser.add_argument("--method", default="scfabrik")
    parser.add_argument("--json", default=None, help="write the rows to this file")
    args = parser.parse_args(argv)
    arm = SnakeArm.paper()
    # first call compiles (or loads the on-disk cache); keep it out of the figures
    t0 = time.perf_counter()
    for mode in ("position", "pointing", "pose"):
        solve(arm, arm.fk(np.full(arm.nq, 0.1)), mode=mode, method=args.method)
    print(f"first-call (compile or cache load): {time.perf_counter() - t0:.2f} s")
    rows = []
    for k, mode in enumerate(("position", "pointing", "pose")):
        targets = random_set(arm, args.count, seed=SEED_RANDOM + k)
        out = run_set(arm, targets, mode, args.method)
        rows.append(summarize(*out, set="random", method=args.method, mode=mode))
    out = run_set(arm, smooth_path(arm, args.path_steps), "pose", args.method, warm=True)
    row = summarize(*out, set="path", method=args.method, mode="pose", warm=True)
    row["max_joint_step_deg"] = max_joint_step_deg(out[0])
    rows.append(row)
    columns = [("mode", "mode", "s"), ("set", "set", "s"), *MAIN_COLUMNS[1:]]
    columns.append(("max step deg", "max_joint_step_deg", ".2f"))
    print(markdown_table(rows, columns))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
