"""SCFABRIK's Solver against Drake IK + SNOPT on the same FK-random targets, in one run.

    .venv/bin/python benchmarks/solver_speed.py [--count 1000] [--drake-count 200]

Targets: FK of joint vectors uniform within the paper arm's limits (fixed seed), cold
start (the straight arm), per mode. Success = CONVERGED at 0.01 mm / 0.01 deg. The
ratio is Drake IK's median over SCFABRIK's on the same first --drake-count targets.
Shape: per target, the Eq. 6 variance of our q over Drake IK's (median over targets
both solve). Also: a warm path step (pose, from the previous solution) and the pose
median of a 100-module arm over a 10-module one. Times per solve: the wall clock and,
beside it, the process CPU time (which a loaded machine's preemption does not inflate).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from drake_snake import SnakeArm, Solver


def targets(arm, count, seed):
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))]


def timed(solver, Xs, warm=False, cpu=None):
    """Results and wall times (us) of one solve per target; ``cpu``, a list, receives
    each solve's process CPU time (us)."""
    out, times, q = [], [], None
    for X in Xs:
        c0 = time.process_time()
        t0 = time.perf_counter()
        r = solver.solve(X, q0=q if warm else None)
        times.append(time.perf_counter() - t0)
        if cpu is not None:
            cpu.append((time.process_time() - c0) * 1e6)
        out.append(r)
        if warm:
            q = r.q
    return out, np.array(times) * 1e6


def scaling_arm(n):
    lim = math.radians(45.0)
    return SnakeArm(n, 0.2, 0.0275, -lim, lim)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=1000)
    p.add_argument("--drake-count", type=int, default=200)
    p.add_argument("--modes", default="position,pointing,pose")
    args = p.parse_args(argv)
    arm = SnakeArm.paper()
    print(f"load before: {os.getloadavg()}")
    for k, mode in enumerate(args.modes.split(",")):
        Xs = targets(arm, args.count, 100 + k)
        ours = Solver(arm, mode=mode)
        ours.solve(Xs[0])  # compile or cache load
        cpu = []
        res, t = timed(ours, Xs, cpu=cpu)
        ok = np.mean([r.success for r in res])
        m = args.drake_count
        qmax = np.degrees(np.median([np.max(np.abs(r.q)) for r in res]))
        line = (
            f"{mode:9s} scfabrik: median {np.median(t):7.1f} us  p95 {np.percentile(t, 95):7.1f} us"
            f"  (process CPU median {np.median(cpu):7.1f}, p95 {np.percentile(cpu, 95):7.1f})"
            f"  success {100 * ok:6.2f} %  median max|q| {qmax:.1f} deg"
        )
        print(line, flush=True)
        if m > 0:
            drake = Solver(arm, mode=mode, method="drake_ik_snopt")
            drake.solve(Xs[0])
            dcpu, cpu_same = [], []
            dres, dt = timed(drake, Xs[:m], cpu=dcpu)
            _, t_same = timed(ours, Xs[:m], cpu=cpu_same)
            both = [(a, b) for a, b in zip(res[:m], dres, strict=True) if a.success and b.success]
            var = [np.var(np.degrees(a.q)) / np.var(np.degrees(b.q)) for a, b in both]
            print(
                f"{'':9s} drake_ik_snopt: median {np.median(dt):8.1f} us  success "
                f"{100 * np.mean([r.success for r in dres]):6.2f} %  ratio (median/median, same "
                f"{m} targets) {np.median(dt) / np.median(t_same):5.1f}x (process CPU "
                f"{np.median(dcpu) / np.median(cpu_same):5.1f}x)  shape var ratio median "
                f"{np.median(var):.3f}",
                flush=True,
            )
    # warm path step
    rng = np.random.default_rng(7)
    phase, freq = rng.uniform(0, 2 * np.pi, arm.nq), rng.uniform(0.5, 1.5, arm.nq)
    amp = 0.6 * arm.q_upper
    path = [arm.fk(amp * np.sin(freq * s + phase)) for s in np.linspace(0, 2 * np.pi, 300)]
    ours = Solver(arm, mode="pose")
    cpu = []
    res, t = timed(ours, path, warm=True, cpu=cpu)
    step = np.degrees(np.max(np.abs(np.diff([r.q for r in res], axis=0))))
    print(
        f"warm path step (pose): median {np.median(t[1:]):.1f} us (process CPU "
        f"{np.median(cpu[1:]):.1f}), success "
        f"{100 * np.mean([r.success for r in res]):.1f} %, max joint step {step:.2f} deg"
    )
    med = {}
    for n in (10, 100):
        a = scaling_arm(n)
        s = Solver(a, mode="pose")
        Xs = targets(a, 100, 5)
        s.solve(Xs[0])
        res, t = timed(s, Xs)
        med[n] = np.median(t)
        rate = 100 * np.mean([r.success for r in res])
        print(f"{n}-module pose: median {med[n]:.1f} us, success {rate:.1f} %")
    print(f"100/10-module pose median ratio: {med[100] / med[10]:.2f}")
    print(f"load after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
