"""The scenario station on robots that are not the paper arm: ``arm.model`` names a
corpus model, the station welds it at ``arm.X_WB`` and drives it with the arm read from
its plant (a SerialChain); the plant's own tool reaches every waypoint to 0.1 mm."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RollPitchYaw

from drake_snake.chain import SerialChain
from drake_snake.scenario import Scenario, load_scenario

TRACKING_TOL = 1e-4  # 0.1 mm
#: the stations and simulators, kept for the session: a diagram holding a Python system
#: is not to be freed under the systems that still refer to its plant
_KEEP = []
ORIENTATION_TOL = np.radians(0.01)


def scenario_text(model, poses, period):
    lines = "".join(
        f"\n  - translation: {[float(v) for v in X[:3, 3]]}\n    rotation: !Rpy {{deg: "
        f"{[float(v) for v in np.degrees(RollPitchYaw(X[:3, :3]).vector())]}}}"
        for X in poses
    )
    return f"""
arm:
  model: package://drake_snake/corpus/{model}
  X_WB:
    translation: [0.3, -0.2, 0.4]
    rotation: !Rpy {{deg: [0.0, 10.0, 25.0]}}
targets:
  kind: poses
  poses:{lines or " []"}
segment_duration: {period}
settle_time: {period}
"""


@pytest.fixture(scope="module", params=["alternating_snake_16.urdf", "pitch_first_arm.sdf"])
def run(request, tmp_path_factory):
    from pydrake.systems.analysis import Simulator

    from drake_snake.station import MakeSnakeStation

    model = request.param
    probe = yaml_load_typed(schema=Scenario, data=scenario_text(model, [], 2.0),
                            defaults=Scenario())  # fmt: skip
    arm = probe.arm.make_arm()
    k = np.arange(arm.nq)
    poses = [arm.X_WB @ arm.fk(0.3 * np.sin(0.6 * k + phase)) for phase in (0.0, 0.5, 1.0)]
    path = tmp_path_factory.mktemp("chain_station") / "scenario.yaml"
    path.write_text(scenario_text(model, poses, 2.0))
    station = MakeSnakeStation(load_scenario(path))
    simulator = Simulator(station)
    _KEEP.append((station, simulator))
    source = station.target_source()
    measured = []
    for i in range(len(poses)):
        simulator.AdvanceTo(source.waypoint_time(i))
        measured.append(np.asarray(station.tool_pose(simulator.get_context())))
    return dict(model=model, arm=arm, station=station, poses=poses, measured=measured)


def test_the_station_arm_is_the_models_chain(run):
    arm = run["station"].arm
    assert isinstance(arm, SerialChain)
    assert arm == run["arm"]


def test_the_plants_tool_reaches_every_waypoint(run):
    for X, X_d in zip(run["measured"], run["poses"], strict=True):
        assert np.linalg.norm(X[:3, 3] - X_d[:3, 3]) < TRACKING_TOL, run["model"]
        c = 0.5 * (np.trace(X[:3, :3].T @ X_d[:3, :3]) - 1.0)
        assert np.arccos(np.clip(c, -1.0, 1.0)) < ORIENTATION_TOL, run["model"]


def test_a_model_that_is_not_there_is_named(tmp_path):
    text = scenario_text("no_such_robot.urdf", [np.eye(4)], 1.0)
    probe = yaml_load_typed(schema=Scenario, data=text, defaults=Scenario())
    with pytest.raises((ValueError, RuntimeError), match="no_such_robot"):
        probe.arm.make_arm()
