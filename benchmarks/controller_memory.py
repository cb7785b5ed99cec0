"""Memory of ScfabrikController over many updates: RSS before and after (should be flat).

The controller closes a loop through SceneGraph on its own command
(``drake_snake.station.add_kinematic_loop``, as in the fault tests: the arm in a
straight pipe with the wall's pieces queried every update) and tracks a target that
moves every update, so every update solves, steps at the rate limit or holds, and
queries SceneGraph.

    .venv/bin/python benchmarks/controller_memory.py [--updates 100000]

Prints the resident set size after warm-up and at checkpoints, and the growth per
1000 updates between the first checkpoint and the last.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import psutil
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_snake import SnakeArm
from drake_snake.pipe import Pipe
from drake_snake.station import add_kinematic_loop

DT = 0.01


class MovingTarget(LeafSystem):
    """The tool pose of a slowly swaying configuration inside the pipe."""

    def __init__(self, arm):
        super().__init__()
        self._arm = arm
        self.DeclareAbstractOutputPort(
            "X_WT",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc,
            prerequisites_of_calc={self.time_ticket()},
        )

    def _calc(self, context, output):
        t = context.get_time()
        q = np.zeros(self._arm.nq)
        for k in range(5, self._arm.n_modules):
            q[2 * k] = math.radians(3.0) * math.sin(0.7 * t + k)
            q[2 * k + 1] = math.radians(2.0) * math.cos(0.5 * t + k)
        output.set_value(RigidTransform(self._arm.X_WB @ self._arm.fk(q)))


def build():
    arm = SnakeArm.paper()
    pipe = Pipe([[0.3, 0.0, 0.0], [2.6, 0.0, 0.0]], 0.14)
    builder = DiagramBuilder()
    c, plant, _ = add_kinematic_loop(builder, arm, pipe, DT)
    target = builder.AddSystem(MovingTarget(arm))
    builder.Connect(target.get_output_port(), c.get_X_WT_desired_input_port())
    return builder.Build(), plant


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=100_000)
    args = ap.parse_args(argv)
    proc = psutil.Process()
    diagram, _plant = build()
    sim = Simulator(diagram)
    sim.Initialize()
    sim.AdvanceTo(1000 * DT)  # warm-up: numba, caches, the geometry index
    rss0 = proc.memory_info().rss
    print(f"after 1000 warm-up updates: RSS {rss0 / 2**20:.1f} MiB")
    checkpoints = sorted({args.updates // 10, args.updates // 2, args.updates})
    start = time.perf_counter()
    marks = []
    for n in checkpoints:
        sim.AdvanceTo((1000 + n) * DT)
        rss = proc.memory_info().rss
        marks.append((n, rss))
        print(
            f"after {n:7d} more updates: RSS {rss / 2**20:.1f} MiB "
            f"({(rss - rss0) / 2**20:+.2f} MiB; {time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    (n1, r1), (n2, r2) = marks[0], marks[-1]
    per_k = (r2 - r1) / max(n2 - n1, 1) * 1000
    print(f"growth between {n1} and {n2} updates: {per_k / 1024:.2f} KiB per 1000 updates")


if __name__ == "__main__":
    main()
