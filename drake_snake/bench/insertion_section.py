"""The insertion section of ``drake-snake bench``: follow-the-leader insertion on a base
feed (:func:`drake_snake.insert`) per mode, beside the published follow-the-leader
figures."""

from __future__ import annotations

import time

import numpy as np

from drake_snake import SnakeArm, insert
from drake_snake.bench import sets
from drake_snake.insertion import SweptPath

__all__ = ["ANCHORS", "section_insertion"]

#: the published figures of follow-the-leader methods (per step of the tip)
ANCHORS = (
    "a geometric follow-the-leader method for a 10-section serpentine manipulator: "
    "< 0.5 ms per step (Int. J. Adv. Robot. Syst. 2019)",
    "a tip-following method for a cable-driven snake: 1.6 ms per step, < 0.8 mm off "
    "the path (Mech. Sci. 2022)",
)
#: depth steps (m) from the mouth to MAX_DEPTH
STEPS = (0.05, 0.005)
MAX_DEPTH = 1.95
#: the clearance margin per mode (a pointed last link on a bend leaves less room)
MARGIN = {"position": 0.005, "pointing": 0.002, "pose": 0.002}


def section_insertion(bench):
    """insert() on the two-bend pipe and fed gauntlet pipes, per mode and depth step:
    the call's time over its depths (median over the pipes), the per-depth plan time,
    success, exact shapes, deviation, clearance, joint step; the swept path's build."""
    s = bench.sizes
    arm = SnakeArm.paper(feed_range=(0.0, sets.INSERTION_MOUTH_X))
    pipes = [("two_bend", sets.two_bend_pipe())] + sets.fed_gauntlet_pipes(s.insertion_pipes)
    for mode in ("position", "pointing", "pose"):
        # compile / load the kernels before timing
        bench.guarded(
            f"insertion warm-up {mode}", insert, arm, pipes[0][1], [0.0, 0.5, 1.0],
            mode=mode, clearance_margin=MARGIN[mode],
        )  # fmt: skip
    t_path = []
    for _, pipe in pipes:
        t0 = time.perf_counter()
        SweptPath(pipe, 4.0)
        t_path.append(time.perf_counter() - t0)
    bench.notes.append(
        f"insertion: the swept path of a pipe built in {np.median(t_path) * 1e3:.2f} ms "
        f"(median of {len(pipes)} pipes of {min(p.length for _, p in pipes):.1f}-"
        f"{max(p.length for _, p in pipes):.1f} m)"
    )
    for mode in ("position", "pointing", "pose"):
        for step in STEPS:
            bench.progress.start(f"insertion {mode} {step * 1e3:.0f} mm", len(pipes))
            out = bench.timed(
                f"insertion {mode} {step * 1e3:.0f} mm", _per_pipe, arm, pipes, mode, step,
                s.insertion_repeats, bench.progress,
            )  # fmt: skip
            if not out:
                continue
            row = _row(mode, step, out)
            bench.add("insertion", row)
            bench.progress.finish(f"{row['time_per_depth_ms']:.3f} ms per depth")


def _per_pipe(arm, pipes, mode, step, repeats, progress):
    out = []
    for family, pipe in pipes:
        depths = np.arange(0.0, min(MAX_DEPTH, pipe.length) + 1e-12, step)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            plan = insert(arm, pipe, depths, mode=mode, clearance_margin=MARGIN[mode])
            times.append((time.perf_counter() - t0) / depths.size)
        out.append((family, depths.size, float(np.median(times)), plan))
        progress.step()
    return out


def _row(mode, step, out):
    plans = [o[3] for o in out]
    plan_times = np.concatenate([p.plan_time for p in plans])
    return {
        "section": "insertion",
        "method": "insert",
        "mode": mode,
        "set": f"{len(out)} pipes, {step * 1e3:.0f} mm steps",
        "step_mm": step * 1e3,
        "pipes": len(out),
        "depths": int(sum(o[1] for o in out)),
        "time_per_depth_ms": float(np.median([o[2] for o in out])) * 1e3,
        "time_per_depth_worst_ms": float(max(o[2] for o in out)) * 1e3,
        "plan_time_median_ms": float(np.median(plan_times)) * 1e3,
        "plan_time_p95_ms": float(np.percentile(plan_times, 95)) * 1e3,
        "success": float(np.mean([s.name == "CONVERGED" for p in plans for s in p.status])),
        "exact": float(np.mean(np.concatenate([p.on_path for p in plans]))),
        "max_deviation_mm": max(p.max_deviation for p in plans) * 1e3,
        "min_clearance_mm": min(p.min_clearance for p in plans) * 1e3,
        "max_joint_step_deg": float(np.degrees(max(p.max_joint_step for p in plans))),
    }
