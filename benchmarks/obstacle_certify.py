"""Certify the obstacle gauntlet independently of SCFABRIK: Drake InverseKinematics + SNOPT.

    .venv/bin/python benchmarks/obstacle_certify.py [--count 120] [--seed 0] [--jobs 1]

For every case of drake_snake.obstacle_gauntlet.family in position, pointing and pose
mode, the paper arm's MultibodyPlant (drake_snake.model.add_arm) is asked for a
configuration that meets the target (position, and the pointing or the pose as
tool-fixed points seen from the target frame, as benchmarks/gauntlet_certify.py poses
them) and keeps every sampled point of every link at least its radius + the margin +
EXTRA on the free side of the wall's plane. Feasibility decides: constraints-only SNOPT
solves from several starts in turn (the configuration the target is the FK of, the
free answer, the straight arm, the free answer's joint angles negated, then random
perturbations of the first), then a continuation that moves the wall in steps from
where the generating configuration clears it. A case is certified
when an answer meets the target to the default tolerances (1e-5 m, 0.01 deg) by the
arm's FK and its sampled clearance (drake_snake.obstacle_gauntlet.sampled_clearance)
is at least the margin + EXTRA / 2 (so that the margin + 1e-6 m is feasible too);
otherwise it is dropped. Writes drake_snake/data/obstacle_gauntlet.npz.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time

import numpy as np
from gauntlet_certify import TOL_ORIENTATION, TOL_POSITION, Certifier
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drake_snake.arm import SnakeArm
from drake_snake.obstacle_gauntlet import (
    CERTIFIED_PATH,
    DEFAULT_COUNT,
    DEFAULT_SEED,
    family,
    sampled_clearance,
)
from drake_snake.solvers import orientation_error
from drake_snake.solvers.types import MODES

#: the wall is posed this much (m) beyond the margin
EXTRA = 1e-4
RESTARTS = 12
PERTURBATION = 0.3  # rad
#: the continuation's steps of the wall
WALL_STEPS = 8


class ObstacleCertifier(Certifier):
    """Drake IK with a half-space wall on the sampled body of the paper arm."""

    def wall_constraint(self, point, normal, offset):
        """g(q) = (P - point) . normal - radius - offset >= 0 per sampled point."""
        n = np.asarray(normal, float)

        def values(q_plant):
            P, J = self._points(q_plant)
            g = (P - point) @ n - self.radii - offset
            return g, np.einsum("i,mij->mj", n, J)

        def fn(x):
            if x.dtype == object:
                xv = ExtractValue(x).reshape(-1)
                g, dg = values(xv)
                return InitializeAutoDiff(g, dg @ ExtractGradient(x))
            return values(np.asarray(x, float))[0]

        return fn

    def solve_wall(self, X, mode, q_guess, point, normal, offset):
        """One constraints-only SNOPT solve from q_guess; q (SnakeArm order) or None."""
        ik = InverseKinematics(self.plant, self.plant.CreateDefaultContext(), True)
        world = self.plant.world_frame()
        p = X[:3, 3]
        ik.AddPositionConstraint(self.tool, np.zeros(3), world, p - 2e-6, p + 2e-6)
        if mode != "position":
            d = float(np.mean(self.lengths))
            X_WA = RigidTransform(RotationMatrix(X[:3, :3]), p)
            w = 0.3 * TOL_ORIENTATION * d
            ik.AddPositionConstraint(self.tool, [d, 0.0, 0.0], world, X_WA,
                                     [-2.0 * d, -w, -w], [2.0 * d, w, w])  # fmt: skip
            if mode == "pose":
                lo, hi = [-2.0 * d, -2.0 * d, -w], [2.0 * d, 2.0 * d, w]
                ik.AddPositionConstraint(self.tool, [0.0, d, 0.0], world, X_WA, lo, hi)
        prog = ik.prog()
        qv = ik.q()
        m = len(self.radii)
        prog.AddConstraint(self.wall_constraint(point, normal, offset), np.zeros(m),
                           np.full(m, np.inf), qv)  # fmt: skip
        prog.SetInitialGuess(qv, self.to_plant(q_guess))
        res = self.solver.Solve(prog, None, self.options)
        self.solves += 1
        q = self.to_arm(res.GetSolution(qv))
        if not np.all(np.isfinite(q)):
            return None
        return np.clip(q, self.arm.q_lower, self.arm.q_upper)

    def check_wall(self, X, mode, q, point, normal, margin):
        T = self.arm.fk(q)
        if np.linalg.norm(T[:3, 3] - X[:3, 3]) > TOL_POSITION:
            return False
        if mode != "position" and orientation_error(mode, T[:3, :3], X[:3, :3]) > TOL_ORIENTATION:
            return False
        return sampled_clearance(self.arm, q, point, normal, samples=64) >= margin + 0.5 * EXTRA


def certify_case(args):
    """(mode, index, feasible, q, solves, seconds) of one case."""
    mode, index, X, point, normal, margin, q_gen, q_free, seed = args
    t0 = time.perf_counter()
    cert = _certifier()
    cert.solves = 0
    arm = cert.arm
    offset = margin + EXTRA
    rng = np.random.default_rng([seed, index, MODES.index(mode)])
    # the free answer's bends turned the other way: a start far from the free shape
    starts = [q_gen, q_free, np.zeros(arm.nq), arm.clip(-np.asarray(q_free))]
    starts += [arm.clip(q_gen + rng.normal(0.0, PERTURBATION, arm.nq)) for _ in range(RESTARTS)]
    for q0 in starts:
        q = cert.solve_wall(X, mode, q0, point, normal, offset)
        if q is not None and cert.check_wall(X, mode, q, point, normal, margin):
            return mode, index, True, q, cert.solves, time.perf_counter() - t0
    # continuation: the wall moved in from where the generating configuration clears it
    c0 = sampled_clearance(arm, q_gen, point, normal, samples=64) - offset
    q = q_gen
    for j in range(1, WALL_STEPS + 1):
        shift = c0 * (1.0 - j / WALL_STEPS) if c0 < 0.0 else 0.0
        qn = cert.solve_wall(X, mode, q, point + shift * np.asarray(normal), normal, offset)
        if qn is not None:
            q = qn
    if cert.check_wall(X, mode, q, point, normal, margin):
        return mode, index, True, q, cert.solves, time.perf_counter() - t0
    return mode, index, False, np.full(arm.nq, np.nan), cert.solves, time.perf_counter() - t0


_CERT = {}


def _certifier():
    if "cert" not in _CERT:
        _CERT["cert"] = ObstacleCertifier(SnakeArm.paper())
    return _CERT["cert"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=DEFAULT_COUNT)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", default=str(CERTIFIED_PATH))
    a = ap.parse_args(argv)
    from drake_snake.solvers.solver import solve

    arm = SnakeArm.paper()
    work, cases = [], {}
    for mode in MODES:
        cases[mode] = list(family(arm, mode, a.count, a.seed))
        for i, (X, point, normal, margin, q_gen) in enumerate(cases[mode]):
            q_free = solve(arm, X, mode=mode).q
            work.append((mode, i, X, point, normal, margin, q_gen, q_free, a.seed))
    feasible = {m: np.zeros(a.count, bool) for m in MODES}
    Q = {m: np.full((a.count, arm.nq), np.nan) for m in MODES}
    t0 = time.time()
    with multiprocessing.get_context("fork").Pool(a.jobs) as pool:
        for mode, i, ok, q, solves, sec in pool.imap_unordered(certify_case, work):
            feasible[mode][i], Q[mode][i] = ok, q
            print(f"{mode} {i:3d}: {'certified' if ok else 'not certified'}  {solves} solves, "
                  f"{sec:.2f} s  ({time.time() - t0:.0f} s)", flush=True)  # fmt: skip
    data = {"seed": a.seed, "count": a.count, "extra": EXTRA}
    for mode in MODES:
        data[f"{mode}_X"] = np.array([c[0] for c in cases[mode]])
        data[f"{mode}_point"] = np.array([c[1] for c in cases[mode]])
        data[f"{mode}_normal"] = np.array([c[2] for c in cases[mode]])
        data[f"{mode}_margin"] = np.array([c[3] for c in cases[mode]])
        data[f"{mode}_feasible"] = feasible[mode]
        data[f"{mode}_q"] = Q[mode]
        print(f"{mode}: {feasible[mode].sum()}/{a.count} cases certified")
    tmp = f"{a.out}.tmp.npz"
    np.savez_compressed(tmp, **data)
    os.replace(tmp, a.out)
    print(f"wrote {a.out} in {time.time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
