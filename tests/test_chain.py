"""Any snake robot: the serial chains of the model corpus read from a plant, their FK
against the plant's, SCFABRIK on them (checked by the plant's own FK), the refusals,
and the controller closed on such a plant."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint
from pydrake.systems.framework import DiagramBuilder

from drake_snake import Obstacles, SnakeArm, Solver
from drake_snake.chain import SerialChain
from drake_snake.model import chain_differences, chain_from_plant, read_arm
from drake_snake.resources import add_package
from drake_snake.solvers.types import DEFAULT_TOL_ORIENTATION as TOL_ORIENTATION
from drake_snake.solvers.types import DEFAULT_TOL_POSITION as TOL_POSITION

#: corpus file -> (feed joint name, default limits for joints the plant has none)
CORPUS = {
    "alternating_snake_16.urdf": ("feed", None),
    "welded_snake_16.urdf": ("feed", None),
    "paper_arm_universal.sdf": ("feed", (-np.pi / 4, np.pi / 4)),
    "cad_arm_7.sdf": ("feed", None),
    "pitch_first_arm.sdf": ("feed", None),
    "fed_alternating_snake.sdf": ("insert", None),
}
X_W_ROOT = RigidTransform(RotationMatrix.MakeZRotation(0.7), [0.4, -0.3, 0.2])
#: the DiagramBuilders that own the plants handed out below: a plant outlives its
#: builder only as a dangling pointer, so the builders stay alive with the module
_BUILDERS = []


def load(name, X_W_root=X_W_ROOT, time_step=0.0):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=time_step), builder)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=f"package://drake_snake/corpus/{name}")
    root = "rail" if plant.HasBodyNamed("rail", instance) else "base"
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(root, instance), X_W_root)
    plant.Finalize()
    _BUILDERS.append(builder)
    return builder, plant, scene_graph, instance


@pytest.fixture(scope="module", params=sorted(CORPUS))
def corpus(request):
    name = request.param
    feed, limits = CORPUS[name]
    _, plant, scene_graph, instance = load(name)
    arm = read_arm(plant, instance, scene_graph=scene_graph, feed_joint=feed,
                   default_limits=limits)  # fmt: skip
    return name, plant, instance, arm


def plant_tool_pose(plant, instance, arm, q, feed=0.0):
    """X_WT by the plant itself: the independent FK of these tests."""
    ctx = plant.CreateDefaultContext()
    x = np.concatenate([[feed], q]) if arm.has_feed else np.asarray(q)
    plant.SetPositions(ctx, instance, x)
    return plant.CalcRelativeTransform(
        ctx, plant.world_frame(), plant.GetFrameByName("tool", instance)
    ).GetAsMatrix4()


def test_every_corpus_model_is_a_serial_chain_with_the_plant_fk(corpus):
    name, plant, instance, arm = corpus
    assert isinstance(arm, SerialChain), name
    assert arm.nq == plant.num_positions(instance) - (1 if arm.has_feed else 0)
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = rng.uniform(arm.q_lower, arm.q_upper)
        f = float(rng.uniform(*arm.feed_range)) if arm.has_feed else 0.0
        X_plant = plant_tool_pose(plant, instance, arm, q, f)
        X_arm = arm.X_WB @ arm.fk(q, feed=f)
        assert np.max(np.abs(X_plant[:3, 3] - X_arm[:3, 3])) < 1e-12
        assert np.max(np.abs(X_plant[:3, :3] - X_arm[:3, :3])) < 1e-12


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_scfabrik_solves_fk_random_targets_on_every_corpus_model(corpus, mode):
    """>= 99 % (pose) / 99.5 % of FK-random targets within the limits, each success
    confirmed by the plant's own FK; never a false success."""
    name, plant, instance, arm = corpus
    solver = Solver(arm, mode=mode)
    rng = np.random.default_rng(11)
    n, ok = 200, 0
    X_BW = np.linalg.inv(arm.X_WB)
    u = arm.pointing_axis
    for _ in range(n):
        X_BT = arm.fk(rng.uniform(arm.q_lower, arm.q_upper))
        res = solver.solve(X_BT)
        assert arm.within_limits(res.q)
        X = X_BW @ plant_tool_pose(plant, instance, arm, res.q)
        e_p = np.linalg.norm(X[:3, 3] - X_BT[:3, 3])
        if mode == "pointing":
            c = np.clip((X[:3, :3] @ u) @ (X_BT[:3, :3] @ u), -1.0, 1.0)
            e_o = np.arccos(c)
        elif mode == "pose":
            e_o = RotationMatrix(X[:3, :3].T @ X_BT[:3, :3]).ToAngleAxis().angle()
        else:
            e_o = 0.0
        if res.status.name == "CONVERGED":
            assert e_p <= TOL_POSITION + 1e-12 and e_o <= TOL_ORIENTATION + 1e-9, name
            ok += 1
    assert ok >= (198 if mode == "pose" else 199), (name, mode, ok)


def test_the_universal_joint_arm_is_the_paper_arm():
    _, plant, sg, instance = load("paper_arm_universal.sdf", RigidTransform())
    chain = read_arm(plant, instance, scene_graph=sg, default_limits=(-np.pi / 4, np.pi / 4))
    paper = SnakeArm.paper()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(paper.q_lower, paper.q_upper)
        np.testing.assert_allclose(chain.fk(q), paper.fk(q), atol=1e-12)
    np.testing.assert_allclose(chain.link_radii, 0.0275)


def test_a_z_forward_tool_points_along_z():
    _, plant, sg, instance = load("cad_arm_7.sdf")
    arm = chain_from_plant(plant, instance, scene_graph=sg)
    np.testing.assert_array_equal(arm.pointing_axis, [0.0, 0.0, 1.0])
    # pointing targets align the tool's z: the last link direction at q = 0, up to the
    # file's 1.5708 for pi/2 (3.7e-6 rad), which the chain keeps as the plant has it
    P = arm.joint_points(np.zeros(arm.nq))
    d = P[-1] - P[-2]
    np.testing.assert_allclose(arm.fk(np.zeros(arm.nq))[:3, 2], d / np.linalg.norm(d), atol=1e-5)
    solver = Solver(arm, mode="pointing")
    X = arm.fk(np.random.default_rng(2).uniform(arm.q_lower, arm.q_upper))
    res = solver.solve(X)
    assert res.status.name == "CONVERGED"
    z_got = arm.fk(res.q)[:3, 2]
    assert np.arccos(np.clip(z_got @ X[:3, 2], -1, 1)) <= solver.tol_orientation + 1e-9


def test_the_paper_arm_still_reads_as_a_snake_arm():
    from drake_snake.model import add_arm

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(), builder)
    instance = add_arm(plant, SnakeArm.paper())
    plant.Finalize()
    assert type(read_arm(plant, instance, scene_graph=sg)) is SnakeArm


# ------------------------------------------------------------------------- refusals
def _fresh(name="alternating_snake_16.urdf"):
    builder = DiagramBuilder()
    _BUILDERS.append(builder)
    plant, sg = AddMultibodyPlant(MultibodyPlantConfig(), builder)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=f"package://drake_snake/corpus/{name}")
    return plant, sg, instance


def test_a_branching_tree_is_refused_naming_the_joint():
    plant, sg, instance = _fresh()
    body = plant.GetBodyByName("link_3", instance) if plant.HasBodyNamed("link_3", instance) \
        else plant.get_joint(plant.GetJointIndices(instance)[3]).child_body()  # fmt: skip
    from pydrake.multibody.tree import SpatialInertia, UnitInertia

    side = plant.AddRigidBody("side_arm", instance, SpatialInertia(0.1, np.zeros(3),
                              UnitInertia.SolidSphere(0.01)))  # fmt: skip
    plant.AddJoint(RevoluteJoint("side_joint", body.body_frame(), side.body_frame(),
                                 [0.0, 0.0, 1.0], -1.0, 1.0))  # fmt: skip
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    with pytest.raises(ValueError, match="'side_joint' is not on the path.*branching tree"):
        chain_from_plant(plant, instance, link_radius=0.02)


def test_a_prismatic_joint_at_the_base_needs_its_name():
    _, plant, sg, instance = load("fed_alternating_snake.sdf")
    with pytest.raises(ValueError, match="'insert' is a prismatic joint at the base.*feed_joint="):
        chain_from_plant(plant, instance, scene_graph=sg)
    arm = chain_from_plant(plant, instance, scene_graph=sg, feed_joint="insert")
    assert arm.feed_range == (0.0, 1.5)


def test_a_prismatic_joint_inside_the_chain_is_refused():
    plant, sg, instance = _fresh("cad_arm_7.sdf")
    # replace nothing: add a slide below the tip body, then a revolute joint below it
    from pydrake.multibody.tree import SpatialInertia, UnitInertia

    tip = plant.GetBodyByName("tool", instance)
    inertia = SpatialInertia(0.1, np.zeros(3), UnitInertia.SolidSphere(0.01))
    slider = plant.AddRigidBody("slider", instance, inertia)
    plant.AddJoint(PrismaticJoint("slide", tip.body_frame(), slider.body_frame(),
                                  [0.0, 0.0, 1.0], -0.1, 0.1))  # fmt: skip
    end = plant.AddRigidBody("end", instance, inertia)
    plant.AddJoint(RevoluteJoint("twist", slider.body_frame(), end.body_frame(),
                                 [0.0, 0.0, 1.0], -1.0, 1.0))  # fmt: skip
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    with pytest.raises(ValueError, match="'slide' is a prismatic joint inside the chain"):
        chain_from_plant(plant, instance, link_radius=0.03, tool_frame=None)


def test_a_joint_without_limits_is_refused_with_the_fix():
    _, plant, sg, instance = load("paper_arm_universal.sdf")
    with pytest.raises(ValueError, match="'hooke_0' has no finite position limits.*default_limits"):
        chain_from_plant(plant, instance, scene_graph=sg)


def test_a_constraint_that_may_close_a_loop_is_refused():
    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.001, discrete_contact_approximation="sap"), builder
    )
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url="package://drake_snake/corpus/alternating_snake_16.urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    tip = plant.GetBodyByName("link_15", instance)
    plant.AddBallConstraint(tip, np.zeros(3), plant.world_body(), [1.0, 0.0, 0.0])
    plant.Finalize()
    with pytest.raises(ValueError, match="closes a kinematic loop.*allow_constraints=True"):
        chain_from_plant(plant, instance, scene_graph=sg)
    assert chain_from_plant(plant, instance, scene_graph=sg, allow_constraints=True).nq == 16


def test_link_radii_need_a_source():
    _, plant, sg, instance = load("alternating_snake_16.urdf")
    with pytest.raises(ValueError, match="pass link_radius.*or scene_graph"):
        chain_from_plant(plant, instance)


def test_an_unknown_tool_frame_is_named():
    _, plant, sg, instance = load("alternating_snake_16.urdf")
    with pytest.raises(ValueError, match="no frame 'gripper'"):
        chain_from_plant(plant, instance, scene_graph=sg, tool_frame="gripper")


def test_chain_differences_names_limits_and_kinematics():
    _, plant, sg, instance = load("alternating_snake_16.urdf")
    arm = chain_from_plant(plant, instance, scene_graph=sg)
    assert chain_differences(arm, plant, instance) == []
    wide = SerialChain(arm.joint_poses, arm.axes, arm.tool_pose, arm.link_radii,
                       arm.q_lower * 1.5, arm.q_upper, X_WB=arm.X_WB)  # fmt: skip
    assert any("joint limits of q[0]" in d for d in chain_differences(wide, plant, instance))
    moved = SerialChain(arm.joint_poses, arm.axes, arm.tool_pose, arm.link_radii,
                        arm.q_lower, arm.q_upper)  # fmt: skip
    assert any("kinematics" in d for d in chain_differences(moved, plant, instance))


# ------------------------------------------------------------ obstacles, bad input
def test_a_chain_solve_with_an_obstacle_plane_stays_clear():
    _, plant, sg, instance = load("alternating_snake_16.urdf")
    arm = chain_from_plant(plant, instance, scene_graph=sg)
    rng = np.random.default_rng(5)
    solver = Solver(arm, mode="position", clearance_margin=0.005)
    checked = 0
    for _ in range(30):
        q = rng.uniform(arm.q_lower, arm.q_upper) * 0.6
        P = arm.joint_points(q)
        # a plane under the whole free answer, 3 cm below its lowest point
        z0 = float(P[:, 2].min() - arm.link_radii[0] - 0.03)
        obs = Obstacles([[0.0, 0.0, z0]], [[0.0, 0.0, 1.0]])
        res = solver.solve(arm.fk(q), obstacles=obs)
        Pr = arm.joint_points(res.q)
        clearance = float(np.min(Pr[:, 2] - z0) - arm.link_radii[0])
        if res.status.name == "CONVERGED":
            checked += 1
            assert clearance >= 0.005 - 1e-9
            assert res.position_error <= solver.tol_position
    assert checked >= 28


def test_bad_input_to_a_chain_is_a_value_error():
    _, plant, sg, instance = load("cad_arm_7.sdf")
    arm = chain_from_plant(plant, instance, scene_graph=sg)
    solver = Solver(arm, mode="pose")
    with pytest.raises(ValueError, match="NaN"):
        solver.solve(np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="q0 must have shape"):
        solver.solve(np.eye(4), q0=np.zeros(3))
    with pytest.raises(ValueError, match="serves SnakeArm's Hooke modules only"):
        Solver(arm, mode="pose", method="fabrik")
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)
    res = solver.solve(far)
    assert res.status.name == "UNREACHABLE" and np.all(np.isfinite(res.q))
    with pytest.raises(ValueError, match="axes\\[0\\] must be a unit vector"):
        SerialChain(arm.joint_poses, np.zeros((7, 3)), arm.tool_pose, 0.03, -1.0, 1.0)


# ------------------------------------------------------------------- closed loop
def test_the_controller_drives_a_corpus_snake_to_its_target():
    from pydrake.common.value import Value
    from pydrake.multibody.tree import PdControllerGains
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantValueSource

    from drake_snake import ScfabrikController
    from drake_snake.station import pd_gains

    builder = DiagramBuilder()
    plant, sg = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.002, discrete_contact_approximation="sap"), builder
    )
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url="package://drake_snake/corpus/alternating_snake_16.urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance), X_W_ROOT)
    plant.Finalize()
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance)
    for a, p, d in zip(plant.GetJointActuatorIndices(instance), kp, kd, strict=True):
        plant.get_joint_actuator(a).set_controller_gains(PdControllerGains(p=p, d=d))
    ctrl = builder.AddSystem(
        ScfabrikController(None, 0.01, plant=plant, model_instance=instance, scene_graph=sg)
    )
    arm = ctrl.arm
    assert isinstance(arm, SerialChain) and arm.nq == 16
    q_goal = np.random.default_rng(3).uniform(arm.q_lower, arm.q_upper) * 0.5
    X_WT = RigidTransform(arm.X_WB @ arm.fk(q_goal))
    src = builder.AddSystem(ConstantValueSource(Value(X_WT)))
    builder.Connect(src.get_output_port(), ctrl.GetInputPort("X_WT_desired"))
    builder.Connect(plant.get_state_output_port(instance), ctrl.GetInputPort("state"))
    builder.Connect(
        ctrl.GetOutputPort("desired_state"), plant.get_desired_state_input_port(instance)
    )
    builder.Connect(sg.get_query_output_port(), ctrl.GetInputPort("geometry_query"))
    diagram = builder.Build()
    sim = Simulator(diagram)
    # kept for the session: a diagram holding a Python system is not to be freed under
    # the systems that still refer to its plant (drake 1.51 never frees the system)
    _BUILDERS.append((diagram, sim, ctrl, plant, sg))
    sim.AdvanceTo(4.0)
    pc = plant.GetMyContextFromRoot(sim.get_context())
    X = plant.CalcRelativeTransform(pc, plant.world_frame(), plant.GetFrameByName("tool", instance))
    assert np.linalg.norm(X.translation() - X_WT.translation()) < 1e-4
    angle = RotationMatrix(X.rotation().matrix().T @ X_WT.rotation().matrix()).ToAngleAxis().angle()
    assert angle < 1e-3
