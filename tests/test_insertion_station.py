"""The arm on a base feed in Drake: the plant's feed joint read back by from_plant, the
InsertionController (the feed commanded with the joints, rate-limited, depths planned
by follow-the-leader), and the closed loop of the built-in ``insertion`` scenario."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_snake import Pipe, SnakeArm, insert
from drake_snake.controller import (
    ControllerParams,
    InsertionController,
    ScfabrikController,
)
from drake_snake.insertion import SweptPath
from drake_snake.model import add_arm, arm_differences
from drake_snake.scenario import load_scenario
from drake_snake.solvers import orientation_error

MARGIN = 0.005


def _plant_with(arm):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    instance = add_arm(plant, arm)
    plant.Finalize()
    return builder, plant, scene_graph, instance


def _tilted_base():
    return RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.3, -0.2, 0.5]).GetAsMatrix4()


def _pipe_ahead(mouth_x=2.1):
    """A two-bend pipe (left, then up) with its mouth on the base's x axis."""
    m = np.array([mouth_x, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([math.cos(math.radians(60)), math.sin(math.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * math.cos(math.radians(50)), math.sin(math.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.5)


# ---------------------------------------------------------------------- from_plant
def test_from_plant_reads_the_feed_range_and_the_rail_weld():
    arm = SnakeArm.paper(X_WB=_tilted_base(), feed_range=(-0.3, 1.2))
    _, plant, scene_graph, instance = _plant_with(arm)
    got = SnakeArm.from_plant(plant, instance, scene_graph=scene_graph)
    assert got.feed_range == (-0.3, 1.2)
    np.testing.assert_allclose(got.X_WB, arm.X_WB, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.link_lengths, arm.link_lengths, rtol=0, atol=1e-12)
    assert arm_differences(arm, got) == []
    # the plant's tool at a feed and q equals the arm read back, at that feed
    ctx = plant.CreateDefaultContext()
    q = np.linspace(-0.5, 0.5, arm.nq)
    plant.SetPositions(ctx, instance, np.r_[0.7, q])
    X = plant.CalcRelativeTransform(
        ctx, plant.world_frame(), plant.GetFrameByName("tool", instance)
    ).GetAsMatrix4()
    np.testing.assert_allclose(X, got.X_WB @ got.fk(q, feed=0.7), rtol=0, atol=1e-12)


def test_arm_differences_name_the_feed():
    plant_arm = SnakeArm.paper(feed_range=(0.0, 1.0))
    wider = SnakeArm.paper(feed_range=(-0.1, 1.0))
    (msg,) = arm_differences(wider, plant_arm)
    assert msg.startswith("feed_range") and "[-0.1, 1] m" in msg
    # a range within the plant's is fine; a fixed arm against a feed plant is not
    assert arm_differences(SnakeArm.paper(feed_range=(0.2, 0.9)), plant_arm) == []
    (msg,) = arm_differences(SnakeArm.paper(), plant_arm)
    assert msg.startswith("feed_range") and "has no base feed" in msg


def test_controllers_check_the_feed_against_the_plant():
    plant_arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    _, plant, _, instance = _plant_with(plant_arm)
    pipe = _pipe_ahead()
    wider = SnakeArm.paper(feed_range=(-0.5, 2.1))
    with pytest.raises(ValueError, match="feed_range"):
        InsertionController(wider, pipe, 0.01, plant=plant, model_instance=instance)
    ok = InsertionController(
        SnakeArm.paper(feed_range=(0.0, 2.1)), pipe, 0.01, plant=plant, model_instance=instance
    )
    assert ok.get_q_commanded_output_port().size() == plant_arm.nq + 1
    assert ok.get_desired_state_output_port().size() == 2 * (plant_arm.nq + 1)
    assert ok.get_state_input_port().size() == plant.num_multibody_states(instance)
    # SCFABRIK's pose controller keeps a fixed base; a feed arm is driven by depths
    with pytest.raises(ValueError, match="InsertionController"):
        ScfabrikController(plant_arm, 0.01)
    with pytest.raises(ValueError, match="base feed"):
        InsertionController(SnakeArm.paper(), pipe, 0.01)


# ---------------------------------------------------------------------- the controller
def _open_loop(depth_desired, duration, depth_initial=0.1, params=None, **kwargs):
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = _pipe_ahead()
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(
        InsertionController(arm, pipe, 0.01, params, depth_initial=depth_initial, **kwargs)
    )
    src = builder.AddSystem(ConstantVectorSource([depth_desired]))
    builder.Connect(src.get_output_port(), ctrl.get_depth_desired_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = ctrl.GetMyContextFromRoot(sim.get_context())
    sim.Initialize()
    log = []
    for k in range(int(round(duration / 0.01)) + 1):
        sim.AdvanceTo(k * 0.01 + 1e-6)  # just past the update at k * 0.01
        log.append((ctrl.GetDepth(ctx), ctrl.GetPositions(ctx)))
    return arm, pipe, ctrl, ctx, log


def test_each_update_is_the_insertion_plan_of_its_depth_within_the_rate_limits():
    params = ControllerParams(max_feed_speed=0.2, max_joint_speed=1.0, clearance_margin=MARGIN)
    # from the straight entry into the first bend (it starts at a depth of 0.31 m)
    arm, pipe, ctrl, ctx, log = _open_loop(1.0, 0.6, depth_initial=0.25, params=params)
    d = np.array([e[0] for e in log])
    X = np.array([e[1] for e in log])
    # the depth moves towards 1.0 m, at most at the feed's speed, on the straight at it
    step = np.diff(d)
    assert np.all(step > 0.0) and np.all(step <= 0.2 * 0.01 + 1e-12)
    np.testing.assert_allclose(step[:20], 0.2 * 0.01, rtol=0, atol=1e-12)
    assert d[-1] > 0.25 + 0.5 * 0.6 * 0.2
    assert np.max(np.abs(np.diff(X[:, 0]))) <= 0.2 * 0.01 + 1e-12
    assert np.max(np.abs(np.diff(X[:, 1:], axis=0))) <= 1.0 * 0.01 + 1e-12
    # every command is insert()'s plan of the depth it is planned for
    plan = insert(arm, pipe, d, clearance_margin=MARGIN)
    assert plan.success
    np.testing.assert_allclose(X[:, 0], plan.feed, rtol=0, atol=1e-12)
    np.testing.assert_allclose(X[:, 1:], plan.q, rtol=0, atol=1e-12)
    status = ctrl.GetStatus(ctx)
    assert status["motion"] == 1 and status["converged"] == 0  # still moving
    # its tool on the centerline at that depth
    tip = pipe.point_at(d[-1])[0]
    np.testing.assert_allclose(arm.fk(X[-1, 1:], X[-1, 0])[:3, 3], tip, rtol=0, atol=1e-9)


@pytest.mark.parametrize(("mode", "roll"), [("pointing", 0.0), ("pose", 0.0)])
def test_pointing_and_pose_commands_are_the_insertion_plans(mode, roll):
    margin = 0.002
    params = ControllerParams(max_feed_speed=0.2, max_joint_speed=1.0, clearance_margin=margin)
    arm, pipe, ctrl, ctx, log = _open_loop(
        0.45, 1.5, depth_initial=0.3, params=params, mode=mode, roll=roll
    )
    assert ctrl.mode == mode and ctrl.roll == roll
    d = np.array([e[0] for e in log])
    X = np.array([e[1] for e in log])
    assert d[-1] == 0.45
    assert np.max(np.abs(np.diff(X[:, 1:], axis=0))) <= 1.0 * 0.01 + 1e-12
    # every command is insert()'s plan of its depth in that mode
    for di, xi in zip(d[::15], X[::15], strict=True):
        plan = insert(arm, pipe, [di], mode=mode, roll=roll if mode == "pose" else None,
                      clearance_margin=margin)  # fmt: skip
        assert plan.success
        np.testing.assert_allclose(xi, np.r_[plan.feed[0], plan.q[0]], rtol=0, atol=1e-12)
    # on target: the tool along the tangent (and rolled) at the last depth
    status = ctrl.GetStatus(ctx)
    assert status["converged"] == 1 and status["motion"] == 0
    X_t = ctrl.target(0.45)
    X_BT = arm.fk(X[-1, 1:], X[-1, 0])
    np.testing.assert_allclose(X_BT[:3, 3], X_t[:3, 3], rtol=0, atol=1e-5)
    err = orientation_error(mode, X_BT[:3, :3], X_t[:3, :3])
    assert err <= math.radians(0.01)
    assert status["orientation_error"] == pytest.approx(err, abs=1e-12)
    if mode == "pose":
        # the roll is the reference's, transported along the centerline
        ref = SweptPath(pipe, 6.0).frame(0.45)
        y = X_BT[:3, 1]
        assert math.atan2(y @ ref[:3, 2], y @ ref[:3, 1]) == pytest.approx(0.0, abs=1e-3)
    with pytest.raises(ValueError, match="mode"):
        InsertionController(arm, pipe, 0.01, params, mode="twist")
    with pytest.raises(ValueError, match="roll"):
        InsertionController(arm, pipe, 0.01, params, mode="pointing", roll=0.2)
    with pytest.raises(ValueError, match="roll"):
        InsertionController(arm, pipe, 0.01, params, mode="pose", roll=float("nan"))


def test_the_command_settles_on_the_target_depth_and_holds_a_bad_one():
    fast = ControllerParams(max_feed_speed=0.4)
    arm, pipe, ctrl, ctx, log = _open_loop(0.3, 0.8, params=fast)
    assert log[-1][0] == 0.3
    status = ctrl.GetStatus(ctx)
    assert status["converged"] == 1 and status["motion"] == 0
    assert status["position_error"] < 1e-9
    _, _, ctrl, ctx, log = _open_loop(float("nan"), 0.05)
    assert all(e[0] == 0.1 for e in log)
    assert ctrl.GetStatus(ctx)["target_valid"] == 0
    _, _, ctrl, ctx, log = _open_loop(99.0, 0.05)  # deeper than the pipe: held
    assert all(e[0] == 0.1 for e in log)
    with pytest.raises(ValueError, match="depth_initial"):
        InsertionController(SnakeArm.paper(feed_range=(0.0, 2.1)), pipe, 0.01, depth_initial=-1)


# ---------------------------------------------------------------------- the scenario
def test_the_insertion_scenario_is_typed(tmp_path):
    s = load_scenario("insertion")
    arm = s.make_arm()
    assert arm.feed_range == (0.0, 2.1)
    mouth = np.asarray(s.pipe.centerline[0])
    # the mouth a little more than the arm's length ahead of the base, on the feed axis
    assert arm.length < mouth[0] <= arm.length + 0.2 and np.allclose(mouth[1:], 0.0)
    d = s.make_depths()
    k = int(np.argmax(d))
    assert np.all(np.diff(d[: k + 1]) > 0) and np.all(np.diff(d[k:]) < 0)
    # the two bends in different planes: the centerline's directions span 3-D
    D = np.diff(np.asarray(s.pipe.centerline), axis=0)
    assert abs(np.linalg.det(D[:3])) > 0.01
    text = (tmp_path / "bad.yaml").write_text("arm:\n  feed_rnge: [0, 1]\n")
    del text
    with pytest.raises(ValueError, match=r"'arm\.feed_rnge'"):
        load_scenario(tmp_path / "bad.yaml")
    body = (
        "pipe:\n  centerline: [[1, 0, 0], [2, 0, 0]]\n  radius: 0.1\n"
        "targets:\n  kind: insertion\n  depths: [0.1]\n"
    )
    (tmp_path / "nofeed.yaml").write_text(body)
    with pytest.raises(ValueError, match="feed_range"):
        load_scenario(tmp_path / "nofeed.yaml")
    (tmp_path / "deep.yaml").write_text(
        body.replace("[0.1]", "[0.1, 5.0]") + "arm:\n  feed_range: [0, 1]\n"
    )
    with pytest.raises(ValueError, match="targets.depths"):
        load_scenario(tmp_path / "deep.yaml")


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory):
    from drake_snake.demo import run_scenario

    scenario = load_scenario("insertion")
    html = tmp_path_factory.mktemp("insertion") / "insertion.html"
    summary = run_scenario(scenario, html_path=html, progress=False)
    return scenario, summary, html


def _oracle_tool_positions(arm, feeds, Q):
    """The tool positions of the plant (a fresh one, from the SDF) at [feed, q]."""
    _, plant, _, instance = _plant_with(arm)
    ctx = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool", instance)
    out = []
    for f, q in zip(feeds, Q, strict=True):
        plant.SetPositions(ctx, instance, np.r_[f, q])
        out.append(plant.CalcRelativeTransform(ctx, plant.world_frame(), tool).translation())
    return np.array(out)


def test_closed_loop_tool_reaches_every_depth_at_its_hold(closed_loop):
    scenario, summary, _ = closed_loop
    arm = scenario.make_arm()
    log = summary["_log"]
    t = log["t"]
    wp_t = scenario.waypoint_times()
    idx = [int(np.flatnonzero(np.isclose(t, ti, atol=1e-9))[0]) for ti in wp_t]
    P = _oracle_tool_positions(arm, log["feed"][idx], log["q"][idx])
    # the waypoint: the centerline point at the depth (the world pipe, not the plan)
    pipe_W = scenario.make_pipe_world()
    W = np.array([pipe_W.point_at(d)[0] for d in scenario.make_depths()])
    err = np.linalg.norm(P - W, axis=1)
    assert np.all(err <= 0.5e-3), err


def test_closed_loop_stays_clear_within_the_feed_and_the_rate_limits(closed_loop):
    scenario, summary, _ = closed_loop
    arm = scenario.make_arm()
    log = summary["_log"]
    # SceneGraph's distance (the query graph, posed from the plant) at every update
    wall = log["wall_clearance"]
    assert np.all(np.isfinite(wall)) and wall.min() >= MARGIN - 1e-3
    assert not summary["wall_penetration"]
    # independently: the analytic bore against the plant's joint points
    pipe = scenario.make_pipe()
    c = [
        pipe.clearance_of_points(arm.joint_points(q, f), arm.link_radii)[1]
        for f, q in zip(log["feed"], log["q"], strict=True)
    ]
    assert min(c) >= MARGIN - 1e-3
    lo, hi = arm.feed_range
    assert lo <= log["feed"].min() and log["feed"].max() <= hi
    assert lo <= log["feed_commanded"].min() and log["feed_commanded"].max() <= hi
    dt = scenario.controller_period
    p = scenario.controller
    assert np.max(np.abs(np.diff(log["feed_commanded"]))) <= p.max_feed_speed * dt + 1e-12
    assert np.max(np.abs(np.diff(log["q_commanded"], axis=0))) <= p.max_joint_speed * dt + 1e-12
    # the arm slides in (the base up to 5 cm short of the mouth) and back out
    mouth_x = scenario.pipe.centerline[0][0]
    assert log["feed"].max() > mouth_x - 0.1
    assert log["feed"][-1] < log["feed"].max() - 1.5


def test_the_pose_scenario_holds_the_rolled_tool_at_every_depth(tmp_path):
    from drake_snake.demo import run_scenario

    scenario = load_scenario("insertion_pose")
    assert scenario.insertion_mode() == ("pose", 0.0)
    summary = run_scenario(scenario, html_path=None, progress=False)
    arm = scenario.make_arm()
    log = summary["_log"]
    t = log["t"]
    idx = [int(np.flatnonzero(np.isclose(t, ti, atol=1e-9))[0]) for ti in scenario.waypoint_times()]
    targets = scenario.make_targets()  # the rolled tangent frames, world
    _, plant, _, instance = _plant_with(arm)
    ctx = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool", instance)
    for i, X_WT in zip(idx, targets, strict=True):
        plant.SetPositions(ctx, instance, np.r_[log["feed"][i], log["q"][i]])
        X = plant.CalcRelativeTransform(ctx, plant.world_frame(), tool).GetAsMatrix4()
        assert np.linalg.norm(X[:3, 3] - X_WT[:3, 3]) <= 0.5e-3
        assert orientation_error("pose", X[:3, :3], X_WT[:3, :3]) <= math.radians(0.5)
    pipe = scenario.make_pipe()
    c = [
        pipe.clearance_of_points(arm.joint_points(q, f), arm.link_radii)[1]
        for f, q in zip(log["feed"], log["q"], strict=True)
    ]
    assert min(c) >= scenario.controller.clearance_margin - 1e-3
    assert not summary["wall_penetration"]


def test_closed_loop_writes_the_replay(closed_loop):
    _, summary, html = closed_loop
    assert summary["files"]["html"] == str(html)
    text = html.read_text(encoding="utf-8")
    assert len(text) > 100_000 and "<html" in text.lower()


def test_the_feed_station_wires_the_plant_in_its_order():
    from drake_snake.station import MakeSnakeStation

    scenario = load_scenario("insertion")
    station = MakeSnakeStation(scenario, target_source=False)
    plant = station.plant()
    instance = station.scene.arm_instance
    nx = scenario.make_arm().nq + 1
    assert plant.num_positions(instance) == nx
    assert plant.GetJointByName("feed", instance).position_start() == 0
    assert plant.get_desired_state_input_port(instance).size() == 2 * nx
    assert station.GetInputPort("depth_desired").size() == 1
    assert station.GetOutputPort("q_commanded").size() == nx
    assert station.GetOutputPort("depth_commanded").size() == 1
    # the query plant mirrors the feed: its positions are the plant's
    query = station.query_plant()
    assert query.num_positions(station.scene.arm_instance) == nx
    # the plant starts at the plan of the first depth
    x0 = station.q_initial
    plan = insert(scenario.make_arm(), scenario.make_pipe(), scenario.make_depths()[:1],
                  clearance_margin=scenario.controller.clearance_margin)  # fmt: skip
    np.testing.assert_allclose(x0, np.r_[plan.feed[0], plan.q[0]], rtol=0, atol=1e-12)
    # the feed's stops sit outside its range, its PD gain is positive
    feed = plant.GetJointByName("feed", instance)
    lo, hi = scenario.make_arm().feed_range
    assert feed.position_lower_limits()[0] < lo and feed.position_upper_limits()[0] > hi
    gains = plant.GetJointActuatorByName("feed", instance).get_controller_gains()
    assert gains.p > 0.0 and gains.d > 0.0


def test_a_command_off_the_plan_returns_to_it_at_the_rate_limits():
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = _pipe_ahead()
    params = ControllerParams(max_feed_speed=0.1, max_joint_speed=1.0, clearance_margin=MARGIN)
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(InsertionController(arm, pipe, 0.01, params, depth_initial=0.1))
    x_off = ctrl.x_initial
    x_off[0] -= 0.02  # the feed 2 cm back, a joint 3 deg off
    x_off[6] += math.radians(3.0)
    measured = builder.AddSystem(ConstantVectorSource(np.r_[x_off, np.zeros(arm.nq + 1)]))
    builder.Connect(measured.get_output_port(), ctrl.get_state_input_port())
    depth = builder.AddSystem(ConstantVectorSource([0.2]))
    builder.Connect(depth.get_output_port(), ctrl.get_depth_desired_input_port())
    sim = Simulator(builder.Build())
    ctx = ctrl.GetMyContextFromRoot(sim.get_context())
    sim.Initialize()
    np.testing.assert_array_equal(ctrl.GetPositions(ctx), x_off)  # seeded from the state
    X, d = [x_off], []
    for k in range(40):
        sim.AdvanceTo(k * 0.01 + 1e-6)
        X.append(ctrl.GetPositions(ctx))
        d.append(ctrl.GetDepth(ctx))
    X = np.array(X)
    assert np.max(np.abs(np.diff(X[:, 0]))) <= 0.1 * 0.01 + 1e-12
    assert np.max(np.abs(np.diff(X[:, 1:], axis=0))) <= 1.0 * 0.01 + 1e-12
    # back on the plan of its depth, and on the way to the target depth
    plan = insert(arm, pipe, [d[-1]], clearance_margin=MARGIN)
    np.testing.assert_allclose(X[-1], np.r_[plan.feed[0], plan.q[0]], rtol=0, atol=1e-12)
    # first straight back (the depth held: 2 cm of feed at 1 mm per update), then on
    assert d[15] == 0.1 and 0.1 < d[-1] <= 0.2
