"""After :func:`drake_snake.warmup.warm_up` no solve, tracked path or controller step
loads or compiles a kernel: every kernel those can reach is in the process already.

Run in a fresh interpreter (the kernels this process has loaded would hide a miss):
the workload records, for every kernel of the package, the overloads it holds after
the warm-up and after the workload (other arms, paths with jumps, pipes and
obstacles in every mode, a gauntlet path), and prints the kernels that gained one."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORKLOAD = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from numba.core.dispatcher import Dispatcher
    import drake_snake.warmup as warmup

    if sys.argv[1] == "warm":
        warmup.warm_up()

    def overloads():
        out = {}
        for module in warmup._kernel_modules():
            for name, k in vars(module).items():
                if isinstance(k, Dispatcher) and k.py_func.__module__ == module.__name__:
                    out[f"{module.__name__}.{name}"] = len(k.overloads)
        return out

    before = overloads()
    from drake_snake import Obstacles, Pipe, SnakeArm, Solver, solve, track
    from drake_snake.gauntlet import load_certified
    from drake_snake.tracking import solver_step

    arm = SnakeArm.paper()
    pipe = Pipe([[0.4, 0.0, 0.0], [1.55, 0.0, 0.0], [1.55, 1.5, 0.0]], 0.14, 1.0)
    s = np.linspace(1.6, 1.2, 8)
    path = np.array([np.eye(4) for _ in s])
    for i, si in enumerate(s):
        p, t = pipe.point_at(si)
        path[i, :3, 3] = p
        path[i, :3, 0] = t
        path[i, :3, 2] = [0.0, 0.0, 1.0]
        path[i, :3, 1] = np.cross(path[i, :3, 2], t)
    for mode in ("pointing", "pose", "position"):
        track(arm, path, mode=mode, pipe=pipe, clearance_margin=0.005)
        track(arm, path[::3], mode=mode, pipe=pipe, clearance_margin=0.005)
    X = arm.fk(np.tile([0.3, -0.25], arm.n_modules))
    obs = Obstacles(np.array([[0.0, 0.3, 0.0]]), np.array([[0.0, -1.0, 0.0]]))
    for mode in ("pose", "pointing", "position"):
        solve(arm, X, mode=mode, obstacles=obs, clearance_margin=0.004)
        solver = Solver(arm, mode=mode, pipe=pipe, clearance_margin=0.005)
        solver_step(solver, path[-1], solver.solve(path[0]).q, path[0], obs)
    g = load_certified()["pipes"][0]
    gp = g.pipe()
    track(arm, g.targets(gp), mode="pose", pipe=gp, clearance_margin=0.005)
    after = overloads()
    print(json.dumps({k: after[k] - before[k] for k in after if after[k] != before[k]}))
    """
)


def _gained(flag):
    out = subprocess.run(
        [sys.executable, "-c", WORKLOAD, flag],
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_after_the_warm_up_no_kernel_is_loaded_inside_a_step():
    assert _gained("warm") == {}


def test_without_it_the_same_work_loads_kernels_on_the_way():
    assert _gained("cold") != {}
