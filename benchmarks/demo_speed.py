"""Real-time factor of the demo (the curved-pipe scenario, recorded as ``make demo`` does).

Runs the scenario several times in one process, each with a fresh station, Meshcat and
recording (the first run also loads the compiled kernels, so it is reported apart),
and prints each run's simulated / wall-clock time and simulated / CPU time, the median
and best of the later runs, and the machine's load average before and after. The
wall-clock factor depends on how busy the machine is; the CPU one much less.

    .venv/bin/python benchmarks/demo_speed.py [--runs 5] [--scenario curved_pipe]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

from drake_snake.demo import run_scenario
from drake_snake.scenario import load_scenario
from drake_snake.visualization import make_meshcat


def _load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs after the first")
    ap.add_argument("--scenario", default="curved_pipe")
    args = ap.parse_args(argv)
    if args.runs < 1:
        raise ValueError(f"--runs must be >= 1, got {args.runs}")
    print(f"load average (1, 5, 15 min) before: {_load()} on {os.cpu_count()} CPUs")
    wall, cpu = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.runs + 1):
            s = run_scenario(
                load_scenario(args.scenario),
                html_path=Path(tmp) / "replay.html",
                meshcat=make_meshcat(),
                progress=False,
            )
            label = "first (kernels load)" if k == 0 else f"run {k}"
            print(
                f"{label:>20s}: {s['duration_s']:.3g} s simulated, "
                f"wall x{s['real_time_factor']:.2f} ({s['wall_time_s']:.3f} s), "
                f"CPU x{s['real_time_factor_cpu']:.2f}"
                f" ({s['cpu_time_s']:.3f} s); tool error "
                f"{s['max_tool_position_error_m'] * 1e3:.4g} mm, wall clearance "
                f"{s['min_wall_clearance_m'] * 1e3:.4g} mm",
                flush=True,
            )
            if k > 0:
                wall.append(s["real_time_factor"])
                cpu.append(s["real_time_factor_cpu"])
    print(
        f"real-time factor over {args.runs} runs: wall median x{statistics.median(wall):.2f} "
        f"(best x{max(wall):.2f}), CPU median x{statistics.median(cpu):.2f} "
        f"(best x{max(cpu):.2f})"
    )
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
