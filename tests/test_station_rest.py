"""The station holds any target indefinitely: a target fixed from t = 0 (a jump from the
first waypoint, as a teleoperation device or a planner gives it) at every fifth waypoint
of every shipped scenario, rested 10 s; and a target that jumps mid-run. Each run must
end without a simulator error, at rest, the command converged and the plant's tool on
target.

One station per scenario (module-scoped: diagrams holding Python systems are never
freed in drake 1.51), reused by resetting its context."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from drake_snake.controller import STATUS_INDEX
from drake_snake.scenario import builtin_scenario_names, load_scenario
from drake_snake.station import PD_PRELOAD_ULPS, MakeSnakeStation

REST = 10.0
EVERY = 5
#: the plant's tool against the target at rest: the solver's tolerances (1e-5 m,
#: 0.01 deg in pose mode) plus the PD's rest offset (below 1e-7 rad per joint)
POSITION_TOL = 2e-5
ORIENTATION_TOL = math.radians(0.02)

_stations = {}


def _station(name):
    if name not in _stations:
        scenario = load_scenario(name)
        station = MakeSnakeStation(scenario, target_source=False)
        _stations[name] = (scenario, station, Simulator(station))
    return _stations[name]


def _input(station):
    name = "depth_desired" if station.HasInputPort("depth_desired") else "X_WT_desired"
    return station.GetInputPort(name)


def _hold(station, simulator, value, until, then=None):
    """Reset, fix the target at ``value`` from t = 0, simulate to ``until``; with
    ``then = (t_jump, value2, until2)`` the target jumps to value2 at t_jump."""
    context = simulator.get_mutable_context()
    context.SetTime(0.0)
    station.SetDefaultContext(context)
    _input(station).FixValue(context, value)
    simulator.Initialize()
    if then is None:
        simulator.AdvanceTo(until)
        return context
    t_jump, value2, until2 = then
    simulator.AdvanceTo(t_jump)
    _input(station).FixValue(context, value2)
    simulator.AdvanceTo(until2)
    return context


def _value(scenario, i):
    if scenario.targets.kind == "insertion":
        return np.array([scenario.make_depths()[i]])
    return RigidTransform(scenario.make_targets()[i])


def _assert_on_target(scenario, station, context, i, what):
    X = station.tool_pose(context)
    Xd = scenario.make_targets()[i]
    status = station.GetOutputPort("controller_status").Eval(context)
    assert status[STATUS_INDEX["converged"]] == 1.0, what
    assert status[STATUS_INDEX["motion"]] == 0.0, what
    assert np.linalg.norm(X[:3, 3] - Xd[:3, 3]) < POSITION_TOL, what
    if scenario.targets.kind != "insertion" and scenario.controller.mode == "pose":
        c = 0.5 * (np.trace(Xd[:3, :3].T @ X[:3, :3]) - 1.0)
        assert math.acos(min(1.0, max(-1.0, c))) < ORIENTATION_TOL, what
    x = station.GetOutputPort("arm_state").Eval(context)
    assert np.max(np.abs(x[x.size // 2 :])) < 1e-6, what  # at rest


def _held_cases():
    cases = []
    for name in builtin_scenario_names():
        n = len(load_scenario(name).make_targets())
        cases += [(name, i) for i in sorted(set(range(0, n, EVERY)) | {n - 1})]
    return cases


HELD = _held_cases()
#: the held runs, each simulated once: (scenario, waypoint) -> (error, context)
_runs = {}


def _held_run(name, i):
    if (name, i) not in _runs:
        scenario, station, simulator = _station(name)
        try:
            context = _hold(station, simulator, _value(scenario, i), REST)
            _runs[name, i] = (None, context.get_time(), _measure(scenario, station, context, i))
        except RuntimeError as exc:
            _runs[name, i] = (str(exc), simulator.get_context().get_time(), None)
    return _runs[name, i]


def _measure(scenario, station, context, i):
    X = station.tool_pose(context)
    Xd = scenario.make_targets()[i]
    status = station.GetOutputPort("controller_status").Eval(context)
    c = 0.5 * (np.trace(Xd[:3, :3].T @ X[:3, :3]) - 1.0)
    x = station.GetOutputPort("arm_state").Eval(context)
    return {
        "converged": status[STATUS_INDEX["converged"]],
        "motion": status[STATUS_INDEX["motion"]],
        "position": np.linalg.norm(X[:3, 3] - Xd[:3, 3]),
        "rotation": math.acos(min(1.0, max(-1.0, c))),
        "speed": np.max(np.abs(x[x.size // 2 :])),
    }


@pytest.mark.parametrize("name, i", HELD)
def test_a_target_held_from_the_start_simulates_10_s_to_rest(name, i):
    error, t, m = _held_run(name, i)
    assert error is None, f"{name} waypoint {i}: {error} (t = {t:.3f} s)"
    assert t == pytest.approx(REST)
    assert m["speed"] < 1e-6  # at rest


@pytest.mark.parametrize("name, i", HELD)
def test_a_target_held_from_the_start_is_reached(name, i):
    scenario = _station(name)[0]
    error, _, m = _held_run(name, i)
    assert error is None
    assert m["converged"] == 1.0 and m["motion"] == 0.0
    assert m["position"] < POSITION_TOL
    if scenario.targets.kind != "insertion" and scenario.controller.mode == "pose":
        assert m["rotation"] < ORIENTATION_TOL


def test_a_target_that_jumps_mid_run_is_reached_and_held():
    scenario, station, simulator = _station("curved_pipe")
    n = len(scenario.make_targets())
    # settled at the last waypoint, then a jump across the whole path, and back
    for a, b in ((n - 1, 0), (0, n - 1), (n // 2, 0)):
        what = f"curved_pipe {a} -> {b}"
        context = _hold(
            station,
            simulator,
            _value(scenario, a),
            2.0,
            then=(2.0, _value(scenario, b), 2.0 + REST),
        )
        _assert_on_target(scenario, station, context, b, what)


def test_the_preload_gives_the_plant_step_a_scale_and_keeps_the_rest_on_the_command():
    """The preload is an external force on exactly the arm's joints, held by the PD on a
    set point moved by preload / kp (the rest then is the command, not 1e8 ulps off)."""
    scenario, station, simulator = _station("curved_pipe")
    context = _hold(station, simulator, _value(scenario, 40), 3.0)
    plant = station.plant()
    preload = station.station().GetSubsystemByName("pd_preload")
    tau = preload.get_output_port().Eval(preload.GetMyContextFromRoot(context))
    assert tau.shape == (plant.num_velocities(),)
    assert np.all(tau > 0.0)
    q = plant.GetPositions(plant.GetMyContextFromRoot(context))
    qc = station.GetOutputPort("q_commanded").Eval(context)
    # the set point is 1e8 ulps (about 2e-8 rad) off; the rest is far nearer
    assert np.max(np.abs(q - qc)) < 0.5 * PD_PRELOAD_ULPS * np.spacing(1.0)
