"""A snake robot that is not the paper arm (16 single-axis modules, alternating axes) in
manipulation's HardwareStation: added by model directives away from the origin and
rotated, held by a JointStiffnessDriver, driven by ScfabrikController(arm=None), which
reads the chain from the station's plant; the plant's own tool pose tracks the targets."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake.chain import SerialChain

station_lib = pytest.importorskip("manipulation.station")

WELD_XYZ = [0.5, 0.3, 0.2]
SCENARIO = f"""
directives:
- add_model:
    name: snake
    file: package://drake_snake/corpus/alternating_snake_16.urdf
- add_weld:
    parent: world
    child: snake::base
    X_PC:
      translation: {WELD_XYZ}
      rotation: !Rpy {{deg: [0.0, 20.0, -35.0]}}
plant_config:
  time_step: 0.001
"""
HOLD = 2.0  # the largest move is rate-limited and settles in about 1.5 s
TRACKING_TOL = 1e-4  # 0.1 mm
ORIENTATION_TOL = np.radians(0.01)
#: the diagram and simulator, kept for the session: a diagram holding a Python system is
#: not to be freed under the systems that still refer to its plant
_KEEP = []


def _stiffness_driver():
    """PD gains per joint, scaled as MakeSnakeStation scales them (station.pd_gains)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.resources import add_package
    from drake_snake.station import pd_gains

    plant = MultibodyPlant(0.001)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url="package://drake_snake/corpus/alternating_snake_16.urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance)
    # the driver's gains are keyed by actuator name (the URDF's transmissions name them)
    names = [plant.get_joint_actuator(a).name() for a in plant.GetJointActuatorIndices(instance)]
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
    scenario.model_drivers["snake"] = _stiffness_driver()
    builder = DiagramBuilder()
    station = builder.AddSystem(
        station_lib.MakeHardwareStation(scenario, package_xmls=[str(models_dir() / "package.xml")])
    )
    plant = station.GetSubsystemByName("plant")
    scene_graph = station.GetSubsystemByName("scene_graph")
    instance = plant.GetModelInstanceByName("snake")
    controller = builder.AddSystem(
        ScfabrikController(
            None, 0.01, plant=plant, model_instance=instance, scene_graph=scene_graph
        )
    )
    arm = controller.arm
    k = np.arange(arm.nq)
    qs = [0.3 * np.sin(0.6 * k + phase) for phase in (0.0, 0.5, 1.0)]
    X_WT = np.array([arm.X_WB @ arm.fk(q) for q in qs])
    source = builder.AddSystem(TargetSource(X_WT, HOLD, HOLD))
    builder.Connect(source.get_output_port(), controller.get_X_WT_desired_input_port())
    builder.Connect(
        station.GetOutputPort("query_object"), controller.get_geometry_query_input_port()
    )
    builder.Connect(
        controller.get_desired_state_output_port(), station.GetInputPort("snake.desired_state")
    )
    simulator = Simulator(builder.Build())
    _KEEP.append((simulator, station, controller))
    tool = plant.GetFrameByName("tool", instance)
    measured = []
    for i in range(len(X_WT)):
        simulator.AdvanceTo(source.waypoint_time(i))
        ctx = plant.GetMyContextFromRoot(simulator.get_context())
        measured.append(tool.CalcPoseInWorld(ctx).GetAsMatrix4())
    status = controller.GetStatus(controller.GetMyContextFromRoot(simulator.get_context()))
    return dict(arm=arm, plant=plant, instance=instance, X_WT=X_WT, measured=measured,
                status=status)  # fmt: skip


def test_the_controller_reads_the_chain_of_the_station_plant(loop):
    """Independent oracle: the plant's FK of random q against the chain's."""
    arm, plant, instance = loop["arm"], loop["plant"], loop["instance"]
    assert isinstance(arm, SerialChain) and arm.nq == 16
    np.testing.assert_allclose(arm.link_radii, 0.02)
    ctx = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool", instance)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(arm.q_lower, arm.q_upper)
        plant.SetPositions(ctx, instance, q)
        X = tool.CalcPoseInWorld(ctx).GetAsMatrix4()
        np.testing.assert_allclose(X, arm.X_WB @ arm.fk(q), atol=1e-12)


def test_the_plants_tool_tracks_every_target(loop):
    for X, X_d in zip(loop["measured"], loop["X_WT"], strict=True):
        assert np.linalg.norm(X[:3, 3] - X_d[:3, 3]) < TRACKING_TOL
        c = 0.5 * (np.trace(X[:3, :3].T @ X_d[:3, :3]) - 1.0)
        assert np.arccos(np.clip(c, -1.0, 1.0)) < ORIENTATION_TOL
    assert loop["status"]["converged"] == 1.0
