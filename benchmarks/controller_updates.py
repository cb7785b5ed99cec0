"""The time of every controller update over a closed-loop run (the demo's curved pipe,
a gauntlet path and the two insertion scenarios, position and pose, by default),
measured around each periodic update of ScfabrikController and InsertionController.

    python benchmarks/controller_updates.py [scenario ...] [--no-warm-up]

``--no-warm-up`` builds the controllers without :func:`drake_snake.warmup.warm_up`
(what the first update of a fallback then costs). Prints per scenario the number of
updates, their median, p95, p99 and maximum (ms, wall clock and the thread's CPU time: on a
busy machine the wall clock also counts the time the thread waited for a core) and
when the slowest one ran; then whether the slow ones were the process or the machine:
how many updates took over 5 ms of wall clock, how many of those the kernel preempted
(an involuntary context switch of the thread during the update, getrusage) and how
many ran the garbage collector, and the slowest update that was not preempted.
"""

from __future__ import annotations

import argparse
import gc
import os
import resource
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_snake import controller as _controller
from drake_snake import load_scenario
from drake_snake.station import MakeSnakeStation


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "scenarios",
        nargs="*",
        default=["curved_pipe", "gauntlet_helix", "insertion", "insertion_pose"],
    )
    ap.add_argument("--no-warm-up", action="store_true")
    args = ap.parse_args(argv)
    if args.no_warm_up:
        _controller.warm_up = lambda: None
    times = []
    gc_runs = [0]
    gc.callbacks.append(lambda phase, info: gc_runs.__setitem__(0, gc_runs[0] + (phase == "start")))
    for cls in (_controller.ScfabrikController, _controller.InsertionController):
        original = cls._update

        def timed(self, context, state, _original=original):
            s0, g0 = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw, gc_runs[0]
            t0, c0 = time.perf_counter(), time.thread_time()
            out = _original(self, context, state)
            wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
            switches = resource.getrusage(resource.RUSAGE_THREAD).ru_nivcsw - s0
            times.append((wall, context.get_time(), cpu, switches, gc_runs[0] - g0))
            return out

        cls._update = timed
    print(f"load {os.getloadavg()[0]:.2f}; warm-up {'off' if args.no_warm_up else 'on'}")
    for name in args.scenarios:
        scenario = load_scenario(name)
        t0 = time.perf_counter()
        station = MakeSnakeStation(scenario)
        build = time.perf_counter() - t0
        simulator = Simulator(station)
        simulator.Initialize()
        del times[:]
        simulator.AdvanceTo(scenario.duration())
        for label, k in (("wall", 0), ("CPU", 2)):
            dt = np.array([row[k] for row in times]) * 1e3
            worst = int(np.argmax(dt))
            print(
                f"{name} ({label}): built in {build:.2f} s; {dt.size} updates, median "
                f"{np.median(dt):.3f} ms, p95 {np.percentile(dt, 95):.3f} ms, "
                f"p99 {np.percentile(dt, 99):.3f} ms, max "
                f"{dt[worst]:.3f} ms (t = {times[worst][1]:.2f} s)",
                flush=True,
            )
        T = np.array(times)
        slow = T[:, 0] > 5e-3
        preempted = T[:, 3] > 0
        calm = T[~preempted, 0] * 1e3
        print(
            f"{name}: {int(slow.sum())} updates over 5 ms wall, {int((slow & preempted).sum())} "
            f"of them preempted, {int((slow & (T[:, 4] > 0)).sum())} ran the garbage "
            f"collector; the slowest update not preempted {calm.max() if calm.size else 0:.3f} ms",
            flush=True,
        )


if __name__ == "__main__":
    main()
