"""Follow-the-leader insertion and the reachability map: plan time per depth, deviation,
clearance, and the map's time, on the paper arm in a two-bend pipe.

    .venv/bin/python benchmarks/insertion.py [--depths 201] [--map-workers 2]

The peer of the plan time, measured in the same run, is SCFABRIK tracking the same tip
positions (position mode, the pipe, each depth warm-started from the last answer) at
the feeds the plan chose: what the insertion would cost without its exact shape.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_snake import Pipe, SnakeArm, insert, solve
from drake_snake.reachability import reach_map

MOUTH_X = 2.1
BEND_RADIUS = 0.5


def two_bend_pipe():
    """Mouth 2.1 m ahead on the base's x axis; 60 deg left, then 50 deg up (R = 0.5 m)."""
    m = np.array([MOUTH_X, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=BEND_RADIUS)


def peer_times(arm, pipe, plan, margin):
    """Per-depth seconds of warm-started SCFABRIK for the plan's tip positions and feeds."""
    times, q, ok = [], plan.q[0], 0
    tips = [arm.fk(q_, f_) for q_, f_ in zip(plan.q, plan.feed, strict=True)]
    for f, X_tip in zip(plan.feed, tips, strict=True):
        X = np.eye(4)
        X[0, 3] = -f
        pipe_F = pipe.transformed(X)
        target = X_tip[:3, 3] - [f, 0.0, 0.0]
        t0 = time.perf_counter()
        res = solve(arm, target, mode="position", q0=q, pipe=pipe_F, clearance_margin=margin)
        times.append(time.perf_counter() - t0)
        q, ok = res.q, ok + res.success
    return np.array(times), ok


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--depths", type=int, default=201)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--map-depths", type=int, default=100)
    parser.add_argument("--map-rolls", type=int, default=72)
    parser.add_argument("--map-workers", type=int, nargs="+", default=[2])
    args = parser.parse_args(argv)
    arm = SnakeArm.paper(feed_range=(0.0, MOUTH_X))
    pipe = two_bend_pipe()
    margin = 0.005
    depths = np.linspace(0.0, arm.length, args.depths)
    insert(arm, pipe, depths[:3], clearance_margin=margin)  # compile / cache load
    plan_t = []
    for _ in range(args.repeats):
        plan = insert(arm, pipe, depths, clearance_margin=margin)
        plan_t.append(plan.plan_time)
    plan_t = np.concatenate(plan_t)
    peer_t, peer_ok = peer_times(arm, pipe, plan, margin)
    step_bound = np.degrees((depths[1] - depths[0]) / BEND_RADIUS) + 1.0
    print(f"load (uptime): {os.getloadavg()[0]:.2f}")
    print(
        f"position mode, {args.depths} depths to {arm.length:.1f} m: success {plan.success}, "
        f"exact shape {plan.on_path.mean():.0%}, max deviation {plan.max_deviation * 1e3:.3g} mm, "
        f"min clearance {plan.min_clearance * 1e3:.2f} mm, max joint step "
        f"{np.degrees(plan.max_joint_step):.3f} deg (bound {step_bound:.3f} deg)"
    )
    med, peer_med = np.median(plan_t), np.median(peer_t)
    print(
        f"plan time per depth: median {med * 1e3:.3f} ms, p95 {np.percentile(plan_t, 95) * 1e3:.3f}"
        f" ms; warm SCFABRIK peer median {peer_med * 1e3:.3f} ms ({peer_ok}/{len(peer_t)} "
        f"converged); ratio {med / peer_med:.2f}"
    )
    # the pointed last link leaves 42.5 - 38.5 = 4 mm in the 70 mm bore: a 2 mm margin
    aim = insert(arm, pipe, depths, mode="pointing", clearance_margin=0.002)
    print(
        f"pointing mode: success {aim.success}, max deviation {aim.max_deviation * 1e3:.2f} mm "
        f"(last joint only; sqrt(R^2 + a^2) - R = {(np.hypot(BEND_RADIUS, 0.2) - 0.5) * 1e3:.2f}"
        f" mm), min clearance {aim.min_clearance * 1e3:.2f} mm, median "
        f"{np.median(aim.plan_time) * 1e3:.3f} ms"
    )
    for workers in args.map_workers:
        t0, c0 = time.perf_counter(), os.times()
        rmap = reach_map(
            SnakeArm.paper(),
            pipe,
            depths=args.map_depths,
            rolls=args.map_rolls,
            clearance_margin=margin,
            feed_range=arm.feed_range,
            workers=workers,
            progress=False,
        )
        wall, c1 = time.perf_counter() - t0, os.times()
        cpu = (c1.user + c1.children_user + c1.system + c1.children_system) - (
            c0.user + c0.children_user + c0.system + c0.children_system
        )
        frac = rmap.to_dict()["reachable_fraction"]
        print(
            f"reach map {args.map_depths} x {args.map_rolls}, {workers} workers: {wall:.1f} s wall,"
            f" {cpu:.1f} s CPU; reachable fixed {frac['fixed_base']:.1%}, with the feed "
            f"{frac['with_feed']:.1%} (load {os.getloadavg()[0]:.2f})"
        )


if __name__ == "__main__":
    main()
