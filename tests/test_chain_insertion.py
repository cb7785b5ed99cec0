"""Follow-the-leader insertion of a SerialChain on a base feed (the corpus's fed
alternating snake: single-axis joints 0.06 m apart, each frame rolled 90 deg from the
last) along a curved pipe, in every mode, checked by the chain's own FK and the
independent sampled clearance; the reach map and the InsertionController on it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from drake_snake import Pipe, SerialChain, insert
from drake_snake.gauntlet import dense_clearance
from drake_snake.insertion import DepthPlanner
from drake_snake.model import read_arm
from drake_snake.reachability import reach_map
from drake_snake.resources import add_package

MOUTH_X = 0.8
MARGIN = 0.002
#: the chain's natural roll about the tangent: its tool at q = 0 is turned -90 deg
#: about x from the base (11 quarter rolls)
NATURAL_ROLL = -math.pi / 2
#: the builders that own the plants below (a plant outlives its builder only as a
#: dangling pointer)
_BUILDERS = []


def load_fed_snake():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url="package://drake_snake/corpus/fed_alternating_snake.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("rail", instance))
    plant.Finalize()
    _BUILDERS.append(builder)
    return builder, plant, scene_graph, instance


@pytest.fixture(scope="module")
def fed():
    _, plant, scene_graph, instance = load_fed_snake()
    return plant, scene_graph, instance


@pytest.fixture(scope="module")
def chain(fed):
    plant, scene_graph, instance = fed
    arm = read_arm(plant, instance, scene_graph=scene_graph, feed_joint="insert")
    assert isinstance(arm, SerialChain) and arm.has_feed
    return arm


def bent_pipe(radius=0.05):
    """Mouth 0.8 m ahead of the base on its x axis, 0.3 m straight, a 45 deg bend in
    the x-y plane (0.5 m corner radius), then a 40 deg climb out of that plane."""
    m = np.array([MOUTH_X, 0.0, 0.0])
    c1 = m + [0.3, 0.0, 0.0]
    d1 = np.array([math.cos(math.radians(45)), math.sin(math.radians(45)), 0.0])
    c2 = c1 + 0.45 * d1
    d2 = np.r_[d1[:2] * math.cos(math.radians(40)), math.sin(math.radians(40))]
    return Pipe([m, c1, c2, c2 + 0.3 * d2], radius, blend_radius=0.5)


@pytest.fixture(scope="module")
def pipe():
    return bent_pipe()


def shifted(pipe, feed):
    X = np.eye(4)
    X[0, 3] = -feed
    return pipe.transformed(X)


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_the_chain_is_inserted_along_the_bent_pipe(chain, pipe, mode):
    depths = np.arange(0.0, 0.70, 0.005)
    roll = NATURAL_ROLL if mode == "pose" else None
    res = insert(chain, pipe, depths, mode=mode, roll=roll, clearance_margin=MARGIN)
    assert res.success, [s.name for s in res.status]
    assert res.q.shape == (depths.size, chain.nq)
    # the feed within the range and never through the mouth, advancing with the depth
    assert np.all(res.feed >= 0.0) and np.all(res.feed <= MOUTH_X)
    assert np.all(np.diff(res.feed) > 0.0)
    # joint steps bounded at 5 mm of depth (a bent body moves by a link every 6 cm)
    assert res.max_joint_step <= math.radians(3.0)
    for d, q, f in zip(depths, res.q, res.feed, strict=True):
        assert chain.within_limits(q)
        # independent: the chain's own FK against the swept path's tool target
        X = chain.fk(q, f)
        tip, tangent = pipe.point_at(d)
        assert np.linalg.norm(X[:3, 3] - tip) <= 1e-5
        if mode != "position":
            pointing = X[:3, :3] @ chain.pointing_axis
            assert math.acos(min(1.0, float(pointing @ tangent))) <= math.radians(0.011)
        # independent: the sampled clearance of the links past the mouth
        assert dense_clearance(chain, shifted(pipe, f), q) >= MARGIN - 1e-6
    if mode == "pose":
        # the roll held: the tool's y axis at the roll from the transported reference
        planner = DepthPlanner(chain, pipe, mode, MARGIN)
        for d, q, f in zip(depths[::20], res.q[::20], res.feed[::20], strict=True):
            X = chain.fk(q, f)
            X_t = planner.path.frame(d, NATURAL_ROLL)
            cos = (np.trace(X_t[:3, :3].T @ X[:3, :3]) - 1.0) / 2.0
            assert math.acos(min(1.0, cos)) <= math.radians(0.011)


def test_a_straight_chain_on_the_straight_part_is_the_exact_shape(chain, pipe):
    res = insert(chain, pipe, [0.0, 0.02], mode="position", clearance_margin=MARGIN)
    assert res.on_path.all() and res.max_deviation <= 1e-6
    np.testing.assert_allclose(res.q, 0.0, atol=1e-6)
    # the tool at the mouth: the chain's 0.78 m ahead of the base
    assert res.feed[0] == pytest.approx(MOUTH_X - 0.78, abs=1e-6)


def test_a_chain_inserted_deeper_bends_off_the_path_by_little(chain, pipe):
    res = insert(chain, pipe, np.linspace(0.0, 0.69, 24), clearance_margin=MARGIN)
    assert res.success
    # single-axis joints with links between them cannot keep every point on the bend:
    # the body leaves the path by millimetres, inside the bore
    assert 1e-4 < res.max_deviation < 0.01
    assert res.min_clearance > 0.02


def test_inspection_on_a_chain_is_refused_by_name(chain, pipe):
    with pytest.raises(ValueError, match="SerialChain"):
        insert(chain, pipe, [0.1], inspection=np.eye(4))


def test_the_reach_map_takes_a_chain(chain, pipe):
    m = reach_map(chain, pipe, depths=np.array([0.1, 0.4]), rolls=4, clearance_margin=MARGIN,
                  workers=1, progress=False)  # fmt: skip
    # fixed at zero feed the 0.78 m chain ends 2 cm short of the mouth
    assert not m.fixed.any()
    assert m.fed.any()
    assert np.all(np.isfinite(m.feed))


def test_the_insertion_controller_drives_the_fed_chain_checked_against_its_plant(fed, chain, pipe):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_snake import ControllerParams, InsertionController

    plant, scene_graph, instance = fed
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(
        InsertionController(
            chain,
            pipe,
            0.01,
            ControllerParams(max_feed_speed=0.4, clearance_margin=MARGIN),
            plant=plant,
            model_instance=instance,
            scene_graph=scene_graph,
            mode="pointing",
            depth_initial=0.05,
        )  # fmt: skip
    )
    src = builder.AddSystem(ConstantVectorSource([0.3]))
    builder.Connect(src.get_output_port(), ctrl.get_depth_desired_input_port())
    diagram = builder.Build()
    _BUILDERS.append(diagram)
    sim = Simulator(diagram)
    ctx = ctrl.GetMyContextFromRoot(sim.get_context())
    sim.Initialize()
    arm = ctrl._arm
    assert isinstance(arm, SerialChain)
    x_prev = None
    for k in range(101):
        sim.AdvanceTo(k * 0.01 + 1e-6)
        x = np.asarray(ctrl.get_q_commanded_output_port().Eval(ctx))
        if x_prev is not None:
            step = ControllerParams().max_joint_speed * 0.01
            assert np.max(np.abs(x[1:] - x_prev[1:])) <= step + 1e-9
            assert dense_clearance(arm, shifted(pipe, x[0]), x[1:]) >= MARGIN - 1e-6
        x_prev = x
    assert ctrl.GetDepth(ctx) == pytest.approx(0.3, abs=1e-12)
    status = ctrl.GetStatus(ctx)
    assert status["converged"] == 1 and status["position_error"] <= 1e-5
    X = arm.fk(x_prev[1:], x_prev[0])
    tip, tangent = pipe.point_at(0.3)
    assert np.linalg.norm(X[:3, 3] - tip) <= 1e-5
    assert float((X[:3, :3] @ arm.pointing_axis) @ tangent) >= math.cos(math.radians(0.011))
