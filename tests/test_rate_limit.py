"""The controller's rate-limited command step (controller.rate_limited_step): a bounded
straight joint-space step towards the solution, taken only when it keeps the clearance;
otherwise the command is held. The straight arm lies 1 mm above a floor; pitching the
first joint down by the step would put the tool through it, pitching it up would not.
Clearances by the test-side FK (fk_oracle), not by the controller's measure."""

import math

import numpy as np
import pytest
from fk_oracle import half_space_clearance

from drake_snake import SnakeArm
from drake_snake.controller import HELD, MOVING, ON_TARGET, rate_limited_step
from drake_snake.solvers import Obstacles

RADIUS = 0.01
GAP = 0.001
STEP = math.radians(3.0)
FLOOR_POINT = [0.0, 0.0, -(RADIUS + GAP)]


@pytest.fixture(scope="module")
def arm():
    return SnakeArm(3, 0.1, RADIUS, -math.radians(45.0), math.radians(45.0))


def _floor_clearance(arm, q):
    return half_space_clearance(
        arm.link_lengths, arm.link_radii, q, [FLOOR_POINT], [[0.0, 0.0, 1.0]], [-1]
    )


def _target(pitch):
    q = np.zeros(6)
    q[1] = pitch  # the first module's pitch: + turns the arm down (-z), - up
    return q


@pytest.mark.parametrize("margin", [0.0, 0.0005])
def test_a_step_into_the_floor_is_held(arm, margin):
    floor = Obstacles(points=[FLOOR_POINT], normals=[[0.0, 0.0, 1.0]])
    q0 = np.zeros(6)
    assert _floor_clearance(arm, q0) == pytest.approx(GAP, abs=1e-12)
    q_to = _target(math.radians(20.0))
    # the bounded step alone would cut the floor: the tool drops 0.3 sin(3 deg) = 16 mm
    assert _floor_clearance(arm, _target(STEP)) < 0.0
    q, motion = rate_limited_step(arm, q0, q_to, STEP, obstacles=floor, margin=margin)
    assert motion == HELD
    np.testing.assert_array_equal(q, q0)


def test_a_step_away_from_the_floor_moves_by_the_bound(arm):
    floor = Obstacles(points=[FLOOR_POINT], normals=[[0.0, 0.0, 1.0]])
    q0 = np.zeros(6)
    q_to = _target(-math.radians(20.0))
    q, motion = rate_limited_step(arm, q0, q_to, STEP, obstacles=floor, margin=0.0005)
    assert motion == MOVING
    np.testing.assert_allclose(q, _target(-STEP), atol=1e-15)
    assert _floor_clearance(arm, q) >= GAP - 1e-12
    # within one step of the target: the target itself
    q, motion = rate_limited_step(arm, _target(-math.radians(18.0)), q_to, STEP, obstacles=floor)
    assert motion == ON_TARGET
    np.testing.assert_array_equal(q, q_to)
