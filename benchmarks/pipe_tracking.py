"""The built-in pipe scenarios tracked with Alg. 4, the roll range in the
straight pipe, and a Table IV-like single pipe target.

    .venv/bin/python benchmarks/pipe_tracking.py [--roll-step 1.0]

Each step is one :func:`drake_snake.tracking.tracking_step` (what ``track`` and the
controller run), timed on its own; success is CONVERGED at 0.01 mm / 0.01 deg, within
the joint limits and with the scenario's clearance margin to the wall (exact).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_snake import solve
from drake_snake.scenario import load_scenario
from drake_snake.tracking import track, tracking_step

PIPE_SCENARIOS = ("curved_pipe", "straight_roll", "s_bend")


def base_frame_targets(scenario):
    arm = scenario.make_arm()
    X_BW = np.linalg.inv(arm.X_WB)
    return arm, scenario.make_pipe(), [X_BW @ X for X in scenario.make_targets()]


def tracked(name):
    sc = load_scenario(name)
    arm, pipe, targets = base_frame_targets(sc)
    margin = sc.controller.clearance_margin
    track(arm, targets[:2], pipe=pipe, clearance_margin=margin)  # compile / cache load
    q, X_prev, times, results, extra = None, None, [], [], 0
    for X in targets:
        t0 = time.perf_counter()
        res, used = tracking_step(
            arm, X, np.zeros(arm.nq) if q is None else q, X_prev, pipe=pipe, clearance_margin=margin
        )
        times.append(time.perf_counter() - t0)
        results.append(res)
        extra += used
        q, X_prev = res.q, X
    Q = np.array([r.q for r in results])
    return {
        "scenario": name,
        "n": len(targets),
        "converged": np.mean([r.success for r in results]),
        "max_step_deg": np.degrees(np.max(np.abs(np.diff(Q, axis=0)))),
        "min_clearance_mm": 1e3 * min(r.clearance for r in results),
        "max_abs_q_deg": np.degrees(np.max(np.abs(Q))),
        "var_median_deg2": np.median(np.var(np.degrees(Q), axis=1)),
        "t_first_ms": 1e3 * times[0],
        "t_median_us": 1e6 * np.median(times[1:]),
        "t_p95_us": 1e6 * np.percentile(times[1:], 95),
        "substeps": extra,
    }


def roll_range(step_deg):
    """How far the roll turns, each way, with the tool held still in the straight pipe."""
    sc = load_scenario("straight_roll")
    arm, pipe, targets = base_frame_targets(sc)
    X0 = targets[0].copy()
    r0 = sc.targets.roll_start
    out = {}
    for sign in (1.0, -1.0):
        reached, q, X_prev, clear = 0.0, None, None, np.inf
        for roll in np.radians(np.arange(0.0, 180.0 + step_deg, step_deg)):
            c, s = np.cos(sign * roll - r0), np.sin(sign * roll - r0)
            X = X0.copy()
            X[:3, :3] = X0[:3, :3] @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
            res, _ = tracking_step(
                arm, X, np.zeros(arm.nq) if q is None else q, X_prev,
                pipe=pipe, clearance_margin=sc.controller.clearance_margin,
            )  # fmt: skip
            if not res.success:
                break
            reached, q, X_prev, clear = roll, res.q, X, min(clear, res.clearance)
        out[sign] = (np.degrees(reached), 1e3 * clear)
    return out


def table_iv():
    """One pipe target, cold start: the curved pipe's last waypoint (as the bench)."""
    sc = load_scenario("curved_pipe")
    arm, pipe, targets = base_frame_targets(sc)
    margin = sc.controller.clearance_margin
    res = solve(arm, targets[-1], pipe=pipe, clearance_margin=margin)
    times = []
    for _ in range(20):
        t0 = time.perf_counter()
        solve(arm, targets[-1], pipe=pipe, clearance_margin=margin)
        times.append(time.perf_counter() - t0)
    return res, np.var(np.degrees(res.q)), 1e3 * np.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--roll-step", type=float, default=1.0, help="deg between roll targets")
    args = parser.parse_args(argv)
    print(
        f"{'scenario':14} {'n':>3} {'conv':>6} {'max step':>9} {'min clr':>8} {'max|q|':>7}"
        f" {'var':>6} {'t first':>8} {'t med':>7} {'t p95':>7} {'substeps':>8}"
    )
    print(f"{'':14} {'':>3} {'':>6} {'deg':>9} {'mm':>8} {'deg':>7} {'deg2':>6} {'ms':>8}"
          f" {'us':>7} {'us':>7}")  # fmt: skip
    for name in PIPE_SCENARIOS:
        r = tracked(name)
        print(
            f"{r['scenario']:14} {r['n']:3d} {100 * r['converged']:5.1f}% {r['max_step_deg']:9.2f}"
            f" {r['min_clearance_mm']:8.2f} {r['max_abs_q_deg']:7.1f} {r['var_median_deg2']:6.0f}"
            f" {r['t_first_ms']:8.2f} {r['t_median_us']:7.0f} {r['t_p95_us']:7.0f}"
            f" {r['substeps']:8d}"
        )
    for sign, (reached, clear) in roll_range(args.roll_step).items():
        print(
            f"straight_roll, tool still: roll reachable to {'+' if sign > 0 else '-'}{reached:.0f}"
            f" deg in {args.roll_step:g} deg steps (min clearance {clear:.2f} mm)"
        )
    res, var, t_ms = table_iv()
    print(
        f"Table IV-like (curved_pipe last waypoint, cold): {res.status.value}, variance"
        f" {var:.2f} deg^2 (paper SCFABRIK 13.96), {t_ms:.2f} ms median of 20 (paper 43.6 ms)"
    )


if __name__ == "__main__":
    main()
