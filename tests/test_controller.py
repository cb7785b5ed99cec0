"""ScfabrikController, tested the way Drake tests its systems: ports, periods, feedthrough,
and each update against the function API it is made of."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_snake import Obstacles, SnakeArm, solve
from drake_snake.controller import (
    MOTION_CODES,
    SAME_TARGET_TOLERANCE,
    STATUS_FIELDS,
    STATUS_INDEX,
    STATUS_SIZE,
    ControllerParams,
    ScfabrikController,
    rate_limited_step,
    status_as_dict,
)
from drake_snake.environment import environment_pairs
from drake_snake.model import add_arm, arm_sdf
from drake_snake.pipe import Pipe
from drake_snake.scene import add_scene
from drake_snake.tracking import tracking_step

TIME_STEP = 0.01
X_WB = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.2, -0.1, 0.5]).GetAsMatrix4()
#: a joint speed limit no test motion reaches: the update is then the plain solve
UNLIMITED = ControllerParams(max_joint_speed=1e6)


@pytest.fixture(scope="module")
def arm():
    # a base frame away from world, so the world -> base conversion is exercised
    return SnakeArm.paper(X_WB=X_WB)


@pytest.fixture(scope="module")
def controller(arm):
    # built once: a Python system is never freed in drake 1.51
    return ScfabrikController(arm, TIME_STEP)


@pytest.fixture(scope="module")
def unlimited(arm):
    return ScfabrikController(arm, TIME_STEP, UNLIMITED)


def _q_reachable(arm):
    return np.radians(np.tile([6.0, -4.0], arm.n_modules)) * np.linspace(1.0, -1.0, arm.nq)


def _solve_kwargs(p):
    return dict(
        mode=p.mode,
        method=p.method,
        tol_position=p.tol_position,
        tol_orientation=p.tol_orientation,
        max_iterations=p.max_iterations,
        clearance_margin=p.clearance_margin,
    )


def test_ports_names_sizes_and_accessors(controller, arm):
    c = controller
    assert [c.get_input_port(i).get_name() for i in range(c.num_input_ports())] == [
        "X_WT_desired",
        "q_measured",
        "state",
        "geometry_query",
    ]
    assert [c.get_output_port(i).get_name() for i in range(c.num_output_ports())] == [
        "q_commanded",
        "desired_state",
        "status",
    ]
    assert c.get_X_WT_desired_input_port().get_index() == 0
    assert c.get_q_measured_input_port().size() == arm.nq
    assert c.get_state_input_port().size() == 2 * arm.nq
    assert c.get_geometry_query_input_port().get_name() == "geometry_query"
    assert c.get_q_commanded_output_port().size() == arm.nq
    assert c.get_desired_state_output_port().size() == 2 * arm.nq
    assert c.get_status_output_port().size() == STATUS_SIZE == len(STATUS_FIELDS)
    assert c.num_discrete_state_groups() == 4  # q, status, last target, velocity
    assert c.max_joint_step == pytest.approx(ControllerParams().max_joint_speed * TIME_STEP)


def test_no_direct_feedthrough(controller):
    for i in range(controller.num_input_ports()):
        for j in range(controller.num_output_ports()):
            assert not controller.HasDirectFeedthrough(i, j), (i, j)


def test_one_periodic_update_at_time_step(controller):
    attr = controller.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attr.period_sec() == TIME_STEP
    assert attr.offset_sec() == 0.0


def _one_update_and_its_solve(controller, arm):
    """One periodic update from a small warm bend towards a reachable target, and the
    function API's solve of the same step: (the update's discrete values, X_BT, the
    warm q, the tracking_step result)."""
    ctx = controller.CreateDefaultContext()
    X_WT = arm.X_WB @ arm.fk(_q_reachable(arm))
    controller.get_X_WT_desired_input_port().FixValue(ctx, RigidTransform(X_WT))
    q_warm = np.radians(np.tile([3.0, 2.0], arm.n_modules))
    controller.SetPositions(ctx, q_warm)
    values = controller.EvalUniquePeriodicDiscreteUpdate(ctx)
    X_BT = np.linalg.inv(arm.X_WB) @ X_WT
    res = tracking_step(arm, X_BT, q_warm, arm.fk(q_warm), **_solve_kwargs(controller.params))[0]
    return values, X_BT, q_warm, res


def test_update_equals_the_function_api(controller, arm):
    # one update = tracking_step from the commanded q, then rate_limited_step
    values, X_BT, q_warm, res = _one_update_and_its_solve(controller, arm)
    q_next, motion = rate_limited_step(arm, q_warm, res.q, controller.max_joint_step)
    assert motion == MOTION_CODES.index("moving")
    q = values.get_vector(0).get_value()
    np.testing.assert_allclose(q, q_next, rtol=0, atol=1e-12)
    # every joint moved by at most the limit, the largest by exactly it
    assert np.max(np.abs(q - q_warm)) == pytest.approx(controller.max_joint_step, rel=1e-12)
    np.testing.assert_allclose(
        values.get_vector(3).get_value(), (q - q_warm) / TIME_STEP, rtol=0, atol=1e-9
    )
    status = status_as_dict(values.get_vector(1).get_value())
    assert res.success
    assert status["converged"] == 0.0  # the command is not on the solution yet
    assert status["motion"] == MOTION_CODES.index("moving")
    assert status["max_joint_step"] == pytest.approx(controller.max_joint_step, rel=1e-12)
    X = arm.fk(q)
    assert status["position_error"] == pytest.approx(np.linalg.norm(X[:3, 3] - X_BT[:3, 3]))
    assert status["solution_position_error"] == pytest.approx(res.position_error, abs=1e-15)
    assert status["position_error"] > 100 * res.position_error


def test_unlimited_update_equals_a_direct_solve_call(unlimited, arm):
    values, X_BT, q_warm, res = _one_update_and_its_solve(unlimited, arm)
    np.testing.assert_allclose(values.get_vector(0).get_value(), res.q, rtol=0, atol=1e-12)
    status = status_as_dict(values.get_vector(1).get_value())
    assert res.success
    assert status["converged"] == 1.0
    assert status["motion"] == MOTION_CODES.index("on_target")
    assert status["target_valid"] == 1.0
    assert status["iterations"] == res.iterations
    assert status["position_error"] == pytest.approx(res.position_error, abs=1e-15)
    assert status["orientation_error"] == pytest.approx(res.orientation_error, abs=1e-15)
    assert math.isinf(status["min_clearance"])  # geometry_query not connected


def test_later_updates_are_local_tracking_steps(unlimited, arm):
    # after a first update, the next one starts from the state's q and takes SCFABRIK's
    # local step (Alg. 4), equal to the direct local_only call
    controller = unlimited
    ctx = controller.CreateDefaultContext()
    q1 = _q_reachable(arm)
    X1 = arm.X_WB @ arm.fk(q1)
    port = controller.get_X_WT_desired_input_port()
    port.FixValue(ctx, RigidTransform(X1))
    controller.SetPositions(ctx, q1)
    ctx.SetDiscreteState(controller.EvalUniquePeriodicDiscreteUpdate(ctx))
    q_state = controller.GetPositions(ctx)
    np.testing.assert_allclose(
        ctx.get_discrete_state(2).get_value().reshape(3, 4),
        (np.linalg.inv(arm.X_WB) @ X1)[:3],
        atol=1e-15,
    )
    q2 = q1 + np.radians(0.5)
    X2 = arm.X_WB @ arm.fk(q2)
    port.FixValue(ctx, RigidTransform(X2))
    values = controller.EvalUniquePeriodicDiscreteUpdate(ctx)
    res = solve(
        arm,
        np.linalg.inv(arm.X_WB) @ X2,
        q0=q_state,
        local_only=True,
        **_solve_kwargs(controller.params),
    )
    assert res.success
    np.testing.assert_allclose(values.get_vector(0).get_value(), res.q, rtol=0, atol=1e-12)


def test_an_unchanged_target_already_met_is_not_solved_again(unlimited, arm):
    ctx = unlimited.CreateDefaultContext()
    q1 = _q_reachable(arm)
    unlimited.get_X_WT_desired_input_port().FixValue(
        ctx, RigidTransform(arm.X_WB @ arm.fk(q1 + 0.01))
    )
    unlimited.SetPositions(ctx, q1)
    ctx.SetDiscreteState(unlimited.EvalUniquePeriodicDiscreteUpdate(ctx))
    first = unlimited.GetStatus(ctx)
    assert first["converged"] == 1.0 and first["iterations"] >= 0
    values = unlimited.EvalUniquePeriodicDiscreteUpdate(ctx)
    np.testing.assert_array_equal(values.get_vector(0).get_value(), unlimited.GetPositions(ctx))
    np.testing.assert_array_equal(values.get_vector(3).get_value(), np.zeros(arm.nq))
    again = status_as_dict(values.get_vector(1).get_value())
    assert again["iterations"] == 0.0 and again["converged"] == 1.0
    assert again["position_error"] == first["position_error"]


def test_a_target_off_by_round_off_is_the_same_target_a_larger_change_is_solved(unlimited, arm):
    ctx = unlimited.CreateDefaultContext()
    q1 = _q_reachable(arm)
    X_WT = arm.X_WB @ arm.fk(q1 + 0.01)
    port = unlimited.get_X_WT_desired_input_port()
    port.FixValue(ctx, RigidTransform(X_WT))
    unlimited.SetPositions(ctx, q1)
    ctx.SetDiscreteState(unlimited.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert unlimited.GetStatus(ctx)["converged"] == 1.0
    # the same pose up to round-off (a held trajectory after its knot): not solved again
    nudged = X_WT.copy()
    nudged[:3, 3] += 0.25 * SAME_TARGET_TOLERANCE
    port.FixValue(ctx, RigidTransform(nudged))
    values = unlimited.EvalUniquePeriodicDiscreteUpdate(ctx)
    again = status_as_dict(values.get_vector(1).get_value())
    assert again["iterations"] == 0.0 and again["converged"] == 1.0
    np.testing.assert_array_equal(values.get_vector(0).get_value(), unlimited.GetPositions(ctx))
    # a change beyond the tolerance is a new target: solved, and its error measured
    moved = X_WT.copy()
    moved[0, 3] += 1e-6
    port.FixValue(ctx, RigidTransform(moved))
    values = unlimited.EvalUniquePeriodicDiscreteUpdate(ctx)
    solved = status_as_dict(values.get_vector(1).get_value())
    assert solved["iterations"] > 0.0 and solved["converged"] == 1.0
    X = arm.fk(values.get_vector(0).get_value())
    target_B = np.linalg.inv(arm.X_WB) @ moved
    assert solved["position_error"] == pytest.approx(
        np.linalg.norm(X[:3, 3] - target_B[:3, 3]), abs=1e-12
    )


def test_outputs_come_from_state(controller, arm):
    ctx = controller.CreateDefaultContext()
    q = _q_reachable(arm)
    controller.SetPositions(ctx, q)
    np.testing.assert_array_equal(controller.get_q_commanded_output_port().Eval(ctx), q)
    x = controller.get_desired_state_output_port().Eval(ctx)
    np.testing.assert_array_equal(x, np.concatenate([q, np.zeros(arm.nq)]))
    status = controller.get_status_output_port().Eval(ctx)
    assert status[STATUS_INDEX["status_code"]] == -1.0  # nothing solved yet
    # with a velocity in state, desired_state ramps from the previous command to q
    v = np.full(arm.nq, 0.5)
    ctx.SetDiscreteState(3, v)
    for t, lag in (
        (0.0, TIME_STEP),
        (0.25 * TIME_STEP, 0.75 * TIME_STEP),
        (3.5 * TIME_STEP, 0.5 * TIME_STEP),
    ):
        ctx.SetTime(t)
        x = controller.get_desired_state_output_port().Eval(ctx)
        np.testing.assert_allclose(x[: arm.nq], q - v * lag, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(x[arm.nq :], v)


def test_unconnected_target_port_is_a_clear_error(controller):
    ctx = controller.CreateDefaultContext()
    with pytest.raises(RuntimeError, match="X_WT_desired.*not connected"):
        controller.EvalUniquePeriodicDiscreteUpdate(ctx)


def test_nan_target_holds_the_last_q_and_says_so(controller, arm):
    ctx = controller.CreateDefaultContext()
    q = _q_reachable(arm)
    controller.SetPositions(ctx, q)
    controller.get_X_WT_desired_input_port().FixValue(
        ctx, RigidTransform(RollPitchYaw(0, 0, 0), [np.nan, 0.0, 1.0])
    )
    values = controller.EvalUniquePeriodicDiscreteUpdate(ctx)
    np.testing.assert_array_equal(values.get_vector(0).get_value(), q)
    status = status_as_dict(values.get_vector(1).get_value())
    assert status["target_valid"] == 0.0
    assert status["converged"] == 0.0
    assert status["status_code"] == -1.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"time_step": 0.0}, "time_step"),
        ({"time_step": -0.01}, "time_step"),
        ({"time_step": float("nan")}, "time_step"),
        ({"params": ControllerParams(mode="bogus")}, "mode"),
        ({"params": ControllerParams(method="bogus")}, "method"),
        ({"params": ControllerParams(max_iterations=0)}, "max_iterations"),
        ({"params": ControllerParams(tol_position=0.0)}, "tol_position"),
        ({"params": ControllerParams(influence_distance=-1.0)}, "influence_distance"),
        ({"params": ControllerParams(clearance_margin=-1e-3)}, "clearance_margin"),
        ({"params": ControllerParams(max_joint_speed=0.0)}, "max_joint_speed"),
        ({"params": ControllerParams(max_joint_speed=float("inf"))}, "max_joint_speed"),
        ({"params": ControllerParams(use_pipe="yes")}, "use_pipe"),
        ({"params": ControllerParams(use_q_measured=1)}, "use_q_measured"),
        ({"params": {"mode": "pose"}}, "params"),
        ({"q_initial": np.zeros(3)}, "q_initial"),
        ({"q_initial": np.full(20, 2.0)}, "q_initial"),
    ],
)
def test_bad_configuration_is_a_value_error(arm, kwargs, match):
    args = {"time_step": TIME_STEP}
    args.update(kwargs)
    time_step = args.pop("time_step")
    with pytest.raises(ValueError, match=match):
        ScfabrikController(arm, time_step, **args)


def test_wrong_nq_against_the_plant_is_a_value_error(arm):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    small = SnakeArm(3, 0.2, 0.0275, -0.7, 0.7)
    record = add_scene(plant, small)
    plant.Finalize()
    with pytest.raises(ValueError, match="positions"):
        ScfabrikController(arm, TIME_STEP, plant=plant, model_instance=record.arm_instance)
    with pytest.raises(ValueError, match="together"):
        ScfabrikController(arm, TIME_STEP, plant=plant)


# ---------------------------------------------------------------- the arm and the plant
def _plant_with(arm, floating=False):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    if floating:
        instance = add_arm(plant, arm, weld=False)
        plant.Finalize()
        plant.SetDefaultFloatingBaseBodyPose(
            plant.GetBodyByName("base", instance), RigidTransform(arm.X_WB)
        )
    else:
        instance = add_scene(plant, arm).arm_instance
        plant.Finalize()
    return plant, scene_graph, instance


@pytest.fixture(scope="module")
def station_like():
    """The paper arm welded at x = 0.5 m with a 0.3 rad yaw, as a user's station has it."""
    X = RigidTransform(RollPitchYaw(0.0, 0.0, 0.3), [0.5, 0.0, 0.0]).GetAsMatrix4()
    arm = SnakeArm.paper(X_WB=X)
    return arm, _plant_with(arm)


def test_from_plant_reads_base_lengths_order_and_limits(station_like):
    arm, (plant, scene_graph, instance) = station_like
    got = SnakeArm.from_plant(plant, instance, scene_graph=scene_graph)
    np.testing.assert_allclose(got.X_WB, arm.X_WB, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.link_lengths, arm.link_lengths, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.link_radii, arm.link_radii, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(got.q_lower, arm.q_lower)
    np.testing.assert_array_equal(got.q_upper, arm.q_upper)
    # the plant's tool by its own kinematics against the arm's FK (an independent oracle)
    ctx = plant.CreateDefaultContext()
    q = np.random.default_rng(3).uniform(arm.q_lower, arm.q_upper)
    plant.SetPositions(ctx, instance, q)
    X = plant.CalcRelativeTransform(
        ctx, plant.world_frame(), plant.GetFrameByName("tool", instance)
    ).GetAsMatrix4()
    np.testing.assert_allclose(got.X_WB @ got.fk(q), X, rtol=0, atol=1e-12)


def test_from_plant_of_a_floating_base_uses_the_default_pose():
    X = RigidTransform(RollPitchYaw(0.2, 0.1, -0.4), [0.1, 0.3, 0.2]).GetAsMatrix4()
    arm = SnakeArm(4, [0.1, 0.2, 0.15, 0.1], 0.02, -0.5, 0.6, X_WB=X)
    plant, _, instance = _plant_with(arm, floating=True)
    got = SnakeArm.from_plant(plant, instance, link_radius=0.02)
    np.testing.assert_allclose(got.X_WB, X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.link_lengths, arm.link_lengths, rtol=0, atol=1e-12)


def test_from_plant_rejects_what_is_not_a_snake_arm(station_like):
    arm, (plant, scene_graph, instance) = station_like
    with pytest.raises(ValueError, match="link_radius"):
        SnakeArm.from_plant(plant, instance)
    with pytest.raises(ValueError, match="no frame 'gripper'"):
        SnakeArm.from_plant(plant, instance, link_radius=0.02, tool_frame="gripper")
    # a prismatic joint
    builder = DiagramBuilder()
    other, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    sdf = arm_sdf(SnakeArm(1, 0.2, 0.02, -0.5, 0.5), "odd").replace(
        '<joint name="pitch_0" type="revolute">', '<joint name="pitch_0" type="prismatic">'
    )
    (odd,) = Parser(other).AddModelsFromString(sdf, "sdf")
    other.WeldFrames(other.world_frame(), other.GetFrameByName("base", odd))
    other.Finalize()
    with pytest.raises(ValueError, match="prismatic"):
        SnakeArm.from_plant(other, odd, link_radius=0.02)
    # pitch about x instead of y: FK differs from SnakeArm's
    builder = DiagramBuilder()
    other, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    sdf = arm_sdf(SnakeArm(2, 0.2, 0.02, -0.5, 0.5), "odd")
    sdf = sdf.replace("<xyz>0 1 0</xyz>", "<xyz>1 0 0</xyz>", 1)
    (odd,) = Parser(other).AddModelsFromString(sdf, "sdf")
    other.WeldFrames(other.world_frame(), other.GetFrameByName("base", odd))
    other.Finalize()
    with pytest.raises(ValueError, match="kinematics"):
        SnakeArm.from_plant(other, odd, link_radius=0.02)


def test_an_arm_that_is_not_the_plants_is_a_value_error(station_like):
    arm, (plant, _, instance) = station_like
    with pytest.raises(ValueError, match="X_WB.*500 mm"):
        ScfabrikController(SnakeArm.paper(), TIME_STEP, plant=plant, model_instance=instance)
    longer = SnakeArm(10, [0.2] * 9 + [0.25], 0.0275, -np.pi / 4, np.pi / 4, X_WB=arm.X_WB)
    with pytest.raises(ValueError, match=r"link_lengths\[9\]"):
        ScfabrikController(longer, TIME_STEP, plant=plant, model_instance=instance)
    wider = SnakeArm(10, 0.2, 0.0275, -1.0, 1.0, X_WB=arm.X_WB)
    with pytest.raises(ValueError, match="joint limits"):
        ScfabrikController(wider, TIME_STEP, plant=plant, model_instance=instance)
    # narrower limits than the plant's are fine (the plant's stops lie outside)
    narrower = SnakeArm(10, 0.2, 0.0275, -0.5, 0.5, X_WB=arm.X_WB)
    ScfabrikController(narrower, TIME_STEP, plant=plant, model_instance=instance)


def test_without_an_arm_the_controller_takes_the_plants(station_like):
    arm, (plant, scene_graph, instance) = station_like
    c = ScfabrikController(
        None, TIME_STEP, plant=plant, model_instance=instance, scene_graph=scene_graph
    )
    np.testing.assert_allclose(c.arm.X_WB, arm.X_WB, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.arm.link_radii, arm.link_radii)
    with pytest.raises(ValueError, match="arm"):
        ScfabrikController(None, TIME_STEP)


def test_params_are_copied_and_frozen(arm):
    p = ControllerParams(max_joint_speed=0.5)
    c = ScfabrikController(arm, TIME_STEP, p)
    p.mode = "bogus"
    p.max_joint_speed = 100.0
    assert c.params.mode == "pose" and c.params.max_joint_speed == 0.5
    got = c.params
    got.use_pipe = False
    assert c.params.use_pipe is True
    assert c.max_joint_step == pytest.approx(0.5 * TIME_STEP)


def test_the_state_port_takes_the_plants_q_v(arm):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    instance = add_scene(plant, arm).arm_instance
    plant.Finalize()
    q_m = _q_reachable(arm)
    plant.SetDefaultPositions(instance, q_m)
    c = builder.AddSystem(ScfabrikController(arm, TIME_STEP, plant=plant, model_instance=instance))
    builder.Connect(plant.get_state_output_port(instance), c.get_state_input_port())
    builder.Connect(c.get_desired_state_output_port(), plant.get_desired_state_input_port(instance))
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X_WT_desired")
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.get_input_port(0).FixValue(ctx, RigidTransform(arm.X_WB @ arm.fk(q_m)))
    sim.Initialize()
    np.testing.assert_array_equal(c.GetPositions(c.GetMyContextFromRoot(ctx)), q_m)
    sim.AdvanceTo(0.05)
    assert c.GetStatus(c.GetMyContextFromRoot(ctx))["converged"] == 1.0


def test_q_measured_and_state_together_is_misuse(arm):
    builder = DiagramBuilder()
    c = builder.AddSystem(ScfabrikController(arm, TIME_STEP))
    q_m = _q_reachable(arm)
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(q_m)).get_output_port(),
        c.get_q_measured_input_port(),
    )
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(np.concatenate([q_m, 0 * q_m]))).get_output_port(),
        c.get_state_input_port(),
    )
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X_WT_desired")
    diagram = builder.Build()
    sim = Simulator(diagram)
    diagram.get_input_port(0).FixValue(
        sim.get_mutable_context(), RigidTransform(arm.X_WB @ arm.fk(q_m))
    )
    with pytest.raises(RuntimeError, match="'q_measured' or 'state'"):
        sim.Initialize()


def test_set_positions_validates(controller):
    ctx = controller.CreateDefaultContext()
    with pytest.raises(ValueError, match="shape"):
        controller.SetPositions(ctx, np.zeros(4))
    with pytest.raises(ValueError, match="limits"):
        controller.SetPositions(ctx, np.full(20, 1.0))


def test_initialization_seeds_q_from_q_measured(arm):
    builder = DiagramBuilder()
    c = builder.AddSystem(ScfabrikController(arm, TIME_STEP))
    q_m = _q_reachable(arm)
    src = builder.AddSystem(ConstantVectorSource(q_m))
    builder.Connect(src.get_output_port(), c.get_q_measured_input_port())
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X_WT_desired")
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.get_input_port(0).FixValue(ctx, RigidTransform(arm.X_WB @ arm.fk(q_m)))
    sim.Initialize()
    np.testing.assert_array_equal(c.GetPositions(c.GetMyContextFromRoot(ctx)), q_m)


def test_initialization_without_q_measured_keeps_the_set_q(controller, arm):
    ctx = controller.CreateDefaultContext()
    q = _q_reachable(arm)
    controller.SetPositions(ctx, q)
    controller.get_X_WT_desired_input_port().FixValue(ctx, RigidTransform(arm.X_WB @ arm.fk(q)))
    sim = Simulator(controller, ctx)
    sim.Initialize()
    np.testing.assert_array_equal(controller.GetPositions(ctx), q)


# ---------------------------------------------------------------- SceneGraph distances
class _Sphere:
    name = "ball"
    shape = "sphere"
    rpy = (0.0, 0.0, 0.0)

    def __init__(self, radius, xyz):
        self.size = [radius]
        self.xyz = list(xyz)


@pytest.fixture(scope="module")
def obstacle_rig():
    """A diagram: plant with the free arm + a ball next to link 4, the controller reading
    SceneGraph's query port; plus the same with a pipe whose wall is near the arm."""
    arm = SnakeArm.paper()
    q = np.zeros(arm.nq)
    p_link = arm.joint_points(q)[4] + [0.1, 0.0, 0.0]
    ball = _Sphere(0.05, p_link + [0.0, 0.0, 0.0275 + 0.05 + 0.02])  # 20 mm above link 4
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    record = add_scene(plant, arm, obstacles=[ball])
    plant.Finalize()
    c = builder.AddSystem(
        ScfabrikController(
            arm, TIME_STEP, UNLIMITED, plant=plant, model_instance=record.arm_instance
        )
    )
    builder.Connect(scene_graph.get_query_output_port(), c.get_geometry_query_input_port())
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X_WT_desired")
    diagram = builder.Build()
    return arm, diagram, plant, scene_graph, c, record, q


def test_scenegraph_pairs_become_solver_half_spaces(obstacle_rig):
    arm, diagram, plant, scene_graph, c, record, q = obstacle_rig
    ctx = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q)
    # a target that bends the arm up toward the ball
    q_up = np.zeros(arm.nq)
    q_up[1::2] = np.radians(-4.0)
    X_WT = arm.fk(q_up)
    diagram.get_input_port(0).FixValue(ctx, RigidTransform(X_WT))
    cc = c.GetMyContextFromRoot(ctx)
    c.SetPositions(cc, q)
    values = c.EvalUniquePeriodicDiscreteUpdate(cc)
    status = status_as_dict(values.get_vector(1).get_value())

    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))
    pairs = environment_pairs(query, record.arm_geometry_ids, c.params.influence_distance)
    assert len(pairs) >= 1
    assert {e.other_id for e in pairs} == set(record.obstacle_geometry_ids)
    assert status["num_obstacle_constraints"] == len(pairs)
    assert status["min_clearance"] == pytest.approx(min(e.distance for e in pairs))
    assert status["min_clearance"] == pytest.approx(0.02, abs=1e-6)
    # the witness point lies on the ball and the normal points from it to the arm (down)
    ball_centre = np.asarray(query.GetPoseInWorld(record.obstacle_geometry_ids[0]).translation())
    link_of = {gid: k for k, gid in enumerate(record.arm_geometry_ids)}
    for e in pairs:
        assert np.linalg.norm(e.p_WC - ball_centre) == pytest.approx(0.05, abs=1e-9)
        assert e.nhat_W[2] < -0.99
        assert link_of[e.arm_id] in (3, 4, 5)  # the links under the ball

    # base frame = world here; each row binds the link SceneGraph measured it for
    obstacles = Obstacles(
        np.array([e.p_WC for e in pairs]),
        np.array([e.nhat_W for e in pairs]),
        np.array([link_of[e.arm_id] for e in pairs]),
    )
    res = tracking_step(arm, X_WT, q, arm.fk(q), obstacles=obstacles, **_solve_kwargs(c.params))[0]
    np.testing.assert_allclose(values.get_vector(0).get_value(), res.q, rtol=0, atol=1e-12)
    assert status["solver_clearance"] == pytest.approx(res.clearance)


def test_geometry_query_needs_the_plant(obstacle_rig):
    arm, _, _, scene_graph, _, _, _ = obstacle_rig
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    add_scene(plant, arm)
    plant.Finalize()
    c = builder.AddSystem(ScfabrikController(arm, TIME_STEP))
    builder.Connect(sg.get_query_output_port(), c.get_geometry_query_input_port())
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X")
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    diagram.get_input_port(0).FixValue(ctx, RigidTransform(arm.fk(np.zeros(arm.nq))))
    with pytest.raises(ValueError, match="plant and model_instance"):
        c.EvalUniquePeriodicDiscreteUpdate(c.GetMyContextFromRoot(ctx))


@pytest.fixture(scope="module")
def pipe_rig():
    """The arm lying in a straight pipe whose wall is within the influence distance."""
    arm = SnakeArm.paper()
    pipe = Pipe([[0.3, 0.0, 0.0], [2.6, 0.0, 0.0]], 0.07)  # 42.5 mm from link surface
    out = {}
    for use_pipe in (True, False):
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
        record = add_scene(plant, arm, pipe)
        plant.Finalize()
        c = builder.AddSystem(
            ScfabrikController(
                arm,
                TIME_STEP,
                ControllerParams(use_pipe=use_pipe),
                plant=plant,
                model_instance=record.arm_instance,
                pipe=pipe,
                pipe_geometry_ids=record.pipe_geometry_ids,
            )
        )
        builder.Connect(sg.get_query_output_port(), c.get_geometry_query_input_port())
        builder.ExportInput(c.get_X_WT_desired_input_port(), "X")
        out[use_pipe] = (builder.Build(), c)
    return arm, pipe, out


@pytest.mark.parametrize("use_pipe", [True, False])
def test_pipe_wall_pairs_are_constraints_only_without_the_analytic_pipe(pipe_rig, use_pipe):
    arm, pipe, rigs = pipe_rig
    diagram, c = rigs[use_pipe]
    ctx = diagram.CreateDefaultContext()
    q = np.zeros(arm.nq)
    diagram.get_input_port(0).FixValue(ctx, RigidTransform(arm.fk(q)))
    values = c.EvalUniquePeriodicDiscreteUpdate(c.GetMyContextFromRoot(ctx))
    status = status_as_dict(values.get_vector(1).get_value())
    analytic = pipe.clearance(arm, q)[1]
    # the measured clearance is SceneGraph's, the wall's pieces lie outside the bore
    assert analytic - 1e-9 <= status["min_clearance"] <= analytic + 0.01
    if use_pipe:
        assert status["num_obstacle_constraints"] == 0
    else:
        assert status["num_obstacle_constraints"] > 0
