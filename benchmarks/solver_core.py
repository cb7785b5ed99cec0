"""Issue 3 figures: SCFABRIK on the paper arm, random reachable targets and a smooth path.

    .venv/bin/python benchmarks/solver_core.py [--count 1000] [--method scfabrik]

Targets are FK of joint vectors uniform within the limits (fixed seeds), cold
start. Success = CONVERGED at 0.01 mm / 0.01 deg with every joint within limits.
Variance is the paper's Eq. 6 (population variance of the joint angles, deg^2).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from drake_snake import SnakeArm, solve


def random_set(arm, count, seed):
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))]


def smooth_path(arm, steps, seed=11):
    """A smooth tool path: FK of a slow joint-space sinusoid within 60 % of the limits."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, arm.nq)
    freq = rng.uniform(0.5, 1.5, arm.nq)
    t = np.linspace(0.0, 2 * np.pi, steps)
    amp = 0.6 * arm.q_upper
    return [arm.fk(amp * np.sin(freq * ti + phase)) for ti in t]


def run_set(arm, targets, mode, method, warm=False):
    times, results = [], []
    q_prev = None
    for X in targets:
        t0 = time.perf_counter()
        res = solve(arm, X, mode=mode, method=method, q0=q_prev if warm else None)
        times.append(time.perf_counter() - t0)
        results.append(res)
        if warm:
            q_prev = res.q
    ok = [r for r in results if r.success]
    row = {
        "mode": mode,
        "method": method,
        "targets": len(targets),
        "warm": warm,
        "success": float(np.mean([r.success for r in results])),
        "time_median_us": float(np.median(times) * 1e6),
        "time_p95_us": float(np.percentile(times, 95) * 1e6),
        "iterations_median": float(np.median([r.iterations for r in results])),
        "max_abs_q_median_deg": float(np.median([np.degrees(np.max(np.abs(r.q))) for r in ok]))
        if ok
        else None,
        "variance_median_deg2": float(np.median([np.var(np.degrees(r.q)) for r in ok]))
        if ok
        else None,
    }
    if warm:
        dq = [np.max(np.abs(b.q - a.q)) for a, b in zip(results[:-1], results[1:], strict=True)]
        row["max_joint_step_deg"] = float(np.degrees(np.max(dq)))
    return row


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
    for seed, mode in enumerate(("position", "pointing", "pose")):
        rows.append(run_set(arm, random_set(arm, args.count, seed=100 + seed), mode, args.method))
    rows.append(run_set(arm, smooth_path(arm, args.path_steps), "pose", args.method, warm=True))
    header = (
        f"{'mode':9} {'set':7} {'success':>8} {'t_med us':>9} {'t_p95 us':>9} {'iters':>6}"
        f" {'max|q| deg':>10} {'var deg2':>9} {'max dq deg':>10}"
    )
    print(header)
    for r in rows:
        fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
        print(
            f"{r['mode']:9} {'path' if r['warm'] else 'random':7} {100 * r['success']:7.1f}%"
            f" {r['time_median_us']:9.1f} {r['time_p95_us']:9.1f} {r['iterations_median']:6.0f}"
            f" {fmt(r['max_abs_q_median_deg'], '10.2f')} {fmt(r['variance_median_deg2'], '9.1f')}"
            f" {fmt(r.get('max_joint_step_deg'), '10.2f')}"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
