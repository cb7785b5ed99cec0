"""A hash of what the solver core returns on a fixed, seeded set of solves.

A refactor of the kernels that keeps the floating-point results keeps this hash:
run it before and after (``PYTHONPATH=$PWD python tools/kernel_fingerprint.py``).
The set: every mode and every method family on the paper's SnakeArm in free space,
among obstacles and in a pipe (cold and warm starts, a target beyond reach), the same
on a corpus SerialChain, track() on gauntlet paths (both models) and insert() on a
fed arm in a two-bend pipe (every mode, an inspection pose). It prints one line per
group (a hash of every returned q, status and iteration count, and one of the
measured errors and clearances) and the hash of all of them.
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

from drake_snake import Obstacles, Pipe, SnakeArm, gauntlet, insert, solve, track

MODES = ("position", "pointing", "pose")


class Hash:
    """Two digests: the results (q, status, iterations) and their measures."""

    def __init__(self):
        self.core = hashlib.sha256()
        self.measures = hashlib.sha256()
        self.count = 0

    def floats(self, h, *values):
        h.update(np.ascontiguousarray(np.asarray(values, dtype=float)).tobytes())

    def result(self, r):
        self.count += 1
        self.core.update(np.ascontiguousarray(r.q, dtype=float).tobytes())
        self.core.update(f"{r.status.name}:{r.iterations}".encode())
        self.floats(self.measures, r.position_error, r.orientation_error, r.clearance)

    def track(self, t):
        for r in t.results:
            self.result(r)
        self.core.update(repr(t.events).encode())
        self.core.update(np.ascontiguousarray(t.path, dtype=float).tobytes())
        self.floats(self.measures, t.max_joint_step, t.min_clearance, t.substeps)

    def insertion(self, res):
        self.count += 1
        self.core.update(np.ascontiguousarray(res.q).tobytes())
        self.core.update(np.ascontiguousarray(res.feed).tobytes())
        self.core.update(repr([s.name for s in res.status]).encode())
        self.core.update(np.ascontiguousarray(res.on_path).tobytes())
        self.core.update(np.ascontiguousarray(res.distal).tobytes())
        self.floats(self.measures, *res.deviation, *res.clearance)
        if res.inspection is not None:
            self.result(res.inspection)

    def text(self):
        return f"{self.core.hexdigest()[:16]} {self.measures.hexdigest()[:16]} ({self.count})"


def targets(arm, rng, count):
    """FK of joint vectors uniform within half the limits."""
    out = []
    for _ in range(count):
        q = rng.uniform(0.5 * arm.q_lower, 0.5 * arm.q_upper)
        out.append(arm.fk(q))
    return out


def snake_arm_group(h):
    arm = SnakeArm.paper()
    rng = np.random.default_rng(7)
    X = targets(arm, rng, 4)
    beyond = np.eye(4)
    beyond[:3, 3] = [3.0, 0.0, 0.0]
    obstacles = Obstacles(np.array([[0.0, -0.05, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    pipe = Pipe([[0.3, 0.0, 0.0], [1.2, 0.0, 0.0], [1.2, 0.8, 0.0]], 0.12, blend_radius=0.2)
    in_pipe = np.eye(4)
    in_pipe[:3, 3] = [1.15, 0.3, 0.0]
    in_pipe[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    q_warm = rng.uniform(0.3 * arm.q_lower, 0.3 * arm.q_upper)
    for mode in MODES:
        for x in X:
            h.result(solve(arm, x, mode=mode))
            h.result(solve(arm, x, mode=mode, q0=q_warm))
            h.result(solve(arm, x, mode=mode, obstacles=obstacles, clearance_margin=0.002))
        h.result(solve(arm, beyond, mode=mode))
        h.result(solve(arm, in_pipe, mode=mode, pipe=pipe, clearance_margin=0.005))
        h.result(solve(arm, in_pipe, mode=mode, pipe=pipe, q0=q_warm, clearance_margin=0.005))
        for method in ("fabrik", "improved", "dls"):
            h.result(solve(arm, X[0], mode=mode, method=method))


def chain_group(h):
    chain = gauntlet.corpus_chain("alternating_snake_16.urdf")
    rng = np.random.default_rng(11)
    X = targets(chain, rng, 3)
    obstacles = Obstacles(np.array([[0.0, -0.08, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    q_warm = rng.uniform(0.3 * chain.q_lower, 0.3 * chain.q_upper)
    pipes = gauntlet.generate(count=1, arm=chain)
    gp = pipes[0]
    pipe = gp.pipe()
    X_pipe = gp.targets(pipe)
    for mode in MODES:
        for x in X:
            h.result(solve(chain, x, mode=mode))
            h.result(solve(chain, x, mode=mode, q0=q_warm))
            h.result(solve(chain, x, mode=mode, obstacles=obstacles, clearance_margin=0.002))
        h.result(solve(chain, X_pipe[0], mode=mode, pipe=pipe, clearance_margin=0.003))
    return chain, pipes


def track_group(h, chain, chain_pipes):
    arm = SnakeArm.paper()
    for gp in gauntlet.generate(count=3, arm=arm):
        pipe = gp.pipe()
        X = gp.targets(pipe)[:8]
        for mode in ("pose", "pointing"):
            h.track(track(arm, X, mode=mode, pipe=pipe, clearance_margin=0.005))
    gp = chain_pipes[0]
    pipe = gp.pipe()
    X = gp.targets(pipe)[:5]
    h.track(track(chain, X, mode="pose", pipe=pipe, clearance_margin=0.003))
    # free space, a jump (sub-steps, then the global attempts)
    rng = np.random.default_rng(3)
    h.track(track(arm, targets(arm, rng, 4), mode="pose"))


def insertion_group(h):
    mouth = 2.1
    m = np.array([mouth, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    pipe = Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.6)
    arm = SnakeArm.paper(feed_range=(0.0, mouth))
    depths = np.linspace(0.0, arm.length, 21)
    for mode in MODES:
        h.insertion(insert(arm, pipe, depths, mode=mode, clearance_margin=0.005))
    X = np.eye(4)
    X[:3, 3] = pipe.point_at(1.6)[0] + [0.0, 0.0, 0.02]
    h.insertion(insert(arm, pipe, depths[:12], clearance_margin=0.005, inspection=X))


def main():
    total = hashlib.sha256()
    groups = (("snake_arm", snake_arm_group), ("chain", chain_group))
    chain = pipes = None
    for name, fn in groups:
        h = Hash()
        out = fn(h)
        if name == "chain":
            chain, pipes = out
        print(f"{name:10s} {h.text()}", flush=True)
        total.update(h.text().encode())
    h = Hash()
    track_group(h, chain, pipes)
    print(f"{'track':10s} {h.text()}", flush=True)
    total.update(h.text().encode())
    h = Hash()
    insertion_group(h)
    print(f"{'insert':10s} {h.text()}", flush=True)
    total.update(h.text().encode())
    print(f"{'all':10s} {total.hexdigest()[:16]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
