"""Every compiled kernel loaded into the process before the first controller update.

numba loads a kernel from its on-disk cache (or compiles it) on the kernel's first
call, so the first solve that reaches a fallback (tracking's sub-steps, the global
attempts, a joint-space move) pays for it inside that update: measured 165 ms for one
waypoint on a warm cache. :func:`warm_up` does that work once per process: a few
solves, controller steps and tracked paths with jumps in free space, among obstacles
and in a pipe, in every mode, on a small arm of each model (a SnakeArm, a SerialChain),
which reach every entry kernel (loaded
from the cache, or compiled and cached). The controllers call it when they are
built. (Loading every overload the cache holds instead took 7-11 s: most of them are
callees already linked into the entry kernels.)
"""

from __future__ import annotations

import importlib
import threading

import numpy as np

import drake_snake._jit as _jit

__all__ = ["warm_up"]

_lock = threading.Lock()
_warm = False


def _kernel_modules():
    for path in _jit._kernel_sources():
        rel = path.relative_to(_jit._PACKAGE).with_suffix("")
        yield importlib.import_module(".".join(("drake_snake", *rel.parts)))


def _exercise():
    """Solves and tracked paths that reach the fallbacks of every mode, in free space,
    among obstacles and in a pipe (what compiles a kernel the cache lacked)."""
    from drake_snake.arm import SnakeArm

    # numpy's LAPACK wrappers set themselves up on a first call (4 ms for a det)
    np.linalg.det(np.eye(3))
    np.linalg.inv(np.eye(4))
    _exercise_arm(SnakeArm(4, 0.2, 0.02, -0.8, 0.8))
    _exercise_arm(_small_chain())


def _small_chain():
    """Eight single-axis joints 0.1 m apart, each axis turned 90 deg from the last."""
    from drake_snake.chain import SerialChain
    from drake_snake.rotation import rot_x

    n = 8
    X_PJ = np.tile(np.eye(4), (n, 1, 1))
    for j in range(1, n):
        X_PJ[j, :3, :3] = rot_x(np.pi / 2)
        X_PJ[j, 0, 3] = 0.1
    X_JT = np.eye(4)
    X_JT[0, 3] = 0.1
    return SerialChain(X_PJ, np.tile([0.0, 0.0, 1.0], (n, 1)), X_JT, 0.02, -0.8, 0.8)


def _exercise_arm(arm):
    """The workload of :func:`_exercise` on one arm."""
    from drake_snake.pipe import Pipe
    from drake_snake.solvers import Obstacles, Solver
    from drake_snake.tracking import _clearance_measure, _held, solver_step, track

    pipe = Pipe([[0.25, 0.0, 0.0], [0.6, 0.0, 0.0], [0.6, 0.4, 0.0]], 0.08, 0.2)
    q_bent = np.tile([0.3, 0.1], arm.nq // 2)
    X_near, X_far = arm.fk(np.full(arm.nq, 0.05)), arm.fk(q_bent)
    # a path along the pipe with a jump (sub-steps, then the global attempts)
    path = np.array([np.eye(4) for _ in range(3)])
    for i, x in enumerate((0.5, 0.55, 0.62)):
        path[i, :3, 3] = [x, 0.0 if x < 0.6 else 0.02, 0.0]
    obstacles = Obstacles(np.array([[0.0, -0.05, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    beyond = np.eye(4)
    beyond[:3, 3] = [2.0, 0.0, 0.0]
    # a wall that cuts the base, so that no answer is clear: a solve among obstacles
    # then runs every stage of its retries (solvers/obstacle_retry.py)
    walled = Obstacles(np.array([[0.05, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    for mode in ("position", "pointing", "pose"):
        if hasattr(arm, "link_lengths"):  # the retries serve the Hooke arm's solver
            Solver(arm, mode=mode, clearance_margin=0.002, max_iterations=2000).solve(
                X_far, obstacles=walled
            )
        free = Solver(arm, mode=mode, clearance_margin=0.002)
        free.solve(X_far)
        free.solve(beyond)
        free.solve(X_far, q0=np.zeros(arm.nq), obstacles=obstacles)
        solver_step(free, X_far, np.zeros(arm.nq), X_near, obstacles)
        track(arm, [X_near, X_far], mode=mode)
        track(arm, path, mode=mode, pipe=pipe, clearance_margin=0.002)
        in_pipe = Solver(arm, mode=mode, pipe=pipe, clearance_margin=0.002)
        in_pipe.solve(path[0], obstacles=obstacles)
        solver_step(in_pipe, path[2], in_pipe.solve(path[0]).q, path[0])
        # the last fallbacks (a clear joint-space move, a waypoint held where the arm
        # is), which the paths above need not reach
        clearance = _clearance_measure(in_pipe, obstacles)
        _held(in_pipe, path[2], np.zeros(arm.nq), clearance(np.zeros(arm.nq)))


def warm_up() -> None:
    """Load every kernel that the solver, tracking and the controllers can reach into
    this process, once; later calls return at once."""
    global _warm
    with _lock:
        if _warm:
            return
        _exercise()
        _warm = True
