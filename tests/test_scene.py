"""The scene: pipe wall pieces outside the bore, the contact ring, obstacles, and
SceneGraph clearance (the pair-by-pair query against SceneGraph's all-pairs one)."""

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from drake_snake import SnakeArm
from drake_snake.environment import EnvironmentQuery, clearance_from_query, environment_pairs
from drake_snake.pipe import Pipe
from drake_snake.scene import (
    CONTACT_CHORD,
    CONTACT_PIECES,
    WALL_PIECES,
    add_scene,
    pipe_wall_boxes,
    tube_mesh,
    wall_excess,
    wall_polyline,
)

CENTERLINE = [[0.3, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 0.6, 0.2], [2.2, 0.6, 0.6]]


def _box_points(X, size, n=5):
    g = np.linspace(-0.5, 0.5, n)
    local = np.array(list(itertools.product(g, g, g))) * size
    return local @ X[:3, :3].T + X[:3, 3]


@pytest.mark.parametrize("blend", [0.0, 0.4])
def test_wall_pieces_lie_outside_the_bore(blend):
    pipe = Pipe(CENTERLINE, 0.14, blend)
    V, r = wall_polyline(pipe)
    boxes = pipe_wall_boxes(V, r)
    assert len(boxes) > WALL_PIECES * (len(V) - 1) // 2
    for X, size in boxes:
        np.testing.assert_allclose(X[:3, :3].T @ X[:3, :3], np.eye(3), atol=1e-12)
        assert np.linalg.det(X[:3, :3]) == pytest.approx(1.0)
        P = _box_points(X, size)
        P = P[pipe.entry_distance(P) >= 0.0]
        if P.size:
            assert pipe.distance(P).min() >= pipe.radius - 1e-9


def test_wall_pieces_close_the_bore_around_a_straight_pipe():
    # every point just beyond the polygon's corners (and within the wall's thickness)
    # is inside some box: the ring has no gap to leak through
    pipe = Pipe([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 0.1)
    V, r = wall_polyline(pipe)
    boxes = pipe_wall_boxes(V, r)
    rho = r + wall_excess(r) + 1e-3
    phi = np.linspace(0.0, 2.0 * math.pi, 360, endpoint=False)
    P = np.column_stack([np.full_like(phi, 0.5), rho * np.cos(phi), rho * np.sin(phi)])
    covered = np.zeros(len(P), dtype=bool)
    for X, size in boxes:
        local = (P - X[:3, 3]) @ X[:3, :3]
        covered |= np.all(np.abs(local) <= 0.5 * size + 1e-12, axis=1)
    assert covered.all()


def test_wall_excess_is_the_polygon_circumradius_gap():
    assert wall_excess(0.14, 16) == pytest.approx(0.14 / math.cos(math.pi / 16) - 0.14)
    assert wall_excess(0.14, 16) < 0.003


def test_tube_mesh_rings_sit_on_the_bore():
    pipe = Pipe(CENTERLINE, 0.14)
    points, faces = tube_mesh(pipe.vertices, pipe.radius, sides=24)
    assert points.shape == (24 * len(pipe.vertices), 3)
    assert faces.shape == (2 * 24 * (len(pipe.vertices) - 1), 3)
    assert faces.min() == 0 and faces.max() == len(points) - 1
    # mitered rings: each ring lies on its segment's cylinder and outside the bore
    V = pipe.vertices
    for j in range(len(V)):
        i = min(j, len(V) - 2)
        t = (V[i + 1] - V[i]) / np.linalg.norm(V[i + 1] - V[i])
        w = points[24 * j : 24 * (j + 1)] - V[i]
        radial = w - np.outer(w @ t, t)
        np.testing.assert_allclose(np.linalg.norm(radial, axis=1), pipe.radius, atol=1e-9)
    assert pipe.distance(points).min() >= pipe.radius - 1e-9


def test_bad_wall_arguments():
    with pytest.raises(ValueError, match="pieces"):
        pipe_wall_boxes(np.array(CENTERLINE), 0.1, pieces=2)
    with pytest.raises(ValueError, match="thickness"):
        pipe_wall_boxes(np.array(CENTERLINE), 0.1, thickness=0.0)
    with pytest.raises(ValueError, match="radius"):
        pipe_wall_boxes(np.array(CENTERLINE), -0.1)


def _obstacle(**kw):
    base = {"name": "thing", "shape": "box", "size": [0.1, 0.1, 0.1], "xyz": [1, 1, 1]}
    base.update(kw)
    base.setdefault("rpy", [0.0, 0.0, 0.0])
    return SimpleNamespace(**base)


@pytest.fixture(scope="module")
def scene():
    arm = SnakeArm.paper()
    pipe = Pipe([[0.3, 0.0, 0.0], [2.6, 0.0, 0.0]], 0.1)
    obstacles = [
        _obstacle(name="box", xyz=[-0.5, 0.0, 0.0]),
        _obstacle(name="ball", shape="sphere", size=[0.05], xyz=[0.1, 0.0, 0.3]),
        _obstacle(name="post", shape="cylinder", size=[0.03, 0.4], xyz=[0.1, 0.4, 0.0]),
    ]
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    record = add_scene(plant, arm, pipe, obstacles)
    plant.Finalize()
    diagram = builder.Build()
    return arm, pipe, record, diagram, plant, scene_graph


def test_scene_record(scene):
    arm, _, record, _, plant, _ = scene
    assert len(record.arm_geometry_ids) == arm.n_modules  # one capsule per link
    assert len(record.obstacle_geometry_ids) == 3
    assert record.obstacle_names == ("box", "ball", "post")
    assert len(record.pipe_geometry_ids) == WALL_PIECES + 1  # one ring and the end cap
    assert plant.num_positions(record.arm_instance) == arm.nq
    inspector_names = set(record.environment_geometry_ids)
    assert inspector_names.isdisjoint(record.arm_geometry_ids)


def test_scenegraph_clearance_matches_the_analytic_pipe(scene):
    arm, pipe, record, diagram, plant, scene_graph = scene
    ctx = diagram.CreateDefaultContext()
    q = np.zeros(arm.nq)
    q[0], q[3] = 0.01, -0.01  # leaning toward +y and +z, well inside the bore
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))
    analytic = pipe.clearance(arm, q)[1]
    assert 0.0 < analytic < 0.1 - 0.0275 - 0.01
    measured = clearance_from_query(query, record.arm_geometry_ids, record.pipe_geometry_ids)
    # never pessimistic; optimistic by at most the polygon's corner gap
    assert analytic - 1e-9 <= measured <= analytic + wall_excess(pipe.radius) + 1e-9
    # obstacles: the ball is 0.3 - 0.05 - 0.0275 above link 0's axis
    d_ball = clearance_from_query(
        query, record.arm_geometry_ids, [record.obstacle_geometry_ids[1]], max_distance=1.0
    )
    assert d_ball == pytest.approx(0.3 - 0.05 - 0.0275, abs=1e-3)


def test_arm_self_pairs_are_filtered(scene):
    arm, _, record, diagram, plant, scene_graph = scene
    ctx = diagram.CreateDefaultContext()
    q = np.zeros(arm.nq)
    q[1::2] = arm.q_upper[1::2]  # curled: links lie on each other
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))
    arm_ids = set(record.arm_geometry_ids)
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.5):
        assert not (pair.id_A in arm_ids and pair.id_B in arm_ids)
    assert all(e.other_id not in arm_ids for e in environment_pairs(query, arm_ids, 0.5))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"shape": "cone"}, "shape"),
        ({"shape": "sphere", "size": [0.1, 0.2]}, "sphere"),
        ({"shape": "cylinder", "size": [0.1]}, "cylinder"),
        ({"size": [0.1, -0.1, 0.1]}, "positive"),
        ({"xyz": [0.0, np.nan, 0.0]}, "xyz"),
    ],
)
def test_bad_obstacles(kw, match):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    with pytest.raises(ValueError, match=match):
        add_scene(plant, SnakeArm.paper(), obstacles=[_obstacle(**kw)])


def test_duplicate_obstacle_names():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    with pytest.raises(ValueError, match="unique"):
        add_scene(plant, SnakeArm.paper(), obstacles=[_obstacle(), _obstacle()])


def _query_at(scene, q):
    arm, pipe, record, diagram, plant, scene_graph = scene
    ctx = diagram.CreateDefaultContext()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(ctx), q)
    return scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("max_distance", [0.0, 0.02, 0.3])
def test_environment_query_equals_scenegraphs_full_query(scene, seed, max_distance):
    # the pair-by-pair query with its pre-test against SceneGraph's own all-pairs query
    arm, _, record, *_ = scene
    q = np.random.default_rng(seed).uniform(-0.08, 0.08, arm.nq)
    query = _query_at(scene, q)
    arm_ids = frozenset(record.arm_geometry_ids)
    want = {}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=max_distance):
        if (pair.id_A in arm_ids) != (pair.id_B in arm_ids):
            a, o = (pair.id_A, pair.id_B) if pair.id_A in arm_ids else (pair.id_B, pair.id_A)
            want[(a, o)] = pair.distance
    query_object = EnvironmentQuery(arm_ids)
    got = {(e.arm_id, e.other_id): e for e in query_object.pairs(query, max_distance)}
    assert set(got) == set(want)
    for key, d in want.items():
        assert got[key].distance == pytest.approx(d, abs=1e-12)
        assert np.isclose(np.linalg.norm(got[key].nhat_W), 1.0)
    # a second call reuses the geometry index and answers the same
    again = {(e.arm_id, e.other_id) for e in query_object.pairs(query, max_distance)}
    assert again == set(want)
    # asking only for the nearest wall pieces: the same minimum, every other pair
    wall = frozenset(record.pipe_geometry_ids)
    near = query_object.pairs(query, max_distance, distance_only=wall, nearest_only=True)
    want_wall = [d for (a, o), d in want.items() if o in wall]
    got_wall = [e.distance for e in near if e.other_id in wall]
    assert min(got_wall, default=math.inf) == pytest.approx(min(want_wall, default=math.inf))
    assert len(got_wall) <= len(want_wall)
    assert {(e.arm_id, e.other_id) for e in near if e.other_id not in wall} == {
        k for k in want if k[1] not in wall
    }


@pytest.mark.parametrize("seed", range(4))
def test_candidate_bounds_lie_below_scenegraphs_distances(scene, seed):
    # the pre-test's bound (what the nearest-only query stops on) never exceeds
    # SceneGraph's distance of that pair, and no pair within reach is left out
    arm, _, record, *_ = scene
    q = np.random.default_rng(10 + seed).uniform(-0.3, 0.3, arm.nq)
    query = _query_at(scene, q)
    arm_ids = frozenset(record.arm_geometry_ids)
    max_distance = 0.05
    bounds = {(a, o): b for a, o, b in EnvironmentQuery(arm_ids).candidates(query, max_distance)}
    assert bounds
    for (a, o), b in bounds.items():
        assert b <= query.ComputeSignedDistancePairClosestPoints(a, o).distance
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=max_distance):
        if (pair.id_A in arm_ids) != (pair.id_B in arm_ids):
            a, o = (pair.id_A, pair.id_B) if pair.id_A in arm_ids else (pair.id_B, pair.id_A)
            assert (a, o) in bounds


def test_environment_query_skips_filtered_pairs_unless_query_only():
    arm = SnakeArm.paper()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    ball = _obstacle(name="ball", shape="sphere", size=[0.05], xyz=[1.0, 0.0, 0.1])
    record = add_scene(plant, arm, obstacles=[ball])
    plant.Finalize()
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(
            GeometrySet(list(record.arm_geometry_ids)),
            GeometrySet(list(record.obstacle_geometry_ids)),
        )
    )
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(ctx))
    assert not query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.2)
    assert not environment_pairs(query, record.arm_geometry_ids, 0.2)
    pairs = environment_pairs(
        query, record.arm_geometry_ids, 0.2, query_only=record.obstacle_geometry_ids
    )
    assert pairs and min(e.distance for e in pairs) == pytest.approx(0.1 - 0.05 - 0.0275)


def test_contact_ring_lies_outside_the_bore_within_the_arms_reach():
    arm = SnakeArm.paper()
    # a pipe running on well past the arm's reach (2 m + link radius)
    pipe = Pipe([[0.3, 0.0, 0.0], [1.5, 0.0, 0.0], [1.5, 3.0, 0.0]], 0.14, 0.6)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    record = add_scene(plant, arm, pipe, pipe_wall="contact")
    plant.Finalize()
    assert record.pipe_contact_geometry_ids == record.pipe_geometry_ids
    reach = arm.length + arm.link_radii.max()
    inspector = scene_graph.model_inspector()
    kept = 0
    for gid in record.pipe_geometry_ids:
        X = inspector.GetPoseInFrame(gid).GetAsMatrix4()
        shape = inspector.GetShape(gid)
        size = np.array([shape.width(), shape.depth(), shape.height()])
        P = _box_points(X, size)
        # the nearest corner sample within reach, every point outside the bore
        assert np.min(np.linalg.norm(P, axis=1)) <= reach + 1e-9
        P = P[pipe.entry_distance(P) >= 0.0]
        if P.size:
            assert pipe.distance(P).min() >= pipe.radius - 1e-9
        kept += 1
    V, r = wall_polyline(pipe, CONTACT_CHORD)
    every = pipe_wall_boxes(V, r, CONTACT_PIECES)
    assert 0 < kept < len(every)
    with pytest.raises(ValueError, match="pipe_wall"):
        add_scene(plant, arm, pipe, pipe_wall="thin")


def _fed_arm_and_pipe():
    """The insertion scenario's arm (feed 0-2.1 m) and pipe (mouth 2.1 m ahead)."""
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    m = np.array([2.1, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    return arm, Pipe([m, c1, c2, c2 + 1.2 * d2], 0.07, blend_radius=0.5)


def test_contact_ring_covers_the_whole_feed_stroke():
    arm, pipe = _fed_arm_and_pipe()
    reach = arm.length + arm.link_radii.max()
    V, r = wall_polyline(pipe, CONTACT_CHORD)
    every = pipe_wall_boxes(V, r, CONTACT_PIECES)
    # the independent count: a box is kept when its center is within reach plus half
    # its diagonal of some base position of the stroke (sampled every 1 mm)
    bases = np.linspace(0.0, 2.1, 2101)[:, None] * np.array([1.0, 0.0, 0.0])
    expected = sum(
        np.min(np.linalg.norm(X[:3, 3] - bases, axis=1)) - 0.5 * np.linalg.norm(size)
        <= reach + 1e-3
        for X, size in every
    )
    for feed_range, want in ((None, 0), (arm.feed_range, expected)):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
        a = arm if feed_range is not None else arm.with_feed_range(None)
        record = add_scene(plant, a, pipe, pipe_wall="contact")
        # the fixed base 2.1 m short of the mouth reaches none of the wall; the fed
        # base reaches all of this pipe's 2.4 m
        assert len(record.pipe_contact_geometry_ids) == want
    assert expected == len(every) > 0
    # a base feed placed elsewhere in the world carries its ring with it
    X_WB = np.eye(4)
    X_WB[:3, 3] = [0.5, -1.0, 0.3]
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    moved = SnakeArm.paper(X_WB=X_WB, feed_range=(0.0, 2.1))
    assert len(add_scene(plant, moved, pipe, pipe_wall="contact").pipe_contact_geometry_ids) == (
        len(every)
    )


def _pushed(arm, pipe, f, q_from, q_push, wall):
    """The arm's configuration (feed, q) after 1 s of the plant's joint PD pushing it
    from (f, q_from) towards (f, q_push); ``wall``: the contact ring in the plant (else
    no wall). Returns (x, the ring's GeometryIds, the penetration pairs)."""
    from pydrake.multibody.tree import PdControllerGains
    from pydrake.systems.analysis import Simulator

    from drake_snake.station import pd_gains

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    record = add_scene(plant, arm, pipe if wall else None, pipe_wall="contact")
    plant.Finalize()
    instance = record.arm_instance
    plant.SetDefaultPositions(instance, np.concatenate([[f], q_from]))
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance)
    for a, p_, d_ in zip(plant.GetJointActuatorIndices(instance), kp, kd, strict=True):
        plant.get_joint_actuator(a).set_controller_gains(PdControllerGains(p=p_, d=d_))
    diagram = builder.Build()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    plant_ctx = plant.GetMyMutableContextFromRoot(root)
    x_push = np.concatenate([[f], q_push])
    plant.get_desired_state_input_port(instance).FixValue(
        plant_ctx, np.concatenate([x_push, np.zeros_like(x_push)])
    )
    plant.get_actuation_input_port(instance).FixValue(plant_ctx, np.zeros(arm.nq + 1))
    sim.AdvanceTo(1.0)
    x = plant.GetPositions(plant_ctx, instance)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(root))
    return x, set(record.pipe_contact_geometry_ids), query.ComputePointPairPenetration()


def test_the_arm_pushed_into_the_wall_is_held_by_the_contact_ring():
    from drake_snake.insertion import insert

    arm, pipe = _fed_arm_and_pipe()
    plan = insert(arm, pipe, [1.2], clearance_margin=0.005)
    f, q = float(plan.feed[0]), plan.q[0].copy()
    # the last pitch bent to its limit: the last link goes through the wall
    k = arm.nq - 1
    q_push = q.copy()
    q_push[k] = arm.q_upper[k] if arm.q_upper[k] - q[k] > q[k] - arm.q_lower[k] else arm.q_lower[k]

    def clearance(x):
        return pipe.clearance_of_points(arm.joint_points(x[1:], x[0]), arm.link_radii)[1]

    commanded = clearance(np.concatenate([[f], q_push]))
    # without a wall the PD takes the arm there
    x_free, _, _ = _pushed(arm, pipe, f, q, q_push, wall=False)
    assert clearance(x_free) == pytest.approx(commanded, abs=2e-3)
    # with the ring the wall stops the link, touching a box of the ring: no deeper than
    # the ring's slack (its radius raised by the chord, the hexagon's corners) and 2 mm
    # of contact compliance
    x, ring, pairs = _pushed(arm, pipe, f, q, q_push, wall=True)
    V, r_ring = wall_polyline(pipe, CONTACT_CHORD)
    slack = (r_ring - pipe.radius) + wall_excess(r_ring, CONTACT_PIECES) + 0.002
    assert commanded < -slack - 0.01
    held = clearance(x)
    assert -slack <= held < 0.0
    assert any({c.id_A, c.id_B} & ring for c in pairs)
