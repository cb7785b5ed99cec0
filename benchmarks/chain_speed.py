"""SCFABRIK on every model of the corpus (any snake robot, read from its plant) beside a
paper-convention Hooke arm of the same joint count, in one run.

    .venv/bin/python benchmarks/chain_speed.py [--count 300]

Per corpus model (models/corpus/, loaded by package:// URL into a MultibodyPlant and
read by drake_snake.read_arm) and mode: the success on FK-random targets within the
limits (CONVERGED at 0.01 mm / 0.01 deg, each success confirmed by the plant's own FK),
false successes, the median and p95 solve time, and the ratio of the median to that of
a SnakeArm (Hooke modules, the fast kernels) with as many joints (an odd count: one
joint fewer), 0.1 m links and +-45 deg, on its own FK-random targets, timed in the same
run; and Drake's InverseKinematics + SNOPT on the model's own plant (the first
--drake-count of the same targets, from the straight arm slightly bent as ours, at half
the tolerances with the settings of the package's lean Drake IK baseline, judged by the
plant's FK at our tolerances): success and median beside ours; and damped least
squares on the chain's own Jacobian (method "dls", the first --dls-count targets,
confirmed by the plant's FK). Cold starts, fixed seeds.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_snake import SnakeArm, Solver, read_arm
from drake_snake.resources import add_package

CORPUS = {
    "alternating_snake_16.urdf": {},
    "welded_snake_16.urdf": {},
    "paper_arm_universal.sdf": {"default_limits": (-np.pi / 4, np.pi / 4)},
    "cad_arm_7.sdf": {},
    "pitch_first_arm.sdf": {},
    "fed_alternating_snake.sdf": {"feed_joint": "insert"},
}
MODES = ("position", "pointing", "pose")


def load(name, kwargs):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(), builder)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=f"package://drake_snake/corpus/{name}")
    root = "rail" if plant.HasBodyNamed("rail", instance) else "base"
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(root, instance))
    plant.Finalize()
    return plant, instance, read_arm(plant, instance, scene_graph=scene_graph, **kwargs)


def run(arm, mode, count, seed, plant=None, instance=None, method="scfabrik"):
    """(success fraction, false successes, median us, p95 us) of cold solves."""
    from drake_snake.solvers.kinematics import orientation_error

    solver = Solver(arm, mode=mode, method=method)
    rng = np.random.default_rng(seed)
    Xs = [arm.fk(rng.uniform(arm.q_lower, arm.q_upper)) for _ in range(count)]
    for X in Xs[:3]:
        solver.solve(X)  # compiled, warm caches
    times, ok, false = [], 0, 0
    ctx = plant.CreateDefaultContext() if plant is not None else None
    R_align = getattr(arm, "tool_alignment", np.eye(3))
    for X in Xs:
        t0 = time.perf_counter()
        r = solver.solve(X)
        times.append(time.perf_counter() - t0)
        if r.status.name != "CONVERGED":
            continue
        ok += 1
        if plant is None:
            T = arm.fk(r.q)
        else:
            x = np.concatenate([[0.0], r.q]) if arm.has_feed else r.q
            plant.SetPositions(ctx, instance, x)
            X_WT = plant.CalcRelativeTransform(
                ctx, plant.world_frame(), plant.GetFrameByName("tool", instance)
            ).GetAsMatrix4()
            T = np.linalg.inv(arm.X_WB) @ X_WT
        e_p = np.linalg.norm(T[:3, 3] - X[:3, 3])
        e_o = orientation_error(mode, T[:3, :3] @ R_align, X[:3, :3] @ R_align)
        if e_p > solver.tol_position or e_o > solver.tol_orientation + 1e-12:
            false += 1
    t = np.array(times) * 1e6
    return ok / count, false, float(np.median(t)), float(np.percentile(t, 95))


def drake_ik(plant, instance, arm, mode, Xs):
    """(success fraction, median us) of Drake IK + SNOPT on the plant for targets X_BT."""
    from pydrake.math import RotationMatrix
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import SnoptSolver, SolverOptions

    solver = SnoptSolver()
    if not solver.available():
        return float("nan"), float("nan")
    # the settings of the package's lean Drake IK baseline (DrakeIkLeanOptions)
    options = SolverOptions()
    options.SetOption(solver.solver_id(), "Major step limit", 0.2)
    options.SetOption(solver.solver_id(), "Major feasibility tolerance", 1e-9)
    tool = plant.GetFrameByName("tool", instance)
    world = plant.world_frame()
    u = getattr(arm, "pointing_axis", np.array([1.0, 0.0, 0.0]))
    nx = plant.num_positions()
    ctx = plant.CreateDefaultContext()
    times, ok = [], 0
    for X in Xs:
        X_WT = arm.X_WB @ X
        p = X_WT[:3, 3]
        ik = InverseKinematics(plant)
        # half the tolerances: SNOPT ends on the constraints' edge
        tol = 0.5e-5 / np.sqrt(3.0)
        ik.AddPositionConstraint(tool, np.zeros(3), world, p - tol, p + tol)
        angle = 0.5 * np.radians(0.01)
        if mode == "pose":
            ik.AddOrientationConstraint(
                tool, RotationMatrix(), world, RotationMatrix(X_WT[:3, :3]), angle
            )
        elif mode == "pointing":
            ik.AddAngleBetweenVectorsConstraint(tool, u, world, X_WT[:3, :3] @ u, 0.0, angle)
        prog = ik.get_mutable_prog()
        # from the start SCFABRIK takes: the straight arm with a small bend (the straight
        # arm itself is singular for SNOPT as for FABRIK)
        prog.SetInitialGuess(ik.q(), 0.02 * np.sin(1.0 + 1.7 * np.arange(nx)))
        t0 = time.perf_counter()
        result = solver.Solve(prog, None, options)
        times.append(time.perf_counter() - t0)
        # judged as ours are: by the plant's FK of the answer, at the same tolerances
        plant.SetPositions(ctx, result.GetSolution(ik.q()))
        X_got = plant.CalcRelativeTransform(ctx, world, tool).GetAsMatrix4()
        e_p = np.linalg.norm(X_got[:3, 3] - p)
        if mode == "pose":
            c = 0.5 * (np.trace(X_got[:3, :3].T @ X_WT[:3, :3]) - 1.0)
        elif mode == "pointing":
            c = (X_got[:3, :3] @ u) @ (X_WT[:3, :3] @ u)
        else:
            c = 1.0
        e_o = float(np.arccos(np.clip(c, -1.0, 1.0)))
        ok += e_p <= 1e-5 and e_o <= np.radians(0.01) + 1e-12
    return ok / len(Xs), float(np.median(times) * 1e6)


def main():
    ap = argparse.ArgumentParser(formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--count", type=int, default=300, help="targets per model and mode")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--drake-count", type=int, default=50, help="targets per row for Drake IK")
    ap.add_argument("--dls-count", type=int, default=50, help="targets per row for DLS")
    args = ap.parse_args()
    print(f"load {os.getloadavg()[0]:.1f}, {args.count} targets per row, cold starts")
    print(
        "| model | joints | mode | success | false | median us | p95 us | "
        "Hooke arm, same joints: median us | ratio | Drake IK success | Drake IK median us | "
        "DLS success | DLS false | DLS median us |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    hooke_cache = {}
    for name, kwargs in CORPUS.items():
        plant, instance, arm = load(name, kwargs)
        n_mod = arm.nq // 2
        for mode in MODES:
            rate, false, med, p95 = run(arm, mode, args.count, args.seed, plant, instance)
            key = (n_mod, mode)
            if key not in hooke_cache:
                hooke = SnakeArm(n_mod, 0.1, 0.0275, -np.pi / 4, np.pi / 4)
                hooke_cache[key] = run(hooke, mode, args.count, args.seed)[2]
            ref = hooke_cache[key]
            rng = np.random.default_rng(args.seed)
            Xs = [arm.fk(rng.uniform(arm.q_lower, arm.q_upper)) for _ in range(args.drake_count)]
            d_rate, d_med = drake_ik(plant, instance, arm, mode, Xs)
            l_rate, l_false, l_med, _ = run(
                arm, mode, args.dls_count, args.seed, plant, instance, method="dls"
            )
            print(
                f"| {name} | {arm.nq} | {mode} | {100 * rate:.1f} % | {false} | {med:.0f} | "
                f"{p95:.0f} | {ref:.0f} ({2 * n_mod} joints) | {med / ref:.2f} | "
                f"{100 * d_rate:.0f} % | {d_med:.0f} | {100 * l_rate:.0f} % | {l_false} | "
                f"{l_med:.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
