"""The station in closed loop: structure, tracking, SceneGraph clearance, Meshcat replay."""

import base64
import math
import re

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from drake_snake.controller import STATUS_SIZE
from drake_snake.demo import run_scenario
from drake_snake.scenario import load_scenario
from drake_snake.solvers import orientation_error
from drake_snake.station import MakeSnakeStation, TargetSource
from drake_snake.visualization import make_meshcat

#: short horizons: the settle hold and a few waypoints
N_WAYPOINTS = 4


def _horizon(scenario, n=N_WAYPOINTS):
    return scenario.settle_time + n * scenario.segment_duration


@pytest.fixture(scope="module")
def curved():
    scenario = load_scenario("curved_pipe")
    # built once per module: diagrams holding Python systems are never freed (drake 1.51)
    return scenario, MakeSnakeStation(scenario)


def test_exported_ports(curved):
    scenario, station = curved
    nq = station.arm.nq
    names = [station.get_output_port(i).get_name() for i in range(station.num_output_ports())]
    assert names == [
        "X_WT_target",
        "q_commanded",
        "desired_state",
        "controller_status",
        "arm_state",
        "query_object",
    ]
    assert station.num_input_ports() == 0
    assert station.GetOutputPort("q_commanded").size() == nq
    assert station.GetOutputPort("desired_state").size() == 2 * nq
    assert station.GetOutputPort("controller_status").size() == STATUS_SIZE
    assert station.GetOutputPort("arm_state").size() == 2 * nq


def test_parts_follow_the_scenario(curved):
    scenario, station = curved
    plant = station.plant()
    assert plant.time_step() == scenario.plant_time_step
    np.testing.assert_array_equal(plant.gravity_field().gravity_vector(), np.zeros(3))
    period = station.controller().GetUniquePeriodicDiscreteUpdateAttribute().period_sec()
    assert period == scenario.controller_period
    instance = station.scene.arm_instance
    for a in plant.GetJointActuatorIndices(instance):
        assert plant.get_joint_actuator(a).has_controller()
    assert len(station.scene.pipe_geometry_ids) > 0
    # the plant and the controller start on the IK of the first waypoint
    ctx = station.CreateDefaultContext()
    q0 = plant.GetPositions(plant.GetMyContextFromRoot(ctx), instance)
    np.testing.assert_array_equal(q0, station.q_initial)
    X0 = station.tool_pose(ctx)
    W0 = scenario.make_targets()[0]
    assert np.linalg.norm(X0[:3, 3] - W0[:3, 3]) < 1e-4


def test_target_source_plays_the_waypoints():
    W = np.tile(np.eye(4), (3, 1, 1))
    W[:, 0, 3] = [0.0, 1.0, 3.0]
    src = TargetSource(W, settle_time=0.5, segment_duration=0.2, dwell_fraction=0.5)
    x = [src.pose(t).translation()[0] for t in (0.0, 0.5, 0.55, 0.6, 0.7, 0.75, 0.8, 5.0)]
    np.testing.assert_allclose(x, [0.0, 0.0, 0.5, 1.0, 1.0, 2.0, 3.0, 3.0], atol=1e-12)
    assert src.waypoint_time(2) == pytest.approx(0.9)
    ctx = src.CreateDefaultContext()
    ctx.SetTime(0.55)
    assert src.get_output_port().Eval(ctx).translation()[0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="dwell_fraction"):
        TargetSource(W, 0.5, 0.2, dwell_fraction=1.0)
    with pytest.raises(ValueError, match="waypoints"):
        TargetSource(np.eye(4), 0.5, 0.2)


def test_target_source_holds_each_waypoint_exactly():
    rng = np.random.default_rng(3)
    W = np.array([RigidTransform(RollPitchYaw(rng.uniform(-1, 1, 3)), rng.uniform(-1, 1, 3))
                  .GetAsMatrix4() for _ in range(4)])  # fmt: skip
    src = TargetSource(W, settle_time=0.5, segment_duration=0.2, dwell_fraction=0.5)
    ctx = src.CreateDefaultContext()
    # the holds: the first waypoint until 0.5 s, waypoint i from 0.5 + 0.2 (i - 1) + 0.1 s
    # to 0.5 + 0.2 i s, the last one ever after; bit for bit the waypoint there
    for i, t in ((0, 0.0), (0, 0.5), (1, 0.6), (1, 0.65), (1, 0.7), (2, 0.8), (3, 1.0), (3, 9.0)):
        ctx.SetTime(t)
        np.testing.assert_array_equal(src.get_output_port().Eval(ctx).GetAsMatrix4(), W[i])
        np.testing.assert_array_equal(src.pose(t).GetAsMatrix4(), W[i])
    # in between, the trajectory: half way from waypoint 1 to 2 in position
    X = src.pose(0.75).GetAsMatrix4()
    np.testing.assert_allclose(X[:3, 3], 0.5 * (W[1, :3, 3] + W[2, :3, 3]), atol=1e-12)
    assert not np.allclose(X[:3, :3], W[1, :3, :3]) and not np.allclose(X[:3, :3], W[2, :3, :3])


def test_station_without_target_source_exports_the_target_input():
    scenario = load_scenario("curved_pipe")
    station = MakeSnakeStation(scenario, target_source=False)
    assert station.GetInputPort("X_WT_desired").get_index() == 0
    sim = Simulator(station)
    ctx = sim.get_mutable_context()
    W0 = scenario.make_targets()[0]
    station.GetInputPort("X_WT_desired").FixValue(ctx, RigidTransform(W0))
    sim.AdvanceTo(0.05)
    X = station.tool_pose(ctx)
    assert np.linalg.norm(X[:3, 3] - W0[:3, 3]) < 1e-3


def test_the_plant_station_exports_hardware_station_ports_and_takes_a_controller(curved):
    """MakeSnakePlantStation is a plain Diagram with HardwareStation's port names;
    AddSnakeController closes the loop on them, as MakeSnakeStation does; a parser
    callback's collision geometry is in both plants and an obstacle to the controller."""
    from pydrake.geometry import Sphere
    from pydrake.math import RigidTransform as X
    from pydrake.multibody.plant import CoulombFriction
    from pydrake.systems.framework import DiagramBuilder

    from drake_snake.station import AddSnakeController, MakeSnakePlantStation, station_scene

    scenario, closed = curved
    nq = closed.arm.nq

    def add_ball(parser):
        plant = parser.plant()
        plant.RegisterCollisionGeometry(
            plant.world_body(), X([0.0, 0.0, -2.0]), Sphere(0.05), "ball", CoulombFriction()
        )

    builder = DiagramBuilder()
    station = builder.AddSystem(
        MakeSnakePlantStation(scenario, parser_prefinalize_callback=add_ball)
    )
    assert station.GetInputPort("snake_arm.desired_state").size() == 2 * nq
    assert station.GetOutputPort("snake_arm.state_estimated").size() == 2 * nq
    plant = station.GetSubsystemByName("plant")
    for i in range(plant.num_output_ports()):
        name = plant.get_output_port(i).get_name()
        assert station.GetOutputPort(name).size() == plant.get_output_port(i).size()
    held = station_scene(station)
    np.testing.assert_array_equal(held.q_initial, closed.q_initial)
    assert len(held.scene.obstacle_geometry_ids) == len(closed.scene.obstacle_geometry_ids) + 1
    controller = AddSnakeController(builder, station)
    W0 = scenario.make_targets()[0]
    builder.ExportInput(controller.get_X_WT_desired_input_port(), "X_WT_desired")
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.GetInputPort("X_WT_desired").FixValue(ctx, RigidTransform(W0))
    sim.AdvanceTo(0.05)
    q = plant.GetPositions(plant.GetMyContextFromRoot(ctx))
    qc = controller.get_q_commanded_output_port().Eval(controller.GetMyContextFromRoot(ctx))
    assert np.max(np.abs(q - qc)) < 1e-3


@pytest.fixture(scope="module")
def curved_run():
    scenario = load_scenario("curved_pipe")
    return scenario, run_scenario(
        scenario, duration=_horizon(scenario), meshcat=False, progress=False
    )


def test_closed_loop_tracks_each_waypoint(curved_run):
    scenario, s = curved_run
    log = s["_log"]
    assert s["waypoints_measured"] == N_WAYPOINTS + 1
    # the plant's own tool pose, at the end of each waypoint's hold
    assert s["max_tool_position_error_m"] < 5e-4
    assert math.degrees(s["max_tool_orientation_error_rad"]) < 0.1
    np.testing.assert_array_equal(log["tracking"][:, 0], np.arange(N_WAYPOINTS + 1))


def test_closed_loop_never_touches_the_wall(curved_run):
    scenario, s = curved_run
    assert not s["wall_penetration"]
    assert np.all(s["_log"]["wall_clearance"] > 0.0)
    assert s["max_abs_q_rad"] <= s["joint_limit_rad"] + 1e-9


def test_the_demo_tracks_every_waypoint_and_rests_on_its_plant_step():
    # the whole demo scenario on its own plant step, then a second at rest (where stiff
    # joint PD would stall SAP): every waypoint within the figures of a 1 ms plant step
    # (46 um, 0.0034 deg measured), the SceneGraph wall clearance within 1 mm of the margin
    scenario = load_scenario("curved_pipe")
    assert scenario.plant_time_step > 0.001
    s = run_scenario(scenario, duration=scenario.duration() + 1.0, meshcat=False, progress=False)
    assert s["waypoints_measured"] == s["waypoints_total"] == len(scenario.make_targets())
    assert s["max_tool_position_error_m"] < 5e-5
    assert math.degrees(s["max_tool_orientation_error_rad"]) < 0.0034
    assert s["min_wall_clearance_m"] >= scenario.controller.clearance_margin - 1e-3
    assert not s["wall_penetration"]
    assert s["converged_fraction"] == 1.0


def test_tracking_is_measured_on_the_plant(curved_run):
    # recompute one entry of the tracking log from the logged plant q by FK
    scenario, s = curved_run
    arm = scenario.make_arm()
    log = s["_log"]
    W = scenario.make_targets()
    i = int(log["tracking"][-1, 0])
    t_i = scenario.settle_time + i * scenario.segment_duration
    k = int(np.argmin(np.abs(log["t"] - t_i)))
    X = arm.X_WB @ arm.fk(log["q"][k])
    assert log["tracking"][-1, 1] == pytest.approx(np.linalg.norm(X[:3, 3] - W[i][:3, 3]), abs=1e-9)
    ang = orientation_error("pose", X[:3, :3], W[i][:3, :3])
    assert log["tracking"][-1, 2] == pytest.approx(ang, abs=1e-9)


@pytest.fixture(scope="module")
def obstacle_runs():
    scenario = load_scenario("obstacle")
    runs = {}
    for connected in (True, False):
        runs[connected] = run_scenario(
            scenario,
            meshcat=False,
            progress=False,
            station_options={"connect_geometry_query": connected},
        )
    return scenario, runs


def test_blind_to_scenegraph_the_arm_cuts_the_obstacle(obstacle_runs):
    # without geometry_query the solver knows nothing of the bar: it commands the
    # targets exactly and the plant's links run into the bar (contact stops them)
    scenario, runs = obstacle_runs
    assert runs[False]["obstacle_penetration"]
    assert runs[False]["min_obstacle_clearance_m"] < -0.01
    assert runs[False]["max_solver_position_error_m"] < 1e-4


def test_with_scenegraph_distances_the_obstacle_stays_clear(obstacle_runs):
    # the same targets with geometry_query connected: SceneGraph's witness pairs become
    # half-spaces on the links near the bar, which bow under it; the clearance is
    # SceneGraph's (measured at every controller update)
    scenario, runs = obstacle_runs
    margin = scenario.controller.clearance_margin
    assert runs[True]["min_obstacle_clearance_m"] >= margin - 1e-4
    assert not runs[True]["obstacle_penetration"]
    # the plant follows the command's ramp (desired_state) one controller period behind
    assert runs[True]["max_tool_position_error_m"] < 2e-4


def _meshcat_paths(html):
    paths = set()
    for blob in re.findall(r"base64,([A-Za-z0-9+/=]+)", html):
        data = base64.b64decode(blob)
        paths.update(m.decode() for m in re.findall(rb"/drake[A-Za-z0-9_/.\-]*", data))
    return paths


def test_meshcat_recording_to_html(tmp_path):
    scenario = load_scenario("curved_pipe")
    html_path = tmp_path / "replay.html"
    meshcat = make_meshcat()
    s = run_scenario(
        scenario,
        duration=scenario.settle_time + scenario.segment_duration,
        html_path=html_path,
        meshcat=meshcat,
        progress=False,
    )
    assert s["files"]["html"] == str(html_path)
    html = html_path.read_text(encoding="utf-8")
    paths = _meshcat_paths(html)
    arm = scenario.make_arm()
    for k in range(arm.n_modules):
        assert f"/drake/illustration/snake_arm/link_{k}" in paths
    assert "/drake/illustration/pipe_illustration" in paths
    assert "/drake_snake/target_path" in paths
    assert "/drake_snake/target" in paths
    # the recording is an animation with the arm's transforms in it
    assert any(
        b"animation" in base64.b64decode(b) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", html)
    )


def test_contact_ring_in_the_plant_fine_wall_in_the_queried_scene(curved):
    scenario, station = curved
    ring = station.contact_scene.pipe_contact_geometry_ids
    fine = station.scene.pipe_geometry_ids
    assert ring and ring == station.contact_scene.pipe_geometry_ids
    assert station.scene.pipe_contact_geometry_ids == ()
    assert len(fine) > 3 * len(ring)
    contact_ids = set(station.scene_graph().model_inspector().GetAllGeometryIds(Role.kProximity))
    query_ids = set(
        station.query_scene_graph().model_inspector().GetAllGeometryIds(Role.kProximity)
    )
    assert set(ring) <= contact_ids and not set(fine) & contact_ids
    assert set(fine) <= query_ids and not set(ring) & query_ids


def test_the_queried_scene_follows_the_plant(curved):
    scenario, station = curved
    plant = station.plant()
    ctx = station.CreateDefaultContext()
    q = station.q_initial + 0.05
    plant.SetPositions(
        plant.GetMyMutableContextFromRoot(ctx), station.contact_scene.arm_instance, q
    )
    query = station.GetOutputPort("query_object").Eval(ctx)
    pctx = plant.GetMyContextFromRoot(ctx)
    for k, gid in enumerate(station.scene.arm_geometry_ids):
        body = plant.GetBodyByName(f"link_{k}", station.contact_scene.arm_instance)
        X_WL = plant.EvalBodyPoseInWorld(pctx, body).GetAsMatrix4()
        X_WG = query.GetPoseInWorld(gid).GetAsMatrix4()
        # the capsule's centre sits half a link along the link frame's x
        p = X_WL[:3, 3] + 0.5 * station.arm.link_lengths[k] * X_WL[:3, 0]
        np.testing.assert_allclose(X_WG[:3, 3], p, rtol=0, atol=1e-12)
