"""Hold the station's target fixed at every fifth waypoint of every shipped scenario.

For each scenario one station is built with its target input exported
(``MakeSnakeStation(..., target_source=False)``) and reused: per waypoint the context
is reset, the input fixed at the waypoint from t = 0 (a jump from the first
waypoint's start, as a teleoperation device or a planner would give it) and the
plant simulated for ``--rest`` seconds. Printed per waypoint: whether the simulator
raised, the plant's tool position and orientation error against the target, and
whether the controller reports the command converged.

    python benchmarks/held_targets.py [--rest 10] [--every 5] [scenario ...]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from drake_snake import load_scenario
from drake_snake.controller import STATUS_INDEX
from drake_snake.resources import diagrams_dir
from drake_snake.station import MakeSnakeStation


def rotation_angle(R):
    return math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0))))


def held(station, simulator, value, rest):
    """Reset, fix the target input at ``value`` and simulate ``rest`` s; returns
    (error or None, time reached)."""
    context = simulator.get_mutable_context()
    context.SetTime(0.0)
    station.SetDefaultContext(context)
    port = station.GetInputPort(
        "depth_desired" if station.HasInputPort("depth_desired") else "X_WT_desired"
    )
    port.FixValue(context, value)
    simulator.Initialize()
    try:
        simulator.AdvanceTo(rest)
    except RuntimeError as exc:
        return str(exc).splitlines()[0], context.get_time()
    return None, context.get_time()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--rest", type=float, default=10.0)
    ap.add_argument("--every", type=int, default=5)
    args = ap.parse_args(argv)
    names = args.scenarios or sorted(p.stem for p in diagrams_dir().glob("*.yaml"))
    print(
        "| scenario | waypoint | simulator | position error (mm) | orientation error (deg) "
        "| converged | wall time (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in names:
        scenario = load_scenario(diagrams_dir() / f"{name}.yaml")
        station = MakeSnakeStation(scenario, target_source=False)
        simulator = Simulator(station)
        insertion = scenario.targets.kind == "insertion"
        targets = np.asarray(scenario.make_targets())
        values = scenario.make_depths() if insertion else targets
        for i in range(0, len(values), args.every):
            value = np.array([values[i]]) if insertion else RigidTransform(values[i])
            t0 = time.perf_counter()
            err, t = held(station, simulator, value, args.rest)
            wall = time.perf_counter() - t0
            ctx = simulator.get_context()
            X = station.tool_pose(ctx)
            status = station.GetOutputPort("controller_status").Eval(ctx)
            dp = 1e3 * np.linalg.norm(X[:3, 3] - targets[i][:3, 3])
            dr = math.degrees(rotation_angle(targets[i][:3, :3].T @ X[:3, :3]))
            sim = "ok" if err is None else f"FAILED at {t:.3f} s"
            conv = int(status[STATUS_INDEX["converged"]])
            print(
                f"| {name} | {i} | {sim} | {dp:.4f} | {dr:.4f} | {conv} | {wall:.1f} |", flush=True
            )


if __name__ == "__main__":
    main()
