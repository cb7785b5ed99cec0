"""The controller's rate-limited command step (controller.rate_limited_step): a bounded
straight joint-space step towards the solution, taken only when it keeps the clearance;
otherwise the command is held. The straight arm lies 1 mm above a floor; pitching the
first joint down by the step would put the tool through it, pitching it up would not.
A command on a bore's wall slides along it (ScfabrikCommand.slide). Clearances by the
test-side FK (fk_oracle), not by the controller's measure."""

import math

import numpy as np
import pytest
from fk_oracle import half_space_clearance, joint_points

from drake_snake import SnakeArm
from drake_snake.command import ScfabrikCommand
from drake_snake.controller import HELD, MOVING, ON_TARGET, rate_limited_step
from drake_snake.scenario import load_scenario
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


def _bore_clearance(arm, q, radius, entry):
    """Clearance (m) of the links to a straight bore along the base's x axis from
    x = entry: in a straight bore a link's distance from the axis is largest at an end
    of its part past the entry (the distance is convex along the link)."""
    P = joint_points(arm.link_lengths, q)
    c = math.inf
    for a, b, r in zip(P[:-1], P[1:], arm.link_radii, strict=True):
        if max(a[0], b[0]) < entry:
            continue
        ends = [a, b]
        if min(a[0], b[0]) < entry:  # the part of the link past the entry
            t = (entry - a[0]) / (b[0] - a[0])
            ends = [a + t * (b - a), b if b[0] >= entry else a]
        c = min(c, radius - r - max(math.hypot(p[1], p[2]) for p in ends))
    return c


def test_a_command_on_the_bore_wall_slides_along_it_to_the_solution():
    """straight_roll's target fixed at its middle waypoint from the first one: a 60 deg
    roll by winding in the bore. The command rides the margin on the wall and the
    straight joint-space step to the solution (also on the margin) cuts the wall's
    curve; the command slides along the wall instead, every update within the rate
    limit and clear, and ends on the target's solution, converged."""
    scenario = load_scenario("straight_roll")
    arm, pipe, p = scenario.make_arm(), scenario.make_pipe(), scenario.controller
    command = ScfabrikCommand(arm, p, pipe, scenario.controller_period)
    X_W = scenario.make_targets()
    q = command.solver.solve(command.X_BW @ X_W[0], q0=np.zeros(arm.nq)).q
    slides = []
    slide = command.slide
    command.slide = lambda *a: slides.append(slide(*a)) or slides[-1]
    radius, entry = scenario.pipe.radius, float(pipe.entry_point[0])
    last, met = np.eye(4)[:3].reshape(-1), False
    for _ in range(200):
        u = command.update(q, q, X_W[30], None, last, met)
        assert u.motion != HELD
        assert np.max(np.abs(u.q - q)) <= command.max_step * (1 + 1e-12)
        assert _bore_clearance(arm, u.q, radius, entry) >= p.clearance_margin - 1e-8
        q = u.q
        if u.result is not None:
            last, met = u.X_BT[:3].reshape(-1), u.motion == ON_TARGET and u.result.success
        if met:
            break
    assert met
    assert u.position_error <= p.tol_position and u.orientation_error <= p.tol_orientation
    # the straight steps were blocked, and the slide moved on
    assert any(s is not None for s in slides)
