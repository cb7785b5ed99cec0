"""The arm in manipulation's HardwareStation: added by model directives away from the
origin and rotated, held by a JointStiffnessDriver, driven by ScfabrikController; the
plant's own tool pose tracks the targets."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import SnakeArm

station_lib = pytest.importorskip("manipulation.station")

#: The weld of the arm's base in the world: off the origin, turned about every axis.
WELD_XYZ = [0.7, -0.4, 0.3]
WELD_RPY_DEG = [15.0, -10.0, 30.0]
SCENARIO = f"""
directives:
- add_model:
    name: snake_arm
    file: package://drake_snake/snake_arm.sdf
- add_weld:
    parent: world
    child: snake_arm::base
    X_PC:
      translation: {WELD_XYZ}
      rotation: !Rpy {{deg: {WELD_RPY_DEG}}}
plant_config:
  time_step: 0.001
"""
#: Every waypoint is held this long before the plant's tool is measured (s).
HOLD = 0.5
TRACKING_TOL = 1e-4  # 0.1 mm
#: The controller's own orientation tolerance (0.01 deg, ControllerParams' default).
ORIENTATION_TOL = np.radians(0.01)


def arm_of(plant, instance):
    """The SnakeArm of the paper arm welded in ``plant`` (SnakeArm.from_plant's job)."""
    X_WB = plant.GetFrameByName("base", instance).CalcPoseInWorld(plant.CreateDefaultContext())
    return SnakeArm.paper(X_WB=X_WB)


def _stiffness_driver():
    """PD gains per actuator, scaled like MakeSnakeStation's (station.pd_gains)."""
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm, joint_names
    from drake_snake.station import pd_gains

    plant = MultibodyPlant(0.001)
    instance = add_arm(plant)
    plant.Finalize()
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance)
    names = joint_names(SnakeArm.paper())
    gains = {
        n: station_lib.JointPdControllerGains(kp=p, kd=d)
        for n, p, d in zip(names, kp, kd, strict=True)
    }
    return station_lib.JointStiffnessDriver(gains=gains)


@pytest.fixture(scope="module")
def loop():
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_snake import ScfabrikController
    from drake_snake.resources import models_dir
    from drake_snake.station import TargetSource

    scenario = station_lib.LoadScenario(data=SCENARIO)
    scenario.model_drivers["snake_arm"] = _stiffness_driver()
    builder = DiagramBuilder()
    station = builder.AddSystem(
        station_lib.MakeHardwareStation(scenario, package_xmls=[str(models_dir() / "package.xml")])
    )
    plant = station.GetSubsystemByName("plant")
    instance = plant.GetModelInstanceByName("snake_arm")
    arm = arm_of(plant, instance)
    controller = builder.AddSystem(
        ScfabrikController(arm, 0.01, plant=plant, model_instance=instance)
    )
    # reachable targets: FK of smooth joint vectors within a third of the limits
    k = np.arange(arm.nq)
    qs = [0.25 * np.sin(0.7 * k + phase) for phase in (0.0, 0.4, 0.8)]
    X_WT = np.array([arm.X_WB @ arm.fk(q) for q in qs])
    source = builder.AddSystem(TargetSource(X_WT, HOLD, HOLD))
    builder.Connect(source.get_output_port(), controller.get_X_WT_desired_input_port())
    builder.Connect(
        station.GetOutputPort("query_object"), controller.get_geometry_query_input_port()
    )
    builder.Connect(
        controller.get_desired_state_output_port(), station.GetInputPort("snake_arm.desired_state")
    )
    simulator = Simulator(builder.Build())
    tool = plant.GetFrameByName("tool", instance)
    measured = []
    for i in range(len(X_WT)):
        simulator.AdvanceTo(source.waypoint_time(i))
        ctx = plant.GetMyContextFromRoot(simulator.get_context())
        measured.append(tool.CalcPoseInWorld(ctx).GetAsMatrix4())
    status = controller.GetStatus(controller.GetMyContextFromRoot(simulator.get_context()))
    return dict(arm=arm, plant=plant, instance=instance, X_WT=X_WT, measured=measured,
                status=status)  # fmt: skip


def test_the_hand_built_arm_is_the_plants_arm(loop):
    """Independent oracle: the plant's FK of random q against SnakeArm's."""
    plant, instance, arm = loop["plant"], loop["instance"], loop["arm"]
    np.testing.assert_allclose(arm.X_WB[:3, 3], WELD_XYZ, atol=1e-12)
    assert not np.allclose(arm.X_WB[:3, :3], np.eye(3))
    ctx = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool", instance)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(arm.q_lower, arm.q_upper)
        plant.SetPositions(ctx, instance, q)
        X = tool.CalcPoseInWorld(ctx).GetAsMatrix4()
        np.testing.assert_allclose(X, arm.X_WB @ arm.fk(q), atol=1e-12)


def test_the_plants_tool_tracks_every_target(loop):
    for X, X_d in zip(loop["measured"], loop["X_WT"], strict=True):
        assert np.linalg.norm(X[:3, 3] - X_d[:3, 3]) < TRACKING_TOL
        # the full rotation too, within the controller's own tolerance
        c = 0.5 * (np.trace(X[:3, :3].T @ X_d[:3, :3]) - 1.0)
        assert np.arccos(np.clip(c, -1.0, 1.0)) < ORIENTATION_TOL
    assert loop["status"]["converged"] == 1.0
    assert loop["status"]["target_valid"] == 1.0
