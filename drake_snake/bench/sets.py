"""The bench's target sets and arms (fixed seeds), and how many targets each section uses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.pipe import Pipe

__all__ = [
    "FULL",
    "MODULE_COUNTS",
    "PATH_POINTS",
    "QUICK",
    "SEEDS",
    "Sizes",
    "free_arm",
    "random_set",
    "scaling_arm",
    "smooth_path",
    "wide_arm",
]

MODULE_COUNTS = (5, 10, 20, 50, 100)
#: points of the smooth path; a run with fewer path steps takes the first ones, so
#: that the step between consecutive targets is the same in every run
PATH_POINTS = 200
#: the seed of each target set (a mode's cold set adds the mode's index to "cold")
SEEDS = {
    "cold": 100,
    "random": 100,
    "path": 11,
    "table_iii": 300,
    "scaling": 500,
    "warm_up": 900,
}


@dataclass(frozen=True)
class Sizes:
    """How many targets each section uses; Drake IK gets fewer in the all-methods tables."""

    cold: int  # per mode, SCFABRIK and Drake IK on the same targets
    random: int
    random_drake: dict
    path_steps: int
    path_drake_steps: dict
    pipe_waypoints: int | None  # None: all of a scenario's waypoints
    pipe_drake_stride: dict  # Drake IK tracks every k-th waypoint (and the last)
    table_iii: int
    table_iv_repeats: int
    scaling: int
    module_counts: tuple = MODULE_COUNTS
    #: the insertion section: gauntlet pipes (besides the two-bend one) and repeats
    insertion_pipes: int = 5
    insertion_repeats: int = 3


QUICK = Sizes(
    cold=30,
    random=12,
    random_drake={"drake_ik_lean": 3, "drake_ik_snopt": 3, "drake_ik_ipopt": 2},
    path_steps=12,
    path_drake_steps={"drake_ik_lean": 12, "drake_ik_snopt": 4, "drake_ik_ipopt": 2},
    pipe_waypoints=4,
    pipe_drake_stride={"drake_ik_lean": 2, "drake_ik_snopt": 2, "drake_ik_ipopt": 4},
    table_iii=10,
    table_iv_repeats=1,
    scaling=4,
    insertion_pipes=2,
    insertion_repeats=3,
)
FULL = Sizes(
    cold=1000,
    random=1000,
    random_drake={"drake_ik_lean": 200, "drake_ik_snopt": 200, "drake_ik_ipopt": 100},
    path_steps=200,
    path_drake_steps={"drake_ik_lean": 200, "drake_ik_snopt": 200, "drake_ik_ipopt": 30},
    pipe_waypoints=None,
    pipe_drake_stride={"drake_ik_lean": 2, "drake_ik_snopt": 2, "drake_ik_ipopt": 10},
    table_iii=300,
    table_iv_repeats=20,
    scaling=20,
)


def random_set(arm, count, seed, sample_arm=None):
    """Tool poses X_BT of joint vectors uniform within ``sample_arm``'s limits (default
    ``arm``'s): reachable by construction when ``sample_arm`` is ``arm``."""
    src = arm if sample_arm is None else sample_arm
    if src.nq != arm.nq:
        raise ValueError(f"sample_arm has {src.nq} joints, arm {arm.nq}")
    rng = np.random.default_rng(seed)
    Q = rng.uniform(src.q_lower, src.q_upper, size=(int(count), src.nq))
    return [arm.fk(q) for q in Q]


def smooth_path(arm, steps, seed=SEEDS["path"]):
    """A smooth tool path: FK of a slow joint-space sinusoid within 60 % of the limits."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, arm.nq)
    freq = rng.uniform(0.5, 1.5, arm.nq)
    t = np.linspace(0.0, 2 * np.pi, int(steps))
    mid = 0.5 * (arm.q_upper + arm.q_lower)
    amp = 0.6 * 0.5 * (arm.q_upper - arm.q_lower)
    return [arm.fk(mid + amp * np.sin(freq * ti + phase)) for ti in t]


def free_arm(n_modules=10, link_length=0.2, link_radius=0.0275):
    """The paper's arm without joint limits (§5.1 compares the methods this way)."""
    return SnakeArm(n_modules, link_length, link_radius, -math.pi, math.pi)


def wide_arm(n_modules=10):
    """The paper's arm with +-100 deg limits: its poses are mostly out of the +-45 deg
    arm's joint range but within its reach (hard targets that run every attempt)."""
    lim = math.radians(100.0)
    return SnakeArm(n_modules, 0.2, 0.0275, -lim, lim)


def scaling_arm(n_modules):
    """An arm of ``n_modules`` 0.2 m modules with the paper's radius and +-45 deg limits."""
    lim = math.radians(45.0)
    return SnakeArm(n_modules, 0.2, 0.0275, -lim, lim)


#: the insertion pipes' mouth: on the feed axis, this far ahead of the base (m), and
#: the arm's feed range (0 to it)
INSERTION_MOUTH_X = 2.1


def two_bend_pipe():
    """The insertion scenario's pipe in B: mouth 2.1 m ahead on the feed axis, 0.6 m
    straight, 60 deg left, 0.7 m, 50 deg up, corners of radius 0.5 m; bore 70 mm."""
    m = np.array([INSERTION_MOUTH_X, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([math.cos(math.radians(60)), math.sin(math.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * math.cos(math.radians(50)), math.sin(math.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.5)


def fed_gauntlet_pipes(count, seed=7):
    """(family, Pipe) of ``count`` gauntlet pipes (the families in turn, generated with
    ``seed``, not the certified set), each turned and moved so that its mouth is 2.1 m
    ahead on the feed axis and it enters along it."""
    from drake_snake.gauntlet import generate
    from drake_snake.rotation import smallest_rotation

    out = []
    for g in generate(count, seed=seed):
        c = np.asarray(g.centerline, dtype=float)
        R = smallest_rotation(c[1] - c[0], [1.0, 0.0, 0.0])
        pts = (c - c[0]) @ R.T + [INSERTION_MOUTH_X, 0.0, 0.0]
        out.append((g.family, Pipe(pts, g.radius, g.blend_radius)))
    return out
