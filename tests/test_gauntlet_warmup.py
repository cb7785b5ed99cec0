"""The gauntlet bench's warm-up leaves nothing to compile inside a timed track() step:
the kernels track() calls from Python only on its fallbacks (a joint-space move's
clearance, a held waypoint's status) are compiled or loaded by ``warm_fallbacks``."""

from __future__ import annotations

import subprocess
import sys

import pytest

_CODE = """
import numpy as np
from drake_snake import SnakeArm, track
from drake_snake import tracking
from drake_snake.bench.gauntlet_section import warm_fallbacks
from drake_snake.bench.runner import compiled_kernels
from drake_snake.gauntlet import generate
arm = SnakeArm.paper()
gp = generate(count=1, seed=5)[0]
pipe = gp.pipe()
track(arm, gp.targets(pipe)[:2], mode="pose", pipe=pipe, clearance_margin=0.0)
if {warm}:
    warm_fallbacks(arm, pipe, 0.005)
before = compiled_kernels()
solver = tracking._solver(arm, "pose", pipe, "scfabrik", 0.005, {{}})
clearance = tracking._clearance_measure(solver, None)
q = np.full(arm.nq, 0.01)
tracking._held(solver, gp.targets(pipe)[1], q, clearance(q))
after = compiled_kernels()
print(sum(after[k] > before.get(k, 0) for k in after))
"""


@pytest.mark.parametrize("warm", [True, False])
def test_fallback_kernels_are_warmed(warm):
    proc = subprocess.run(
        [sys.executable, "-c", _CODE.format(warm=warm)], capture_output=True, text=True,
        timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    grown = int(proc.stdout.split()[-1])
    # without the warm-up the fallbacks' first call compiles (the check is not vacuous)
    assert grown == 0 if warm else grown >= 1
