"""§2.3 baseline: the two-layer FABRIK of Liu et al. (2022), as the paper describes it.

Inner layer: segmented FABRIK for position and pointing (the last link placed along
the desired direction, the rest by classic FABRIK: the shared passes with
POINT_ALIGN). Outer layer: the end roll, by turning the arm's intermediate shape.
No local (Gauss-Newton) refinement: this is the baseline SCFABRIK is measured against.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake.rotation import axis_angle_matrix
from drake_snake.solvers.kinematics import (
    ORIENT,
    chain_from_q,
    rotate_points_about,
    rotation_angle,
    signed_roll,
)
from drake_snake.solvers.pointing import POINT_ALIGN, POINT_NONE
from drake_snake.solvers.reaching import backward_reach, reach_loop
from drake_snake.solvers.types import MethodOutput, Problem

__all__ = ["solve_two_layer"]

#: segmented-FABRIK sweeps per inner run (the inner layer stops earlier at tolerance)
INNER_ITERATIONS = 50
#: largest turn of the intermediate shape in one outer iteration (rad)
MAX_ROLL_STEP = math.radians(90.0)
#: smallest roll-per-turn gain the outer layer assumes; a measured gain this small
#: (a nearly straight shape barely rolls the tool when turned) is floored so that the
#: next turn is large rather than unbounded
MIN_ROLL_GAIN = 0.05


def solve_two_layer(problem: Problem) -> MethodOutput:
    """Two nested layers (§2.3): segmented FABRIK inside, the roll outside.

    Our reading of §2.3 (the paper gives no algorithm listing for ref. [25]):

    1. inner layer: iterate the shared forward/backward passes with the pointing step
       POINT_ALIGN (the last link is put directly along the desired pointing, the rest
       of the arm follows by classic FABRIK; joint limits and the pipe are the shared
       passes' own steps) until position and pointing are within tolerance, for at
       most INNER_ITERATIONS sweeps;
    2. outer layer: measure the remaining end roll e (the signed rotation about the
       tool x axis still needed) and turn the intermediate joint points N_1..N_{n-2}
       rigidly about the line from the base N_0 to the wrist point N_{n-1} by
       phi = e / g. That keeps the base, the wrist point and the last link (hence the
       tip position and the pointing) in place and changes the roll; one backward
       pass makes the turned shape an exact, limited configuration. The gain g (roll
       per radian of turn) starts at 1 and is re-measured after every outer step
       (secant), floored at MIN_ROLL_GAIN in magnitude, and phi is capped at
       MAX_ROLL_STEP;
    3. re-run the inner layer (a limit hit while turning can move the tip) and repeat
       from 2 until the full pose is within tolerance or ``problem.max_iterations``
       sweeps are spent (the turn's backward pass counts as one sweep). The best
       configuration seen is returned.

    In position and pointing mode there is no roll, and the method is its inner layer.
    """
    q, a, lo, hi, target, R_t, cons = problem.kernel_args()
    mode = problem.mode
    tol_p, tol_o = problem.tol_position, problem.tol_orientation
    budget = problem.max_iterations
    if mode != "pose":
        pointing = POINT_NONE if mode == "position" else POINT_ALIGN
        it, _, _ = reach_loop(
            q, a, lo, hi, target, R_t, pointing, ORIENT[mode], cons, budget, tol_p, tol_o
        )
        return MethodOutput(q=q, iterations=max(it, 1), status=problem.reach_status())

    n = a.shape[0]
    P = np.empty((n + 1, 3))
    R = np.empty((3, 3))
    v3 = np.empty((6, 3))
    m33 = np.empty((3, 3, 3))

    def inner(limit: int) -> int:
        it, _, _ = reach_loop(q, a, lo, hi, target, R_t, POINT_ALIGN, 1, cons, limit, tol_p, tol_o)
        return it

    def measure() -> tuple[float, float]:
        chain_from_q(q, a, P, R)
        e_p = float(np.linalg.norm(P[n] - target))
        score = max(e_p / tol_p, rotation_angle(R, R_t) / tol_o)
        return score, signed_roll(R, R_t)

    used = inner(min(budget, INNER_ITERATIONS))
    score, roll = measure()
    best_q, best_score = q.copy(), score
    gain = 1.0
    while best_score > 1.0 and used < budget and n > 2:
        phi = float(np.clip(roll / gain, -MAX_ROLL_STEP, MAX_ROLL_STEP))
        chain_from_q(q, a, P, R)
        turn = axis_angle_matrix(P[n - 1] - P[0], phi)
        rotate_points_about(P, 1, n - 1, P[0].copy(), turn)
        backward_reach(P, a, lo, hi, q, R, cons, v3, m33)
        used += 1
        if used < budget:
            used += inner(min(budget - used, INNER_ITERATIONS))
        score, new_roll = measure()
        if phi != 0.0:
            # the roll gained by this turn, wrapped so that a jump across +-pi reads small
            gained = (roll - new_roll + math.pi) % (2.0 * math.pi) - math.pi
            g = gained / phi
            # an ineffective turn (|g| tiny, its sign noise) keeps the previous direction
            gain = g if abs(g) >= MIN_ROLL_GAIN else math.copysign(MIN_ROLL_GAIN, gain)
        roll = new_roll
        if score < best_score:
            best_q, best_score = q.copy(), score
    return MethodOutput(q=best_q, iterations=max(used, 1), status=problem.reach_status())
