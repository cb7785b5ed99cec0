"""The generated SDF and add_arm: actuators, collision filtering, package URLs."""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder

from drake_snake import SnakeArm
from drake_snake.model import (
    PAPER_SDF_URL,
    add_arm,
    arm_sdf,
    joint_names,
    link_names,
    paper_sdf_path,
    write_paper_sdf,
)
from drake_snake.resources import add_package, diagrams_dir, models_dir


def test_committed_paper_sdf_equals_generator_output():
    committed = paper_sdf_path().read_text(encoding="utf-8")
    assert committed == arm_sdf(SnakeArm.paper())


def test_write_paper_sdf_writes_the_generator_output(tmp_path):
    path = write_paper_sdf(tmp_path / "arm.sdf")
    assert path.read_text(encoding="utf-8") == arm_sdf(SnakeArm.paper())


def test_generated_sdf_parses_strictly(sample_arms):
    # strict parsing turns every parser warning (unknown element, bad inertia) into an error
    for arm in sample_arms.values():
        plant = MultibodyPlant(0.0)
        parser = Parser(plant)
        parser.SetStrictParsing()
        parser.AddModelsFromString(arm_sdf(arm), "sdf")
        plant.Finalize()
        assert plant.num_positions() == arm.nq + 7  # not welded: the base floats


def test_package_url_resolves_to_committed_file():
    package_map = add_package(PackageMap.MakeEmpty())
    assert package_map.GetPath("drake_snake") == str(models_dir())
    assert package_map.ResolveUrl(PAPER_SDF_URL) == str(paper_sdf_path())
    add_package(package_map)  # idempotent
    assert package_map.size() == 1


def test_add_package_rejects_non_package_map():
    with pytest.raises(ValueError, match="package_map"):
        add_package(None)


def test_data_dirs_exist():
    assert (models_dir() / "package.xml").is_file()
    assert diagrams_dir().is_dir()


def test_paper_arm_loads_from_url():
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    add_package(parser.package_map())
    (instance,) = parser.AddModels(url=PAPER_SDF_URL)
    plant.Finalize()
    assert plant.GetModelInstanceName(instance) == "snake_arm"
    assert plant.num_positions() == 20 + 7


def test_actuators_follow_joint_order(arm_plant):
    ap = arm_plant
    plant = ap.plant
    assert plant.num_actuators() == ap.arm.nq
    names = joint_names(ap.arm)
    for i, index in enumerate(plant.GetJointActuatorIndices(ap.instance)):
        actuator = plant.get_joint_actuator(index)
        assert actuator.input_start() == i
        assert actuator.joint().name() == names[i]
        assert actuator.joint().position_start() == i
        assert actuator.effort_limit() == np.inf
    assert plant.get_actuation_input_port(ap.instance).size() == ap.arm.nq


def test_bodies_and_tool_frame(arm_plant):
    ap = arm_plant
    plant = ap.plant
    for name in ["base", *link_names(ap.arm)]:
        assert plant.HasBodyNamed(name, ap.instance)
    assert ap.tool.body().name() == f"link_{ap.arm.n_modules - 1}"
    # the SDF pose graph is resolved through the model frame: round-off only
    np.testing.assert_allclose(
        ap.tool.GetFixedPoseInBodyFrame().GetAsMatrix4()[:3],
        np.eye(4)[:3] + [[0, 0, 0, ap.arm.link_lengths[-1]], [0] * 4, [0] * 4],
        rtol=0,
        atol=1e-14,
    )
    # every link body carries the mass of a solid cylinder of its radius and length
    for k, name in enumerate(link_names(ap.arm)):
        mass = plant.GetBodyByName(name, ap.instance).default_mass()
        r, L = ap.arm.link_radii[k], ap.arm.link_lengths[k]
        assert mass == pytest.approx(1000.0 * np.pi * r**2 * L, rel=1e-12)


def test_pd_gains_can_be_set(arm_plant):
    # a fresh discrete plant: PD gains are set before Finalize. Note that in drake
    # 1.51 GetJointActuatorIndices(instance) is empty until Finalize; the overload
    # without an instance is not.
    plant = MultibodyPlant(0.001)
    instance = add_arm(plant, arm_plant.arm)
    assert len(plant.GetJointActuatorIndices()) == arm_plant.arm.nq
    for index in plant.GetJointActuatorIndices():
        plant.get_mutable_joint_actuator(index).set_controller_gains(
            PdControllerGains(p=100.0, d=10.0)
        )
    plant.Finalize()
    assert all(
        plant.get_joint_actuator(i).has_controller()
        for i in plant.GetJointActuatorIndices(instance)
    )
    assert plant.get_desired_state_input_port(instance).size() == 2 * arm_plant.arm.nq


def _scene(sdf, arm, q):
    """A plant + SceneGraph holding one arm parsed from ``sdf``, posed at q."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    (instance,) = Parser(plant).AddModelsFromString(sdf, "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    return query


def _folded(arm):
    # every pitch at its upper limit: the paper arm curls 450 deg in one plane,
    # so links 8 and 9 lie on top of links 0 and 1, and neighbours meet at each joint
    q = np.zeros(arm.nq)
    q[1::2] = arm.q_upper[1::2]
    return q


def test_self_collisions_are_filtered():
    arm = SnakeArm.paper()
    sdf = arm_sdf(arm)
    query = _scene(sdf, arm, _folded(arm))
    inspector = query.inspector()
    assert inspector.num_geometries() >= arm.n_modules
    assert len(inspector.GetCollisionCandidates()) == 0
    assert query.ComputePointPairPenetration() == []


def test_same_fold_collides_without_the_filter():
    # the control for the test above: the folded pose does penetrate
    arm = SnakeArm.paper()
    sdf = re.sub(
        r"<drake:collision_filter_group.*?</drake:collision_filter_group>",
        "",
        arm_sdf(arm),
        flags=re.DOTALL,
    )
    assert "collision_filter_group" not in sdf
    query = _scene(sdf, arm, _folded(arm))
    pairs = query.ComputePointPairPenetration()
    inspector = query.inspector()
    bodies = {
        tuple(
            sorted(
                inspector.GetName(inspector.GetFrameId(g)).split("::")[-1] for g in (p.id_A, p.id_B)
            )
        )
        for p in pairs
    }
    assert ("link_0", "link_1") in bodies  # neighbours overlap at the joint
    assert ("link_0", "link_8") in bodies  # the coil comes round onto itself


def test_generated_arm_loads_from_string():
    arm = SnakeArm(3, [0.3, 0.15, 0.25], 0.03, -0.6, 0.6)
    plant = MultibodyPlant(0.0)
    instance = add_arm(plant, arm)
    plant.Finalize()
    assert plant.num_positions() == 6 and plant.num_actuators() == 6
    context = plant.CreateDefaultContext()
    q = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    plant.SetPositions(context, q)
    X_WT = plant.CalcRelativeTransform(
        context, plant.world_frame(), plant.GetFrameByName("tool", instance)
    )
    np.testing.assert_allclose(X_WT.GetAsMatrix4(), arm.fk(q), rtol=0, atol=1e-12)


def test_two_arms_in_one_plant_with_their_own_names():
    plant = MultibodyPlant(0.0)
    X_WB = RigidTransform(RollPitchYaw(0.0, 0.0, np.pi / 2), [1.0, 0.0, 0.0])
    left = add_arm(plant)
    right = add_arm(plant, SnakeArm.paper(X_WB=X_WB), model_name="right_arm")
    plant.Finalize()
    assert plant.GetModelInstanceName(left) == "snake_arm"
    assert plant.GetModelInstanceName(right) == "right_arm"
    assert plant.num_positions() == 40 and plant.num_actuators() == 40
    context = plant.CreateDefaultContext()
    X = plant.CalcRelativeTransform(
        context, plant.world_frame(), plant.GetFrameByName("tool", right)
    )
    np.testing.assert_allclose(X.translation(), [1.0, 2.0, 0.0], rtol=0, atol=1e-12)


def test_unwelded_base_floats():
    plant = MultibodyPlant(0.0)
    add_arm(plant, weld=False)
    plant.Finalize()
    assert plant.num_positions() == 20 + 7


def test_bad_arguments():
    with pytest.raises(ValueError, match="arm"):
        arm_sdf("paper")
    with pytest.raises(ValueError, match="arm"):
        add_arm(MultibodyPlant(0.0), arm=3)
    with pytest.raises(ValueError, match="name"):
        arm_sdf(SnakeArm.paper(), name="<bad>")
    with pytest.raises(ValueError, match="name"):
        arm_sdf(SnakeArm.paper(), name="")


def test_feed_joint_fk_equals_contract(sample_arms, rng):
    # the plant's positions are [feed, q]; its tool and every link frame equal
    # X_WB @ Translation([feed, 0, 0]) @ (the fixed arm's frames), for random q and feed
    for fixed in sample_arms.values():
        arm = fixed.with_feed_range((-0.4, 0.7))
        plant = MultibodyPlant(0.0)
        instance = add_arm(plant, arm)
        plant.Finalize()
        assert plant.num_positions() == arm.nq + 1
        assert plant.num_actuators() == arm.nq + 1
        feed_joint = plant.GetJointByName("feed", instance)
        assert feed_joint.position_start() == 0
        assert feed_joint.position_lower_limits()[0] == -0.4
        assert feed_joint.position_upper_limits()[0] == 0.7
        assert plant.GetJointActuatorByName("feed", instance).input_start() == 0
        names = joint_names(arm)
        for i, name in enumerate(names):
            assert plant.GetJointByName(name, instance).position_start() == i + 1
        context = plant.CreateDefaultContext()
        for _ in range(5):
            q = rng.uniform(arm.q_lower, arm.q_upper)
            f = rng.uniform(-0.4, 0.7)
            plant.SetPositions(context, np.r_[f, q])
            X_WT = plant.CalcRelativeTransform(
                context, plant.world_frame(), plant.GetFrameByName("tool", instance)
            ).GetAsMatrix4()
            np.testing.assert_allclose(X_WT, arm.X_WB @ arm.fk(q, feed=f), rtol=0, atol=1e-12)
            X_base = plant.CalcRelativeTransform(
                context, plant.world_frame(), plant.GetFrameByName("base", instance)
            ).GetAsMatrix4()
            T = np.eye(4)
            T[0, 3] = f
            np.testing.assert_allclose(X_base, arm.X_WB @ T, rtol=0, atol=1e-12)
            frames = arm.link_frames(q, feed=f)
            for k, link in enumerate(link_names(arm)):
                X_WL = plant.CalcRelativeTransform(
                    context, plant.world_frame(), plant.GetFrameByName(link, instance)
                ).GetAsMatrix4()
                # the link body's frame is at its joint; the contract's frame at its tip
                tip = np.eye(4)
                tip[0, 3] = arm.link_lengths[k]
                np.testing.assert_allclose(X_WL @ tip, arm.X_WB @ frames[k], atol=1e-12)


def test_feed_arm_sdf_parses_strictly():
    arm = SnakeArm.paper(feed_range=(0.0, 1.2))
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.SetStrictParsing()
    parser.AddModelsFromString(arm_sdf(arm), "sdf")
    plant.Finalize()
    # unwelded: the rail floats (7) and carries the feed (1) and the joints (20)
    assert plant.num_positions() == 7 + 1 + 20
    # a fixed-base arm's SDF has neither the rail nor the feed joint
    assert "prismatic" not in arm_sdf(SnakeArm.paper())
    assert 'name="rail"' not in arm_sdf(SnakeArm.paper())
