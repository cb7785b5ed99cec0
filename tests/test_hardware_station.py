"""The arm in manipulation's HardwareStation: added by model directives away from the
origin and rotated, held by a JointStiffnessDriver, driven by ScfabrikController; the
plant's own tool pose tracks the targets. And one scenario file for both worlds
(diagrams/hardware_station.yaml): load_scenario and MakeSnakeStation read it, and so do
manipulation's LoadScenario and MakeHardwareStation, the pipe added by PipeCallback."""

from __future__ import annotations

import re
from pathlib import Path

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


# ---------------------------------------------------------------------- one file, both worlds
#: the built-in scenario shared by MakeSnakeStation and MakeHardwareStation
SHARED = Path(__file__).resolve().parents[1] / "diagrams" / "hardware_station.yaml"


@pytest.fixture(scope="module")
def shared_loop():
    """The shared file in MakeHardwareStation: the pipe through PipeCallback, the gains
    from load_station_scenario, ScfabrikController on the station's plant and query."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_snake import ScfabrikController, solve
    from drake_snake.hardware_station import PipeCallback, load_station_scenario
    from drake_snake.resources import models_dir
    from drake_snake.scenario import load_scenario
    from drake_snake.station import TargetSource

    snake = load_scenario(SHARED)
    hw = load_station_scenario(SHARED)
    callback = PipeCallback(snake)
    builder = DiagramBuilder()
    station = builder.AddSystem(
        station_lib.MakeHardwareStation(
            hw,
            package_xmls=[str(models_dir() / "package.xml")],
            parser_prefinalize_callback=callback,
        )
    )
    plant = station.GetSubsystemByName("plant")
    instance = plant.GetModelInstanceByName("snake_arm")
    arm, pipe, X_WT = snake.make_arm(), snake.make_pipe(), snake.make_targets()[:3]
    margin = snake.controller.clearance_margin
    q0 = solve(arm, np.linalg.inv(arm.X_WB) @ X_WT[0], pipe=pipe, clearance_margin=margin).q
    controller = builder.AddSystem(
        ScfabrikController(
            arm,
            snake.controller_period,
            snake.controller,
            plant=plant,
            model_instance=instance,
            pipe=pipe,
            pipe_geometry_ids=callback.pipe_geometry_ids,
            q_initial=q0,
        )
    )
    source = builder.AddSystem(TargetSource(X_WT, snake.settle_time, snake.segment_duration))
    builder.Connect(source.get_output_port(), controller.get_X_WT_desired_input_port())
    builder.Connect(
        station.GetOutputPort("query_object"), controller.get_geometry_query_input_port()
    )
    builder.Connect(
        controller.get_desired_state_output_port(), station.GetInputPort("snake_arm.desired_state")
    )
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(root), instance, q0)
    tool = plant.GetFrameByName("tool", instance)
    measured, wall = [], []
    for i in range(len(X_WT)):
        simulator.AdvanceTo(source.waypoint_time(i))
        measured.append(tool.CalcPoseInWorld(plant.GetMyContextFromRoot(root)).GetAsMatrix4())
        wall.append(
            controller.GetStatus(controller.GetMyContextFromRoot(root))["min_wall_clearance"]
        )
    return dict(snake=snake, hw=hw, plant=plant, instance=instance, callback=callback,
                X_WT=X_WT, measured=measured, wall=wall)  # fmt: skip


def test_the_shared_file_gives_both_worlds_the_same_arm(shared_loop):
    plant, instance, snake = shared_loop["plant"], shared_loop["instance"], shared_loop["snake"]
    X_WB = plant.GetFrameByName("base", instance).CalcPoseInWorld(plant.CreateDefaultContext())
    np.testing.assert_allclose(snake.make_arm().X_WB, X_WB.GetAsMatrix4(), atol=1e-12)
    np.testing.assert_allclose(X_WB.translation(), [0.0, 0.0, 0.5], atol=1e-12)
    # the driver's gains: one per actuator, the ones MakeSnakeStation's PD would use
    from drake_snake.hardware_station import joint_stiffness_gains

    gains = shared_loop["hw"].model_drivers["snake_arm"].gains
    names = [plant.get_joint_actuator(a).name() for a in plant.GetJointActuatorIndices(instance)]
    assert list(gains) == names
    again = joint_stiffness_gains(plant, instance)
    for n in names:
        assert gains[n].kp == pytest.approx(again[n].kp, rel=1e-9)
        assert gains[n].kd == pytest.approx(again[n].kd, rel=1e-9)
        assert gains[n].kp > 0.0 and gains[n].kd > 0.0
    # the pipe wall is in the station's plant, and the callback says which geometries
    assert len(shared_loop["callback"].pipe_geometry_ids) > 10


def test_the_shared_file_tracks_in_the_hardware_station_clear_of_the_wall(shared_loop):
    for X, X_d in zip(shared_loop["measured"], shared_loop["X_WT"], strict=True):
        assert np.linalg.norm(X[:3, 3] - X_d[:3, 3]) < TRACKING_TOL
    # SceneGraph's distance from the links to the station's wall pieces
    margin = shared_loop["snake"].controller.clearance_margin
    assert min(shared_loop["wall"]) >= margin - 1e-4, shared_loop["wall"]


def test_the_shared_file_runs_in_the_snake_station():
    from drake_snake.demo import run_scenario
    from drake_snake.scenario import load_scenario

    snake = load_scenario(SHARED)
    duration = snake.settle_time + 2 * snake.segment_duration
    summary = run_scenario(snake, duration=duration, meshcat=False, progress=False)
    assert summary["waypoints_measured"] == 3
    assert summary["max_tool_position_error_m"] < 1e-3
    assert not summary["wall_penetration"]


def _shared(tmp_path, station="", snake="", key="station"):
    base = f"""
{key}:
  directives:
  - add_model: {{name: snake_arm, file: package://drake_snake/snake_arm.sdf}}
  - add_weld: {{parent: world, child: snake_arm::base, X_PC: {{translation: [0, 0, 0.5]}}}}
  model_drivers:
    snake_arm: !JointStiffnessDriver {{}}
{station}
drake_snake:
  pipe: {{centerline: [[0.4, 0, 0.5], [2.5, 0, 0.5]], radius: 0.14}}
  targets: {{kind: centerline, s_start: 1.4, s_end: 1.5, count: 3}}
{snake}
"""
    path = tmp_path / "shared.yaml"
    path.write_text(base)
    return path


def test_a_minimal_shared_file_loads_in_both_worlds(tmp_path):
    from drake_snake.hardware_station import load_station_scenario
    from drake_snake.scenario import load_scenario

    path = _shared(tmp_path)
    snake = load_scenario(path)
    np.testing.assert_allclose(snake.make_arm().X_WB[:3, 3], [0.0, 0.0, 0.5])
    assert snake.name == "shared"
    hw = station_lib.LoadScenario(filename=str(path), scenario_name="station")
    assert [d.add_model.name for d in hw.directives if d.add_model] == ["snake_arm"]
    assert load_station_scenario(path).model_drivers["snake_arm"].gains


@pytest.mark.parametrize(
    "station, snake, key, match",
    [
        ("", "  arm: {X_WB: {translation: [0, 0, 0]}}", "station", "drake_snake.arm.X_WB"),
        ("  plant_config: {time_step: 0.002}", "  plant_config: {time_step: 0.001}",
         "station", "plant_config is given in 'station' and in 'drake_snake'"),
        ("", "  arm: {n_modules: 8}", "station", "differs from the station's model"),
        ("", "  bogus: 1", "station", "'drake_snake.bogus'"),
        ("  plant_config: {time_stepp: 0.002}", "", "station", "'station.plant_config.time_stepp'"),
    ],
)  # fmt: skip
def test_a_bad_shared_file_is_a_value_error_naming_the_key(tmp_path, station, snake, key, match):
    from drake_snake.scenario import load_scenario

    with pytest.raises(ValueError, match=re.escape(match)):
        load_scenario(_shared(tmp_path, station, snake, key))


def test_a_shared_file_needs_one_station_and_the_arms_weld(tmp_path):
    from drake_snake.scenario import load_scenario

    two = tmp_path / "two.yaml"
    two.write_text("a: {}\nb: {}\ndrake_snake: {}\n")
    with pytest.raises(ValueError, match=r"exactly one HardwareStation scenario.*\['a', 'b'\]"):
        load_scenario(two)
    unwelded = tmp_path / "unwelded.yaml"
    unwelded.write_text(
        "station:\n  directives:\n"
        "  - add_model: {name: snake_arm, file: package://drake_snake/snake_arm.sdf}\n"
        "drake_snake: {}\n"
    )
    with pytest.raises(ValueError, match=r"must weld snake_arm::base to the world once"):
        load_scenario(unwelded)
    no_arm = tmp_path / "no_arm.yaml"
    no_arm.write_text("station: {}\ndrake_snake: {}\n")
    with pytest.raises(ValueError, match=r"must add exactly one drake_snake arm"):
        load_scenario(no_arm)


def test_pipe_callback_takes_a_scenario():
    from drake_snake.hardware_station import PipeCallback

    with pytest.raises(ValueError, match="scenario must be a Scenario"):
        PipeCallback("curved_pipe")
