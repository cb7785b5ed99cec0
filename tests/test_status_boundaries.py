"""The status logic at its boundaries, through solve(): each tolerance just met and just
missed, the clearance exactly at, just above and just below the margin, and every
Status value reached on purpose.

The cases are built so that the best configuration is known in closed form (a one-
module arm held by its yaw limit, an arm whose joints are fixed, the straight arm for a
target straight ahead beyond its reach), so each expected error or clearance is an
exact number computed here, not read back from the solver.
"""

import math

import numpy as np
import pytest

from drake_snake import SnakeArm, Status, solve
from drake_snake.pipe import Pipe
from drake_snake.solvers import Obstacles

#: the yaw limit of the one-module arm and the target's yaw beyond it
YAW_LIMIT = math.radians(20.0)
TARGET_YAW = math.radians(26.0)
LINK = 0.25
#: relative offset of a tolerance from the exact error: "just inside/outside"
NEAR = 1e-6
METHODS = ("scfabrik", "dls", "fabrik", "improved")


def yaw_pose(yaw, length=LINK):
    """The tool pose of a one-module arm at this yaw and zero pitch."""
    c, s = math.cos(yaw), math.sin(yaw)
    X = np.eye(4)
    X[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    X[:3, 3] = [length * c, length * s, 0.0]
    return X


@pytest.fixture(scope="module")
def one_module():
    """Yaw within +-20 deg, pitch fixed at 0: a target at 26 deg yaw is best met at the
    yaw limit, with a known position and orientation error."""
    return SnakeArm(1, LINK, 0.02, [-YAW_LIMIT, 0.0], [YAW_LIMIT, 0.0])


def exact_errors():
    """Position and orientation error of the best configuration (yaw at its limit)."""
    gap = TARGET_YAW - YAW_LIMIT
    return 2.0 * LINK * math.sin(0.5 * gap), gap


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("mode", ["pointing", "pose"])
def test_orientation_tolerance_just_met_and_just_missed(one_module, method, mode):
    pos, ori = exact_errors()
    X = yaw_pose(TARGET_YAW)
    kw = dict(mode=mode, method=method, tol_position=1.0)
    met = solve(one_module, X, tol_orientation=ori * (1.0 + NEAR), **kw)
    assert met.q_raw is not None
    np.testing.assert_allclose(met.q, [YAW_LIMIT, 0.0], atol=1e-9)
    assert met.orientation_error == pytest.approx(ori, abs=1e-12)
    assert met.position_error == pytest.approx(pos, abs=1e-12)
    assert met.status is Status.CONVERGED and met.success
    for scale in (1.0 - NEAR, 0.5, 0.15):
        missed = solve(one_module, X, tol_orientation=ori * scale, **kw)
        assert missed.orientation_error == pytest.approx(ori, abs=1e-12)
        # reachable (|p| = link length), so not UNREACHABLE: the budget ran out
        assert missed.status is Status.MAX_ITERATIONS, scale
        assert not missed.success


@pytest.mark.parametrize("method", METHODS)
def test_position_tolerance_just_met_and_just_missed(one_module, method):
    pos, _ = exact_errors()
    X = yaw_pose(TARGET_YAW)
    met = solve(one_module, X, mode="position", method=method, tol_position=pos * (1 + NEAR))
    assert met.position_error == pytest.approx(pos, abs=1e-12)
    assert met.orientation_error == 0.0
    assert met.status is Status.CONVERGED
    for scale in (1.0 - NEAR, 0.5, 0.15):
        missed = solve(one_module, X, mode="position", method=method, tol_position=pos * scale)
        assert missed.position_error == pytest.approx(pos, abs=1e-12)
        assert missed.status is Status.MAX_ITERATIONS, scale


def test_unreachable_target_straight_ahead():
    """Beyond the stretched arm: the best is the straight arm, |error| = distance - L."""
    arm = SnakeArm(4, 0.25, 0.02, -0.5, 0.5)
    beyond = 0.125
    p = np.array([arm.length + beyond, 0.0, 0.0])
    res = solve(arm, p, mode="position", method="dls")
    assert res.position_error == pytest.approx(beyond, abs=1e-12)
    assert res.status is Status.UNREACHABLE
    # a tolerance that the straight arm meets makes even this target converged
    res = solve(arm, p, mode="position", method="dls", tol_position=beyond * (1 + NEAR))
    assert res.status is Status.CONVERGED
    res = solve(arm, p, mode="position", method="dls", tol_position=beyond * (1 - NEAR))
    assert res.status is Status.UNREACHABLE
    # just inside the reach it is not unreachable, whatever the method achieves
    p_in = np.array([arm.length - 1e-3, 0.0, 0.0])
    for method in ("scfabrik", "dls"):
        res = solve(arm, p_in, mode="position", method=method)
        assert res.status is Status.CONVERGED, method


@pytest.mark.parametrize("method", ["scfabrik", "fabrik", "two_layer", "dls"])
def test_unreachable_for_every_method(method):
    arm = SnakeArm.paper()
    X = np.eye(4)
    X[:3, 3] = [0.3, arm.length, 0.2]  # |p| > L
    res = solve(arm, X, mode="pose", method=method)
    assert res.status is Status.UNREACHABLE and not res.success
    assert res.position_error >= np.linalg.norm(X[:3, 3]) - arm.length - 1e-12


# ---------------------------------------------------------------------- clearance margin
R_LINK = 0.03125  # exactly representable, so the clearances below are exact
MARGIN = 0.0625


@pytest.fixture(scope="module")
def fixed_arm():
    """Every joint fixed at 0: the arm lies along base x whatever a method tries, so its
    clearance to a plane below is exactly the plane's depth minus the link radius."""
    return SnakeArm(2, 0.25, R_LINK, 0.0, 0.0)


def floor_at(depth):
    """A half-space whose surface is the plane z = -depth, free side up."""
    return Obstacles(points=[[0.0, 0.0, -depth]], normals=[[0.0, 0.0, 1.0]])


@pytest.mark.parametrize("method", ["scfabrik", "dls", "fabrik"])
@pytest.mark.parametrize(
    "offset, expected",
    [
        (0.0, Status.CONVERGED),  # exactly at the margin
        (1e-6, Status.CONVERGED),  # just above
        (5e-10, Status.CONVERGED),  # below by less than the documented 1e-9 slack
        (-1e-6, Status.OBSTRUCTED),  # just below
        (-3e-3, Status.OBSTRUCTED),
        (-MARGIN, Status.OBSTRUCTED),  # touching: clearance 0 under a margin
    ],
)
def test_clearance_at_and_around_the_margin(fixed_arm, method, offset, expected):
    X = fixed_arm.fk(np.zeros(4))
    obstacles = floor_at(R_LINK + MARGIN + offset)
    res = solve(
        fixed_arm, X, mode="pose", method=method, obstacles=obstacles, clearance_margin=MARGIN
    )
    np.testing.assert_array_equal(res.q, np.zeros(4))
    assert res.position_error == 0.0
    assert res.clearance == pytest.approx(MARGIN + offset, abs=1e-15)
    assert res.status is expected
    assert res.success is (expected is Status.CONVERGED)


def test_one_millimetre_clearance_under_a_five_millimetre_margin(fixed_arm):
    X = fixed_arm.fk(np.zeros(4))
    res = solve(fixed_arm, X, obstacles=floor_at(R_LINK + 0.001), clearance_margin=0.005)
    assert res.clearance == pytest.approx(0.001, abs=1e-15)
    assert res.status is Status.OBSTRUCTED and not res.success
    # the same clearance with no margin asked for is fine
    res = solve(fixed_arm, X, obstacles=floor_at(R_LINK + 0.001), clearance_margin=0.0)
    assert res.status is Status.CONVERGED


def test_pipe_clearance_around_the_margin(fixed_arm):
    """Straight arm on the axis of a straight pipe: clearance = bore - link radius."""
    pipe = Pipe([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 0.125)
    X = fixed_arm.fk(np.zeros(4))
    free = 0.125 - R_LINK
    for margin, expected in ((free - 1e-6, Status.CONVERGED), (0.5 * free, Status.CONVERGED)):
        res = solve(fixed_arm, X, pipe=pipe, clearance_margin=margin)
        assert res.clearance == pytest.approx(free, abs=1e-15)
        assert res.status is expected
    # off the axis by d: clearance free - d, a margin above it is OBSTRUCTED
    shifted = Pipe([[0.0, 0.0, 0.01], [1.0, 0.0, 0.01]], 0.125)
    res = solve(fixed_arm, X, pipe=shifted, clearance_margin=free - 0.01 + 1e-6)
    assert res.clearance == pytest.approx(free - 0.01, abs=1e-12)
    assert res.status is Status.OBSTRUCTED
    res = solve(fixed_arm, X, pipe=shifted, clearance_margin=free - 0.01 - 1e-6)
    assert res.status is Status.CONVERGED


def test_obstructed_target_inside_an_obstacle():
    """A tool target inside an obstacle: met only by cutting it. DLS (blind to it)
    meets the target inside, which finish() reports OBSTRUCTED; scfabrik keeps clear
    and so cannot meet it."""
    arm = SnakeArm.paper()
    q = np.radians(np.tile([8.0, -6.0], arm.n_modules))
    X = arm.fk(q)
    tip = X[:3, 3]
    # everything above 5 cm under the tool is obstacle (the base is well below)
    obstacles = Obstacles(points=[tip - [0.0, 0.0, 0.05]], normals=[[0.0, 0.0, -1.0]])
    res = solve(arm, X, method="dls", obstacles=obstacles)
    assert res.status is Status.OBSTRUCTED and not res.success
    assert res.position_error <= 1e-5 and res.clearance < 0.0
    res = solve(arm, X, method="scfabrik", obstacles=obstacles)
    assert res.status in (Status.OBSTRUCTED, Status.MAX_ITERATIONS) and not res.success
    # its answer stays clear: every joint point (the links' ends) below the surface
    P = arm.joint_points(res.q)
    assert np.min((tip[2] - 0.05) - P[:, 2]) >= arm.link_radii[0] - 1e-9


def test_every_status_value_is_reached(one_module, fixed_arm):
    seen = set()
    X = yaw_pose(TARGET_YAW)
    seen.add(solve(one_module, X, mode="pose", tol_orientation=1.0, tol_position=1.0).status)
    seen.add(solve(one_module, X, mode="pose").status)
    seen.add(solve(one_module, [1.0, 0.0, 0.0], mode="position").status)
    X0 = fixed_arm.fk(np.zeros(4))
    seen.add(solve(fixed_arm, X0, obstacles=floor_at(R_LINK), clearance_margin=0.01).status)
    assert seen == set(Status)


# ---------------------------------------------------------------------- the controller
@pytest.fixture(scope="module")
def controller_rig():
    from drake_snake.controller import ScfabrikController

    arm = SnakeArm.paper()
    # built once: a Python system is never freed in drake 1.51
    return arm, ScfabrikController(arm, 0.01)


def test_controller_reports_a_failing_solve(controller_rig):
    from pydrake.math import RigidTransform

    from drake_snake.controller import STATUS_CODES, status_as_dict

    arm, controller = controller_rig
    ctx = controller.CreateDefaultContext()
    X = np.eye(4)
    X[:3, 3] = [arm.length + 0.5, 0.0, 0.0]  # beyond reach
    controller.get_X_WT_desired_input_port().FixValue(ctx, RigidTransform(X))
    q_start = np.radians(np.tile([3.0, 2.0], arm.n_modules))
    controller.SetPositions(ctx, q_start)
    values = controller.EvalUniquePeriodicDiscreteUpdate(ctx)
    status = status_as_dict(values.get_vector(1).get_value())
    assert status["converged"] == 0.0
    assert STATUS_CODES[int(status["status_code"])] is Status.UNREACHABLE
    assert status["target_valid"] == 1.0
    assert status["position_error"] >= 0.5 - 1e-9
    q = values.get_vector(0).get_value()
    assert np.all(np.isfinite(q)) and arm.within_limits(q)
