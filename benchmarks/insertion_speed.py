"""Insertion speed and the one-call solve against the object, in one run.

    .venv/bin/python benchmarks/insertion_speed.py [--pipes 5] [--repeats 3] [--json out.json]

Two parts, both on the paper arm (10 x 200 mm, +-45 deg):

* ``solve()`` against ``Solver.solve`` on the same targets, per mode, cold (from the
  straight arm) and warm (each solve started from that call's previous answer along a
  smooth joint-space walk); the two calls alternate target by target, so the load
  weighs on both alike. The figure is the ratio of their medians.
* ``insert()`` per mode on the two-bend pipe of ``tests/test_insertion.py`` and on
  pipes of the gauntlet's families (:func:`drake_snake.gauntlet.generate`) turned so
  that their mouth lies on the feed axis, 2.1 m ahead of the base (feed range 0 to
  2.1 m), at depth steps of 5 cm and 5 mm from the mouth to 1.95 m (or the pipe's end).
  Time per depth: the whole call (swept path included) over its depth count, the
  median over the repeats and then over the pipes; the swept path's construction on
  its own; success, the share of depths on the exact follow-the-leader shape, the
  largest deviation from the path, the smallest clearance, the largest joint step.

Published figures beside it: < 0.5 ms per step for a geometric follow-the-leader
method on a 10-section serpentine manipulator (Int. J. Adv. Robot. Syst. 2019), and
1.6 ms per step for a tip-following method on a cable-driven snake (Mech. Sci. 2022).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from drake_snake import Pipe, SnakeArm, Solver, insert, solve
from drake_snake.gauntlet import FAMILIES, generate
from drake_snake.insertion import SweptPath
from drake_snake.rotation import smallest_rotation

MOUTH_X = 2.1
MAX_DEPTH = 1.95
STEPS = (0.05, 0.005)
#: clearance margin per mode (a pointed last link on a 0.5 m bend leaves little room)
MARGIN = {"position": 0.005, "pointing": 0.002, "pose": 0.002}


def two_bend_pipe():
    """Mouth 2.1 m ahead on the base's x axis; 60 deg left, then 50 deg up (R = 0.5 m)."""
    m = np.array([MOUTH_X, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.5)


def fed_gauntlet_pipes(count, seed=7):
    """``count`` gauntlet pipes (the families in turn) turned and moved so that the
    mouth is at [MOUTH_X, 0, 0] and the pipe enters along +x (the feed axis)."""
    out = []
    for g in generate(count, seed=seed):
        c = np.asarray(g.centerline, dtype=float)
        R = smallest_rotation(c[1] - c[0], [1.0, 0.0, 0.0])
        pts = (c - c[0]) @ R.T + [MOUTH_X, 0.0, 0.0]
        out.append((g.family, Pipe(pts, g.radius, g.blend_radius)))
    return out


def walk(arm, count, seed, step=0.02):
    """A smooth joint-space walk within the limits and the tool poses along it."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(arm.q_lower, arm.q_upper) * 0.5
    Xs = []
    for _ in range(count):
        q = np.clip(q + rng.normal(0.0, step, arm.nq), arm.q_lower, arm.q_upper)
        Xs.append(arm.fk(q))
    return Xs


def one_call_part(arm, count):
    rng = np.random.default_rng(3)
    cold_targets = [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, (count, arm.nq))]
    warm_targets = walk(arm, count, 4)
    rows = []
    for mode in ("position", "pointing", "pose"):
        solver = Solver(arm, mode=mode)
        for kind, Xs in (("cold", cold_targets), ("warm", warm_targets)):
            warm = kind == "warm"
            # the first answer of a warm walk from the straight arm, then warm
            q_obj = q_fn = None
            t_obj, t_fn = [], []
            for X in Xs:
                t0 = time.perf_counter()
                r_obj = solver.solve(X, q0=q_obj)
                t1 = time.perf_counter()
                r_fn = solve(arm, X, mode=mode, q0=q_fn)
                t2 = time.perf_counter()
                t_obj.append(t1 - t0)
                t_fn.append(t2 - t1)
                if warm:
                    q_obj, q_fn = r_obj.q, r_fn.q
            m_obj, m_fn = float(np.median(t_obj)), float(np.median(t_fn))
            rows.append(
                {
                    "mode": mode,
                    "start": kind,
                    "solver_us": m_obj * 1e6,
                    "solve_us": m_fn * 1e6,
                    "ratio": m_fn / m_obj,
                }
            )
            print(
                f"  {mode:8s} {kind}: Solver.solve {m_obj * 1e6:7.1f} us, solve() "
                f"{m_fn * 1e6:7.1f} us, ratio {m_fn / m_obj:.2f}",
                flush=True,
            )
    return rows


def insertion_part(arm, pipes, repeats, modes):
    rows = []
    for mode in modes:
        margin = MARGIN[mode]
        for step in STEPS:
            per_pipe = []
            for family, pipe in pipes:
                d_max = min(MAX_DEPTH, pipe.length)
                depths = np.arange(0.0, d_max + 1e-12, step)
                reps = repeats if (mode == "position" or step > 0.01) else max(1, repeats // 3)
                times = []
                for _ in range(reps):
                    t0 = time.perf_counter()
                    plan = insert(arm, pipe, depths, mode=mode, clearance_margin=margin)
                    times.append((time.perf_counter() - t0) / depths.size)
                per_pipe.append(
                    {
                        "family": family,
                        "depths": int(depths.size),
                        "ms_per_depth": float(np.median(times)) * 1e3,
                        "plan_time_median_ms": float(np.median(plan.plan_time)) * 1e3,
                        "success": float(np.mean([s.name == "CONVERGED" for s in plan.status])),
                        "exact": float(plan.on_path.mean()),
                        "max_deviation_mm": plan.max_deviation * 1e3,
                        "min_clearance_mm": plan.min_clearance * 1e3,
                        "max_joint_step_deg": float(np.degrees(plan.max_joint_step)),
                    }
                )
            med = float(np.median([r["ms_per_depth"] for r in per_pipe]))
            per_depth = float(np.median([r["plan_time_median_ms"] for r in per_pipe]))
            worst = max(per_pipe, key=lambda r: r["ms_per_depth"])
            print(
                f"  {mode:8s} step {step * 1e3:4.0f} mm: {med:.3f} ms/depth (call time over "
                f"depths, median of {len(per_pipe)} pipes; slowest {worst['ms_per_depth']:.3f}, "
                f"{worst['family']}), per-depth plan time median {per_depth:.3f} ms; success "
                f"{np.mean([r['success'] for r in per_pipe]):.1%}, exact "
                f"{np.mean([r['exact'] for r in per_pipe]):.1%}, max dev "
                f"{max(r['max_deviation_mm'] for r in per_pipe):.3g} mm, min clearance "
                f"{min(r['min_clearance_mm'] for r in per_pipe):.2f} mm, max step "
                f"{max(r['max_joint_step_deg'] for r in per_pipe):.2f} deg",
                flush=True,
            )
            rows.append(
                {
                    "mode": mode,
                    "step": step,
                    "median_ms_per_depth": med,
                    "median_plan_time_ms": per_depth,
                    "pipes": per_pipe,
                }
            )
    return rows


def swept_path_part(pipes, repeats):
    out = []
    for family, pipe in pipes:
        t = []
        for _ in range(max(3, repeats)):
            t0 = time.perf_counter()
            SweptPath(pipe, 4.0)
            t.append(time.perf_counter() - t0)
        out.append({"family": family, "length": pipe.length, "ms": float(np.median(t)) * 1e3})
    print(
        "  SweptPath: "
        + ", ".join(f"{r['family']} {r['length']:.2f} m {r['ms']:.2f} ms" for r in out),
        flush=True,
    )
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pipes", type=int, default=len(FAMILIES))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--solve-count", type=int, default=200)
    p.add_argument("--modes", default="position,pointing,pose")
    p.add_argument("--skip-solve", action="store_true")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    arm = SnakeArm.paper(feed_range=(0.0, MOUTH_X))
    pipes = [("two_bend", two_bend_pipe())] + fed_gauntlet_pipes(args.pipes)
    modes = args.modes.split(",")
    # compile / load every kernel before timing
    for mode in modes:
        insert(arm, pipes[0][1], [0.0, 0.5, 1.0], mode=mode, clearance_margin=MARGIN[mode])
    for mode in ("position", "pointing", "pose"):
        Solver(arm, mode=mode).solve(arm.fk(np.full(arm.nq, 0.1)))
    out = {"load_before": os.getloadavg()}
    print(f"load before: {os.getloadavg()}", flush=True)
    if not args.skip_solve:
        print("one-call solve() against Solver.solve (medians):", flush=True)
        out["one_call"] = one_call_part(SnakeArm.paper(), args.solve_count)
    print("swept path construction:", flush=True)
    out["swept_path"] = swept_path_part(pipes, args.repeats)
    print("insert(), per depth (the whole call over its depths):", flush=True)
    out["insertion"] = insertion_part(arm, pipes, args.repeats, modes)
    out["load_after"] = os.getloadavg()
    print(f"load after: {os.getloadavg()}", flush=True)
    print(
        "published: < 0.5 ms per step (Int. J. Adv. Robot. Syst. 2019), 1.6 ms per step "
        "(Mech. Sci. 2022)"
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
