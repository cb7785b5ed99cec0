"""The pipe gauntlet tracked with drake_snake.track: the table per method and mode.

    .venv/bin/python benchmarks/gauntlet_bench.py [--methods scfabrik fabrik ...]
        [--modes pose pointing] [--every 1] [--margin 0.005] [--json out.json]

Reads the certified set (drake_snake/data/gauntlet.npz, made by
benchmarks/gauntlet_certify.py) and runs every pipe's certified waypoints through
track() from the straight arm. Columns: waypoints CONVERGED and clear by dense sampling
(drake_snake.gauntlet.dense_clearance, not the solver's own measure) with the margin,
pipes with every waypoint so, cold starts (the first waypoint) clear, the largest joint
step between consecutive configurations (the dense path when track() reports one),
pipes with a step over 3 deg, the minimum clearance, configurations inside the wall,
time per tracking step (median / p95, the cold start excluded), extra sub-step solves,
and the median ratio of the Eq. 6 variance to the certifier's least-variance answer.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from drake_snake.gauntlet import evaluate, load_certified, summarise

COLUMNS = (
    ("ok_frac", "ok %", lambda v: f"{100 * v:.1f}"),
    ("pipes_all_ok", "pipes ok", str),
    ("cold_frac", "cold %", lambda v: f"{100 * v:.1f}"),
    ("max_step_deg", "max step deg", lambda v: f"{v:.1f}"),
    ("steps_over_3deg", "pipes >3deg", str),
    ("min_clear_mm", "min clear mm", lambda v: f"{v:.1f}"),
    ("contacts", "in wall", str),
    ("t_med_ms", "t med ms", lambda v: f"{v:.2f}"),
    ("t_p95_ms", "t p95 ms", lambda v: f"{v:.2f}"),
    ("substeps", "substeps", str),
    ("var_ratio_med", "var/min", lambda v: f"{v:.2f}"),
)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--methods", nargs="+", default=["scfabrik"])
    ap.add_argument("--modes", nargs="+", default=["pose", "pointing"])
    ap.add_argument("--every", type=int, default=1, help="run every k-th pipe")
    ap.add_argument("--margin", type=float, default=0.005)
    ap.add_argument("--json", default=None)
    ap.add_argument("--data", default=None, help="certified set (default: the package's)")
    a = ap.parse_args(argv)
    cert = load_certified(a.data)
    idx = list(range(0, len(cert["pipes"]), a.every))
    out = []
    print(f"# load {os.getloadavg()}", flush=True)
    head = ["method", "mode", "pipes", "wps"] + [c[1] for c in COLUMNS]
    print(" | ".join(head), flush=True)
    for method in a.methods:
        for mode in a.modes:
            t0 = time.time()
            rows = evaluate(cert, mode=mode, method=method, margin=a.margin, pipes=idx)
            s = summarise(rows)
            cells = [method, mode, str(s["pipes"]), str(s["waypoints"])]
            cells += [fmt(s[k]) for k, _, fmt in COLUMNS]
            print(" | ".join(cells) + f"   ({time.time() - t0:.0f} s) {s['statuses']}", flush=True)
            worst = sorted(rows, key=lambda r: (r["ok"] - r["n"], -r["max_step"]))[:5]
            for r in worst:
                print(f"    {r['pipe']}: ok {r['ok']}/{r['n']} max step "
                      f"{np.degrees(r['max_step']):.1f} deg, min clear "
                      f"{1e3 * r['min_clearance']:.1f} mm, cold {r['cold_clear']}, "
                      f"{r['worst_status']}", flush=True)  # fmt: skip
            out.append({"method": method, "mode": mode, **s,
                        "per_pipe": [{k: v for k, v in r.items() if k not in ("times", "var_ratio")}
                                     for r in rows]})  # fmt: skip
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
