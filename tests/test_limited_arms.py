"""The methods on arms with asymmetric and per-joint limits: success rates, not only validity.

Targets are FK of joint vectors uniform within each arm's own limits (reachable by
construction). The floors sit a few points under the rates measured on these fixed
seeds, so a bug that costs a method a tenth of its successes fails them; every success
is re-checked by the independent FK of tests/test_oracles.py and on the method's own q.
"""

import math

import numpy as np
import pytest
from test_oracles import task_errors

from drake_snake import SnakeArm, solve
from drake_snake.bench.sets import random_set

TOL_P, TOL_O = 1e-5, math.radians(0.01)


def make_arms():
    from conftest import make_test_arms

    return {
        # one [yaw, pitch] pair for every module, lopsided in opposite directions
        "pair": SnakeArm(10, 0.2, 0.0275, np.radians([-30.0, -45.0]), np.radians([50.0, 20.0])),
        # every joint its own range, and link lengths tapering
        "per_joint": SnakeArm(
            8,
            np.linspace(0.25, 0.15, 8),
            0.02,
            -np.radians(np.linspace(20.0, 50.0, 16)),
            np.radians(np.linspace(55.0, 25.0, 16)),
        ),
        "three": make_test_arms()["three"],
    }


#: (arm, method, mode) -> lowest accepted success over 60 targets (measured: in brackets)
FLOORS = {
    ("pair", "scfabrik", "position"): 0.95,  # (1.00)
    ("pair", "scfabrik", "pointing"): 0.95,  # (1.00)
    ("pair", "scfabrik", "pose"): 0.95,  # (1.00)
    ("per_joint", "scfabrik", "pointing"): 0.93,  # (0.98)
    ("per_joint", "scfabrik", "pose"): 0.93,  # (0.98)
    ("three", "scfabrik", "position"): 0.93,  # (0.98)
    ("three", "scfabrik", "pointing"): 0.83,  # (0.88)
    ("three", "scfabrik", "pose"): 0.88,  # (0.93)
    ("pair", "two_layer", "pose"): 0.30,  # (0.40)
    ("pair", "two_layer", "pointing"): 0.63,  # (0.73)
    ("per_joint", "two_layer", "pose"): 0.20,  # (0.28)
    ("three", "two_layer", "pose"): 0.52,  # (0.62)
    ("pair", "two_layer", "position"): 0.95,  # (1.00)
    ("pair", "dls", "pose"): 0.95,  # (1.00)
    ("per_joint", "dls", "pose"): 0.95,  # (1.00)
    ("three", "dls", "pose"): 0.95,  # (1.00)
    ("three", "dls", "pointing"): 0.95,  # (1.00)
    ("per_joint", "fabrik", "position"): 0.93,  # (0.98)
    ("three", "improved", "pointing"): 0.45,  # (0.55)
    ("three", "improved", "position"): 0.88,  # (0.93)
}


@pytest.fixture(scope="module")
def arms():
    return make_arms()


@pytest.mark.parametrize("key", sorted(FLOORS), ids=lambda k: "-".join(k))
def test_success_rate_on_limited_arms(arms, key):
    name, method, mode = key
    arm = arms[name]
    targets = random_set(arm, 60, seed=8)
    ok = 0
    for X in targets:
        res = solve(arm, X, mode=mode, method=method)
        assert np.all(res.q_raw >= arm.q_lower - 1e-9) and np.all(res.q_raw <= arm.q_upper + 1e-9)
        if res.success:
            pos, ori = task_errors(arm, res.q, X, mode)
            assert pos <= TOL_P and ori <= TOL_O, (pos, ori)
            ok += 1
    assert ok / len(targets) >= FLOORS[key], ok


def test_the_limits_bind_in_these_sets(arms):
    """The sets do exercise the limits: an unlimited arm's answers leave them."""
    arm = arms["pair"]
    free = SnakeArm(arm.n_modules, arm.link_lengths, arm.link_radii, -math.pi, math.pi)
    outside = sum(
        not arm.within_limits(solve(free, X, method="dls").q) for X in random_set(arm, 20, 8)
    )
    assert outside >= 10, outside


# ---------------------------------------------------------------------- winding (§3.2)
def test_the_winding_attempt_solves_targets_the_others_miss():
    """The virtual-arm winding of Alg. 3 is one of scfabrik's pose attempts; on these
    1500 random targets leaving it out (option ``winding=False``) loses several."""
    arm = SnakeArm.paper()
    targets = random_set(arm, 1000, seed=77) + random_set(arm, 500, seed=5)
    with_winding = [solve(arm, X).success for X in targets]
    without = [solve(arm, X, winding=False).success for X in targets]
    gained = [i for i in range(len(targets)) if with_winding[i] and not without[i]]
    lost = [i for i in range(len(targets)) if without[i] and not with_winding[i]]
    # measured: 1497 with, 1488 without (9 gained, 0 lost)
    assert sum(with_winding) >= 1494
    assert len(gained) - len(lost) >= 6, (gained, lost)
    for i in gained:
        res = solve(arm, targets[i])
        pos, ori = task_errors(arm, res.q, targets[i], "pose")
        assert pos <= TOL_P and ori <= TOL_O
