"""The null-space straightening after convergence (our addition to §3) keeps the arm
clear: a step towards the straight arm that the short re-convergence cannot bring back
out of an obstacle half-space (§4.2) is not kept.

Each case is an arm whose converged, clear configuration lies against an obstacle
plane, with the straight arm on the far side of the plane; the straightening must
still lower |q - qref| and meet the task, and its result is measured by an
independent FK and a dense sampling of the links against the plane.
"""

import numpy as np
import pytest
from test_oracles import chain, sampled_half_space_clearance, task_errors

from drake_snake import SnakeArm
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.refine import refine, straighten
from drake_snake.solvers.scfabrik import SHAPE_GAIN, SHAPE_MIN_DROP, SHAPE_STEPS
from drake_snake.solvers.types import Obstacles

TOL_P, TOL_O = 1e-4, 1e-3
#: sampled clearance this far below zero still counts as clear (round-off)
SLACK = 1e-9
MODES = ("position", "pointing", "pose")

# (orientation mode, q whose FK is the target, obstacle point, unit normal, link bound,
# whether a straightening step stays clear: in the first two cases the first step
# already ends in the plane, in the pose case a later one does)
CASES = {
    "position": (
        "position",
        [0.206148, -0.10362, 0.233241, -0.204756, -0.036754, -0.029623,
         0.109701, -0.081176, -0.003931, -0.224996, -0.09898, 0.117845],
        [0.26809481, 0.09772026, 0.06305193],
        [0.18840586, 0.11163378, 0.97572595],
        2,
        False,
    ),
    "pointing": (
        "pointing",
        [0.366751, 0.131571, -0.348937, 0.395556, 0.34476, -0.260003,
         -0.243817, 0.361809, -0.007576, 0.255312, 0.223293, 0.286657],
        [0.40757753, 0.09665162, -0.21643644],
        [0.46924191, -0.67706392, -0.5669184],
        4,
        False,
    ),
    "pose": (
        "pose",
        [-0.396393, -0.298044, 0.093238, -0.274854, -0.58741, 0.049481,
         -0.487424, 0.071681, -0.417648, 0.190911, 0.413064, -0.48987],
        [0.23953874, -0.23101062, 0.1433874],
        [-0.669937, -0.3877184, 0.63313416],
        3,
        True,
    ),
}  # fmt: skip


def _clearance(arm, q, obs):
    """Independent clearance (m) of configuration q to the obstacle planes."""
    P, _ = chain(arm, q)
    return float(
        np.min(sampled_half_space_clearance(P, arm.link_radii, obs.points, obs.normals, obs.links))
    )


@pytest.mark.parametrize("name", sorted(CASES))
def test_straightening_keeps_a_clear_arm_clear(name):
    mode, q_target, point, normal, link, moves = CASES[name]
    arm = SnakeArm(6, 0.1, 0.01, -0.7, 0.7)
    q_target = np.array(q_target)
    obs = Obstacles(np.array([point]), np.array([normal]), np.array([link]))
    cons = pack_constraints(arm, None, obs, 0.0)
    X = arm.fk(q_target)
    target, R_t = X[:3, 3].copy(), X[:3, :3].copy()
    orient = MODES.index(mode)
    a, lo, hi = arm.link_lengths, arm.q_lower, arm.q_upper
    # the start: the converged configuration the refinement finds from q_target
    q0 = q_target.copy()
    refine(q0, a, lo, hi, target, R_t, orient, 40, TOL_P, TOL_O, cons)
    e_p, e_o = task_errors(arm, q0, X, mode)
    assert e_p <= TOL_P and e_o <= TOL_O
    c0 = _clearance(arm, q0, obs)
    assert -SLACK <= c0 < 1e-3  # clear, and against the plane

    qref = np.zeros(2 * arm.n_modules)
    q = q0.copy()
    straighten(
        q, qref, a, lo, hi, target, R_t, orient, SHAPE_STEPS, SHAPE_GAIN, SHAPE_MIN_DROP,
        TOL_P, TOL_O, cons,
    )  # fmt: skip
    # it never moves away from the reference shape (and, where a step is clear, it
    # takes it: the guard is not met by refusing every step)
    drop = np.sum((q - qref) ** 2) / np.sum((q0 - qref) ** 2)
    assert drop < 1.0 - SHAPE_MIN_DROP if moves else drop <= 1.0
    assert np.all(q >= lo) and np.all(q <= hi)
    e_p, e_o = task_errors(arm, q, X, mode)
    assert e_p <= TOL_P and e_o <= TOL_O
    # and it did not take the arm into the obstacle
    assert _clearance(arm, q, obs) >= -SLACK
