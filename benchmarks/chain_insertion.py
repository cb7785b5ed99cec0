"""Follow-the-leader insertion of a SerialChain on a base feed: the corpus's fed
alternating snake (12 single-axis joints 0.06 m apart, each frame rolled 90 deg from
the last) along a bent pipe, per mode: success, exact fits, plan time per depth,
deviation from the swept path, the independent sampled clearance, the largest joint step.

    .venv/bin/python benchmarks/chain_insertion.py [--step 0.005]

The peer, in the same run, is the paper arm (10 Hooke modules) inserted along the
two-bend pipe of ``benchmarks/insertion.py`` at the same depth step.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from drake_snake import Pipe, SnakeArm, insert
from drake_snake.gauntlet import dense_clearance
from drake_snake.model import read_arm
from drake_snake.resources import add_package

MARGIN = 0.002


def fed_snake():
    plant = MultibodyPlant(time_step=0.0)
    from pydrake.geometry import SceneGraph

    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    parser = Parser(plant)
    add_package(parser.package_map())
    (inst,) = parser.AddModels(url="package://drake_snake/corpus/fed_alternating_snake.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("rail", inst))
    plant.Finalize()
    return read_arm(plant, inst, scene_graph=scene_graph, feed_joint="insert")


def bent_pipe():
    """Mouth 0.8 m ahead, 0.3 m straight, 45 deg left, then 40 deg up (R = 0.5 m)."""
    m = np.array([0.8, 0.0, 0.0])
    c1 = m + [0.3, 0.0, 0.0]
    d1 = np.array([math.cos(math.radians(45)), math.sin(math.radians(45)), 0.0])
    c2 = c1 + 0.45 * d1
    d2 = np.r_[d1[:2] * math.cos(math.radians(40)), math.sin(math.radians(40))]
    return Pipe([m, c1, c2, c2 + 0.3 * d2], 0.05, blend_radius=0.5)


def two_bend_pipe():
    m = np.array([2.1, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.5)


def row(name, arm, pipe, depths, mode, roll):
    insert(arm, pipe, depths, mode=mode, roll=roll, clearance_margin=MARGIN)  # warm-up
    t0 = time.perf_counter()
    res = insert(arm, pipe, depths, mode=mode, roll=roll, clearance_margin=MARGIN)
    wall = time.perf_counter() - t0
    dense = min(
        dense_clearance(arm, pipe.transformed(_shift(f)), q)
        for f, q in zip(res.feed, res.q, strict=True)
    )
    ok = sum(s.value == "converged" for s in res.status)
    print(
        f"| {name} | {mode} | {ok}/{depths.size} | {int(res.on_path.sum())} | "
        f"{1e3 * np.median(res.plan_time):.2f} | {1e3 * wall / depths.size:.2f} | "
        f"{1e3 * res.max_deviation:.1f} | {1e3 * dense:.1f} | "
        f"{math.degrees(res.max_joint_step):.2f} |"
    )


def _shift(f):
    X = np.eye(4)
    X[0, 3] = -f
    return X


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--step", type=float, default=0.005, help="depth step (m)")
    args = ap.parse_args()
    chain = fed_snake()
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    print(f"load {os.getloadavg()[0]:.2f}, depth step {1e3 * args.step:g} mm, margin 2 mm")
    print("| arm | mode | converged | exact | plan ms (median) | ms/depth (call) | "
          "deviation mm | dense clearance mm | max joint step deg |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for mode in ("position", "pointing", "pose"):
        roll = -math.pi / 2 if mode == "pose" else None  # the chain's own roll
        row("fed_alternating_snake", chain, bent_pipe(), np.arange(0.0, 0.70, args.step),
            mode, roll)  # fmt: skip
        row("paper arm", arm, two_bend_pipe(), np.arange(0.0, 2.0, args.step), mode, None)
    print(f"load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
