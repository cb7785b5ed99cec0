"""ScfabrikController under injected faults, in closed diagrams.

Each fault runs once (module-scoped fixtures) and is checked for the same things: no
exception escapes the simulator (real misuse is a clear error naming the port or
parameter), no NaN on any output, the commanded q within the joint limits, every
commanded step within ``max_joint_speed * time_step`` and the status saying what
happened. :func:`fault_table` prints the table of what each run saw.

The kinematic rig poses the arm's geometry in SceneGraph from the controller's own
command (``MultibodyPositionToGeometryPose``), so the geometry query sees the arm
where it is commanded; the dynamic rig is the station's plant with its joint PD.
"""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryInstance, ProximityProperties, SceneGraph, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_snake import SnakeArm
from drake_snake.controller import (
    MOTION_CODES,
    STATUS_CODES,
    STATUS_INDEX,
    ControllerParams,
    ScfabrikController,
)
from drake_snake.pipe import Pipe
from drake_snake.scenario import load_scenario
from drake_snake.solvers import Status
from drake_snake.station import MakeSnakeStation, add_kinematic_loop

DT = 0.01
PARAMS = ControllerParams()
MAX_STEP = PARAMS.max_joint_speed * DT
ON_TARGET, MOVING, HELD = (MOTION_CODES.index(m) for m in ("on_target", "moving", "held"))
CONVERGED = STATUS_CODES.index(Status.CONVERGED)


class ScriptedPose(LeafSystem):
    """Outputs the RigidTransform ``f(t)`` (the fault script of the target)."""

    def __init__(self, f):
        super().__init__()
        self._f = f
        self.DeclareAbstractOutputPort(
            "X_WT",
            lambda: AbstractValue.Make(RigidTransform()),
            lambda ctx, out: out.set_value(f(ctx.get_time())),
            prerequisites_of_calc={self.time_ticket()},
        )


class ScriptedVector(LeafSystem):
    """Outputs the vector ``f(t)``."""

    def __init__(self, size, f):
        super().__init__()
        self.DeclareVectorOutputPort(
            "y",
            BasicVector(size),
            lambda ctx, out: out.SetFromVector(f(ctx.get_time())),
            prerequisites_of_calc={self.time_ticket()},
        )


def _pose(X):
    return RigidTransform(np.asarray(X))


def _bad_pose(value):
    # a pose whose translation is not finite (RigidTransform holds it as given)
    return RigidTransform(RollPitchYaw(0.0, 0.0, 0.0), [value, 0.0, 1.0])


ARM = SnakeArm.paper()
PIPE = Pipe([[0.3, 0.0, 0.0], [2.6, 0.0, 0.0]], 0.14)


def _wave(axis, deg, first):
    """Alternating yaw (axis 0) or pitch (axis 1) of ``deg`` from module ``first`` on."""
    q = np.zeros(ARM.nq)
    for k in range(first, ARM.n_modules):
        q[2 * k + axis] = math.radians(deg) * (-1) ** k
    return q


Q_A = _wave(0, 3.0, 5)  # both well inside the bore (56-81 mm clear)
Q_B = _wave(1, -4.0, 3) + _wave(0, -1.0, 5)
X_A = ARM.fk(Q_A)
X_B = ARM.fk(Q_B)
X_FAR = np.eye(4)
X_FAR[:3, 3] = [2.6, 0.0, 0.0]  # 0.6 m beyond the arm's reach


def _kinematic_run(script, duration, params=PARAMS, state_script=None, events=()):
    """The controller closing a loop through SceneGraph on its own command; returns the
    logs (t, q_commanded, desired_state, status) and what the events left behind."""
    builder = DiagramBuilder()
    c, plant, scene_graph = add_kinematic_loop(builder, ARM, PIPE, DT, params, q_initial=Q_A)
    src = builder.AddSystem(ScriptedPose(script))
    builder.Connect(src.get_output_port(), c.get_X_WT_desired_input_port())
    if state_script is not None:
        state = builder.AddSystem(ScriptedVector(2 * ARM.nq, state_script))
        builder.Connect(state.get_output_port(), c.get_state_input_port())
    logs = [
        LogVectorOutput(port, builder, DT)
        for port in (
            c.get_q_commanded_output_port(),
            c.get_desired_state_output_port(),
            c.get_status_output_port(),
        )
    ]
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    extra = {}
    for t_event, event in sorted(events, key=lambda e: e[0]):
        sim.AdvanceTo(t_event)
        extra.update(event(scene_graph, scene_graph.GetMyMutableContextFromRoot(ctx), plant))
    sim.AdvanceTo(duration)
    data = [log.FindLog(ctx) for log in logs]
    return {
        "t": data[0].sample_times(),
        "q": data[0].data().T,
        "x": data[1].data().T,
        "status": data[2].data().T,
        "arm": ARM,
        "script": script,
        **extra,
    }


def _add_ball_on_link(link, radius):
    """An obstacle appearing mid-run: a ball on link ``link``'s axis (cutting it)."""

    def event(scene_graph, sg_context, plant):
        p = ARM.joint_points(Q_A)
        centre = 0.5 * (p[link] + p[link + 1])
        source = plant.get_source_id()
        world = scene_graph.model_inspector().world_frame_id()
        gid = scene_graph.RegisterGeometry(
            sg_context,
            source,
            world,
            GeometryInstance(RigidTransform(centre), Sphere(radius), "ball"),
        )
        scene_graph.AssignRole(sg_context, source, gid, ProximityProperties())
        return {"ball_time": float(sg_context.get_time())}

    return event


def _run_station(bandwidth):
    scenario = load_scenario("curved_pipe")
    # a 1 ms plant step: the lag then is the gains', not one plant step of the command
    scenario.plant_config.time_step = 0.001
    station = MakeSnakeStation(scenario, target_source=False, pd_bandwidth=bandwidth)
    W = scenario.make_targets()
    builder = DiagramBuilder()
    st = builder.AddSystem(station)

    def script(t):  # the first waypoint, then a teleport 20 waypoints (55 mm) on
        return _pose(W[0] if t < 0.1 else W[20])

    src = builder.AddSystem(ScriptedPose(script))
    builder.Connect(src.get_output_port(), st.GetInputPort("X_WT_desired"))
    logs = [
        LogVectorOutput(st.GetOutputPort(name), builder, DT)
        for name in ("q_commanded", "desired_state", "controller_status", "arm_state")
    ]
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    sim.AdvanceTo(0.6)
    data = [log.FindLog(ctx) for log in logs]
    return {
        "t": data[0].sample_times(),
        "q": data[0].data().T,
        "x": data[1].data().T,
        "status": data[2].data().T,
        "arm_state": data[3].data().T,
        "arm": station.arm,
        "script": lambda t: script(t).GetAsMatrix4(),
        "plant": station.plant(),
        "instance": station.contact_scene.arm_instance,
    }


def _script(f):
    return lambda t: _pose(f(t)) if isinstance(f(t), np.ndarray) else f(t)


FAULTS = {
    "nan_target": dict(
        script=lambda t: _bad_pose(np.nan) if 0.2 <= t < 0.4 else _pose(X_A), duration=0.6
    ),
    "inf_target": dict(
        script=lambda t: _bad_pose(np.inf) if 0.2 <= t < 0.4 else _pose(X_A), duration=0.6
    ),
    "teleport": dict(script=lambda t: _pose(X_A if t < 0.1 else X_B), duration=1.0),
    "beyond_reach_and_back": dict(
        script=lambda t: _pose(X_FAR if 0.2 <= t < 0.4 else X_A), duration=1.2
    ),
    "obstacle_appears_in_the_arm": dict(
        script=lambda t: _pose(X_A), duration=0.8, events=[(0.2, _add_ball_on_link(5, 0.03))]
    ),
    "nan_state": dict(
        script=lambda t: _pose(X_A if t < 0.1 else X_B),
        duration=0.6,
        params=ControllerParams(use_q_measured=True),
        state_script=lambda t: (
            np.full(2 * ARM.nq, np.nan) if 0.2 <= t < 0.4 else np.concatenate([Q_A, 0 * Q_A])
        ),
    ),
}


@pytest.fixture(scope="module")
def runs():
    out = {name: _kinematic_run(**spec) for name, spec in FAULTS.items()}
    out["soft_plant_gains"] = _run_station(5.0)
    out["stiff_plant_gains"] = _run_station(100.0)
    return out


@pytest.fixture(scope="module")
def bare():
    """Every optional port disconnected: only the target."""
    builder = DiagramBuilder()
    c = builder.AddSystem(ScfabrikController(ARM, DT, q_initial=Q_A))
    src = builder.AddSystem(ScriptedPose(lambda t: _pose(X_A if t < 0.1 else X_B)))
    builder.Connect(src.get_output_port(), c.get_X_WT_desired_input_port())
    log = LogVectorOutput(c.get_status_output_port(), builder, DT)
    qlog = LogVectorOutput(c.get_q_commanded_output_port(), builder, DT)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.Initialize()
    sim.AdvanceTo(0.6)
    ctx = sim.get_context()
    return {
        "t": log.FindLog(ctx).sample_times(),
        "status": log.FindLog(ctx).data().T,
        "q": qlog.FindLog(ctx).data().T,
        "x": np.zeros((1, 1)),
        "arm": ARM,
    }


# A log sample at t_k is published before the update at t_k: sample k + 1 holds what
# the update at t_k made of the target at t_k. The helpers below index by update.
def _col(run, name):
    return run["status"][1:, STATUS_INDEX[name]]


def _updates(run):
    """The update times t_k, aligned with :func:`_col` and ``run["q"][1:]``."""
    return run["t"][:-1]


def _window(run, t0, t1):
    u = _updates(run)
    return (u >= t0 - 1e-9) & (u < t1 - 1e-9)


ALL = [*FAULTS, "soft_plant_gains", "stiff_plant_gains"]


@pytest.mark.parametrize("name", ALL)
def test_no_nan_on_any_output(runs, name):
    run = runs[name]
    assert np.all(np.isfinite(run["q"]))
    assert np.all(np.isfinite(run["x"]))
    # the status holds +inf for "nothing that close"; never NaN
    assert not np.any(np.isnan(run["status"]))


@pytest.mark.parametrize("name", ALL)
def test_q_within_limits_and_every_step_within_the_rate_limit(runs, name):
    run = runs[name]
    arm = run["arm"]
    assert np.all(run["q"] >= arm.q_lower - 1e-12) and np.all(run["q"] <= arm.q_upper + 1e-12)
    steps = np.abs(np.diff(run["q"], axis=0))
    assert np.max(steps) <= MAX_STEP * (1 + 1e-9)
    v = run["x"][:, arm.nq :]
    assert np.max(np.abs(v)) <= PARAMS.max_joint_speed * (1 + 1e-9)
    assert np.all(_col(run, "max_joint_step") <= MAX_STEP * (1 + 1e-9))


@pytest.mark.parametrize("name", ALL)
def test_converged_means_the_plants_tool_is_on_the_target(runs, name):
    # the status says converged only when the commanded q puts the tool on the target;
    # checked by the plant's own kinematics where there is a plant
    run = runs[name]
    arm = run["arm"]
    conv = _col(run, "converged") == 1.0
    assert np.any(conv)
    plant = run.get("plant")
    ctx = None if plant is None else plant.CreateDefaultContext()
    for k in np.nonzero(conv)[0]:
        X_target = run["script"](_updates(run)[k])
        X_target = X_target.GetAsMatrix4() if hasattr(X_target, "GetAsMatrix4") else X_target
        q = run["q"][k + 1]
        if plant is None:
            X = arm.X_WB @ arm.fk(q)
        else:
            plant.SetPositions(ctx, run["instance"], q)
            X = plant.CalcRelativeTransform(
                ctx, plant.world_frame(), plant.GetFrameByName("tool", run["instance"])
            ).GetAsMatrix4()
        assert np.linalg.norm(X[:3, 3] - X_target[:3, 3]) <= PARAMS.tol_position * (1 + 1e-6)
        assert _col(run, "motion")[k] == ON_TARGET


@pytest.mark.parametrize("name", ["nan_target", "inf_target"])
def test_a_non_finite_target_holds_the_command_and_says_so(runs, name):
    run = runs[name]
    w = _window(run, 0.2, 0.4)
    assert np.all(_col(run, "target_valid")[w] == 0.0)
    assert np.all(_col(run, "converged")[w] == 0.0)
    assert np.all(_col(run, "motion")[w] == HELD)
    q_held = run["q"][1:][w]
    np.testing.assert_array_equal(q_held, np.broadcast_to(q_held[0], q_held.shape))
    np.testing.assert_array_equal(run["x"][1:][w][:, ARM.nq :], 0.0)
    assert _col(run, "converged")[-1] == 1.0 and _col(run, "target_valid")[-1] == 1.0


def test_a_teleport_is_crossed_at_the_speed_limit(runs):
    run = runs["teleport"]
    jump = np.linalg.norm(X_B[:3, 3] - X_A[:3, 3])
    assert jump > 0.05  # the target jumps by more than 50 mm in one update
    moving = _col(run, "motion") == MOVING
    # the command needs several updates to the new solution, each at the limit
    gap = np.max(np.abs(run["q"][-1] - Q_A))
    assert moving.sum() >= math.floor(gap / MAX_STEP) >= 2
    assert np.all(_col(run, "converged")[moving] == 0.0)
    assert np.all(_col(run, "max_joint_step")[moving] == pytest.approx(MAX_STEP, rel=1e-9))
    # the path stays clear of the wall and ends on the target
    for q in run["q"]:
        assert PIPE.clearance(ARM, q)[1] >= PARAMS.clearance_margin - 1e-9
    assert _col(run, "converged")[-1] == 1.0


def test_a_target_beyond_reach_is_reported_and_left_again(runs):
    run = runs["beyond_reach_and_back"]
    w = _window(run, 0.2, 0.4)
    assert np.all(_col(run, "converged")[w] == 0.0)
    assert np.all(_col(run, "status_code")[w] != CONVERGED)
    # the best the solver found is the reach's distance short of the target
    assert np.all(_col(run, "solution_position_error")[w] > 0.5)
    assert _col(run, "converged")[-1] == 1.0


def test_an_obstacle_appearing_inside_the_arm_is_measured_and_constrains(runs):
    run = runs["obstacle_appears_in_the_arm"]
    after = _updates(run) > run["ball_time"] - 1e-9
    first = np.nonzero(after)[0][0]
    assert _col(run, "min_obstacle_clearance")[first] < 0.0  # penetration, reported
    assert _col(run, "num_obstacle_constraints")[first] > 0
    assert np.all(np.isinf(_col(run, "min_obstacle_clearance")[~after]))
    # never converged while SceneGraph measures the command in the ball
    conv = _col(run, "converged") == 1.0
    assert np.all(_col(run, "min_obstacle_clearance")[conv] >= 0.0)


def test_a_non_finite_state_is_ignored_and_reported(runs):
    run = runs["nan_state"]
    w = _window(run, 0.2, 0.4)
    assert np.all(_col(run, "state_valid")[w] == 0.0)
    assert np.all(_col(run, "state_valid")[~w] == 1.0)


@pytest.mark.parametrize("name", ["soft_plant_gains", "stiff_plant_gains"])
def test_plant_gains_change_the_plant_not_the_command(runs, name):
    # the command is the same whatever the plant does with it (use_q_measured is off)
    a, b = runs["soft_plant_gains"], runs["stiff_plant_gains"]
    np.testing.assert_allclose(a["q"], b["q"], rtol=0, atol=1e-12)
    run = runs[name]
    assert _col(run, "converged")[-1] == 1.0
    # how far the plant lags behind the command differs with the gains
    lag = np.max(np.abs(run["arm_state"][:, : run["arm"].nq] - run["q"]), axis=1)
    assert np.all(np.isfinite(lag))


def test_soft_gains_lag_more_than_stiff_ones(runs):
    def lag(run):
        return np.max(np.abs(run["arm_state"][:, : run["arm"].nq] - run["q"]))

    assert lag(runs["soft_plant_gains"]) > 3 * lag(runs["stiff_plant_gains"])


def test_every_optional_port_disconnected(bare):
    assert not np.any(np.isnan(bare["status"]))
    assert np.max(np.abs(np.diff(bare["q"], axis=0))) <= MAX_STEP * (1 + 1e-9)
    assert np.all(np.isinf(bare["status"][:, STATUS_INDEX["min_clearance"]]))
    assert bare["status"][-1, STATUS_INDEX["converged"]] == 1.0


def test_misuse_is_a_clear_error():
    c = ScfabrikController(ARM, DT)
    sim = Simulator(c)
    with pytest.raises(RuntimeError, match="'X_WT_desired' is not connected"):
        sim.AdvanceTo(DT)
    builder = DiagramBuilder()
    scene_graph = builder.AddSystem(SceneGraph())
    c = builder.AddSystem(ScfabrikController(ARM, DT))
    builder.Connect(scene_graph.get_query_output_port(), c.get_geometry_query_input_port())
    builder.ExportInput(c.get_X_WT_desired_input_port(), "X")
    diagram = builder.Build()
    sim = Simulator(diagram)
    diagram.get_input_port(0).FixValue(sim.get_mutable_context(), _pose(X_A))
    with pytest.raises(ValueError, match="plant and model_instance"):
        sim.AdvanceTo(DT)


def fault_table(runs, bare=None):
    """One line per fault: what the run saw (for the report)."""
    rows = []
    items = list(runs.items()) + ([("all_optional_ports_disconnected", bare)] if bare else [])
    for name, run in items:
        motion = _col(run, "motion")
        nan = "yes" if np.any(np.isnan(run["status"])) else "no"
        step = math.degrees(np.max(np.abs(np.diff(run["q"], axis=0))))
        counts = "/".join(str(int((motion == m).sum())) for m in (ON_TARGET, MOVING, HELD))
        bad_target = int((_col(run, "target_valid") == 0).sum())
        bad_state = int((_col(run, "state_valid") == 0).sum())
        clear = np.min(_col(run, "min_obstacle_clearance")) * 1e3
        rows.append(
            f"{name:32s} NaN {nan:3s} max step {step:.3f} deg (limit "
            f"{math.degrees(MAX_STEP):.3f})  on/moving/held {counts}  "
            f"target_valid=0 {bad_target}  state_valid=0 {bad_state}  "
            f"min obstacle clearance {clear:.3g} mm  "
            f"final converged {int(_col(run, 'converged')[-1])}"
        )
    return "\n".join(rows)
