"""What a user observes where a plausible bug passed every other test: the insertion
plan's clearance and status, the inspection's best attempt, the reach map's default
feed range and roll sweep, SceneGraph clearances that ignore collision filters, the
contact ring of a base away from the origin, a transformed pipe's sampling, the rate
limit of an arm inside the margin, the move after a held waypoint and the plant
check's feed range and rotations. Each test states the promise of the docstring it
checks, with an independent measure (sampled geometry, test-side FK, invariance under
a rigid move) where one exists."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fk_oracle import half_space_clearance, tool_pose
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_snake import Pipe, SnakeArm, Status, track
from drake_snake.controller import (
    HELD,
    MOVING,
    ControllerParams,
    InsertionController,
    ScfabrikController,
    rate_limited_step,
)
from drake_snake.environment import clearance_from_query, clearances_from_query
from drake_snake.insertion import DISTAL_MODULES, insert, inspect
from drake_snake.model import add_arm, arm_sdf
from drake_snake.reachability import default_feed_range, reach_map
from drake_snake.scene import add_scene
from drake_snake.solvers import Obstacles

MARGIN = 0.005


def _pipe_ahead(radius, mouth_x=2.1):
    """A two-bend pipe (left, then up) with its mouth on the base's x axis."""
    m = np.array([mouth_x, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([math.cos(math.radians(60)), math.sin(math.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * math.cos(math.radians(50)), math.sin(math.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], radius, blend_radius=0.5)


def _segment_distance(P, A, B):
    """Distance of points P (m, 3) to the segments A[i]B[i] (k, 3): (m, k)."""
    AB = B - A
    t = np.einsum("mkj,kj->mk", P[:, None, :] - A[None], AB) / np.einsum("kj,kj->k", AB, AB)
    C = A[None] + np.clip(t, 0.0, 1.0)[..., None] * AB[None]
    return np.linalg.norm(P[:, None, :] - C, axis=2)


def sampled_clearance(arm, pipe, q, feed=0.0, samples=81):
    """Independent oracle: bore radius - link radius - the largest distance from the
    pipe's sampled centerline (its vertices, within 1e-4 m of the smooth curve) of
    points sampled along each link's axis, past the mouth's plane (m)."""
    P = arm.joint_points(q, feed)
    V = pipe.vertices
    worst = math.inf
    t = np.linspace(0.0, 1.0, samples)[:, None]
    for k in range(arm.n_modules):
        pts = (1.0 - t) * P[k] + t * P[k + 1]
        pts = pts[(pts - pipe.entry_point) @ pipe.entry_normal >= 0.0]
        if pts.size:
            d = _segment_distance(pts, V[:-1], V[1:]).min(axis=1)
            worst = min(worst, pipe.radius - arm.link_radii[k] - float(d.max()))
    return worst


# ------------------------------------------------------------------ insertion
@pytest.fixture(scope="module")
def narrow_insertion():
    """The paper arm on a 2.1 m feed before a bore only 12 mm wider than its links:
    the exact follow-the-leader shape clears the wall by 12 mm on the straight, by
    about 2 mm in the bends (less than the 5 mm margin)."""
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = _pipe_ahead(0.0395)
    params = ControllerParams(clearance_margin=MARGIN)
    return arm, pipe, InsertionController(arm, pipe, 0.01, params, depth_initial=0.1)


def test_the_insertion_plan_is_converged_only_when_it_keeps_the_margin(narrow_insertion):
    """InsertionController.plan: the exact follow-the-leader shape "where it fits ...
    the bore with params.clearance_margin to spare", else insert(): a CONVERGED plan
    clears the wall by the margin, measured by sampling."""
    arm, pipe, ctrl = narrow_insertion
    for depth in (0.3, 0.6, 0.9, 1.2):
        f, q, status, c = ctrl.plan(depth)
        measured = sampled_clearance(arm, pipe, q, f)
        assert c == pytest.approx(measured, abs=2e-4)
        tip = arm.fk(q, f)[:3, 3]
        if status is Status.CONVERGED:
            assert measured >= MARGIN - 2e-4, depth
            assert np.linalg.norm(tip - pipe.point_at(depth)[0]) <= 1e-5
    # on the straight (depth 0.3 m) the plan is the exact shape: every joint point on
    # the centerline's axis, the arm straight and 12 mm clear
    f, q, status, c = ctrl.plan(0.3)
    assert status is Status.CONVERGED
    np.testing.assert_allclose(q, 0.0, atol=1e-9)
    assert sampled_clearance(arm, pipe, q, f) == pytest.approx(0.0395 - 0.0275, abs=1e-9)


def test_the_exact_shape_in_a_bend_is_inside_the_margin(narrow_insertion):
    """The premise of the test above: at 0.6 and 0.9 m the follow-the-leader shape
    (insert()'s own first choice) is 2 mm from the wall, well inside 5 mm, so a plan
    that skipped the clearance check would report it as converged."""
    arm, pipe, _ = narrow_insertion
    loose = insert(arm, pipe, [0.6, 0.9], clearance_margin=0.0)
    for k in range(2):
        c = sampled_clearance(arm, pipe, loose.q[k], loose.feed[k])
        assert 0.0 <= c <= MARGIN - 2e-3


def _open_loop(arm, pipe, depth_desired, steps, depth_initial, params):
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(
        InsertionController(arm, pipe, 0.01, params, depth_initial=depth_initial)
    )
    src = builder.AddSystem(ConstantVectorSource([depth_desired]))
    builder.Connect(src.get_output_port(), ctrl.get_depth_desired_input_port())
    sim = Simulator(builder.Build())
    ctx = ctrl.GetMyContextFromRoot(sim.get_context())
    sim.Initialize()
    log = []
    for k in range(1, steps + 1):
        sim.AdvanceTo(k * 0.01 + 1e-6)
        log.append((ctrl.GetPositions(ctx), ctrl.GetStatus(ctx)))
    return log


def test_insertion_status_max_joint_step_counts_the_joints_not_the_feed():
    """InsertionController's status: "max_joint_step is over the joints, the feed step
    is the change of q_commanded[0]". On the straight entry the arm is fed in straight:
    the feed moves by max_feed_speed * time_step per update, no joint moves."""
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = _pipe_ahead(0.07)
    params = ControllerParams(max_feed_speed=0.2, clearance_margin=MARGIN)
    log = _open_loop(arm, pipe, 0.25, 5, 0.1, params)
    x_prev = None
    for x, status in log:
        np.testing.assert_array_equal(x[1:], 0.0)
        assert status["max_joint_step"] == 0.0
        if x_prev is not None:
            assert x[0] - x_prev[0] == pytest.approx(0.2 * 0.01, abs=1e-12)
        x_prev = x


def test_inspect_keeps_the_nearest_attempt_when_none_succeeds():
    """inspect() with n_distal=None "tries the mode's default and then more modules";
    when none reaches the target it returns the attempt that came nearest (by FK),
    as near as the best single module count does."""
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    pipe = _pipe_ahead(0.07)
    plain = insert(arm, pipe, np.linspace(0.0, 1.5, 16))
    q, f = plain.q[-1], plain.feed[-1]
    X = arm.fk(q, f)
    m0 = DISTAL_MODULES["pose"]
    # the tool 28 mm off the centerline, pitched by 1.2 rad; 45 mm off, pitched by 2 rad
    for dy, dz, pitch in ((0.02, 0.02, 1.2), (0.04, 0.0, 2.0)):
        c, s = math.cos(pitch), math.sin(pitch)
        X_far = X.copy()
        X_far[:3, :3] = X[:3, :3] @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        X_far[:3, 3] = X[:3, 3] + dy * X[:3, 1] + dz * X[:3, 2]
        single = [inspect(arm, pipe, q, f, X_far, n_distal=m) for m in (m0, m0 + 1, m0 + 2)]
        assert not any(r.success for r in single)
        errors = [np.linalg.norm(arm.fk(r.q, f)[:3, 3] - X_far[:3, 3]) for r in single]
        # the attempts differ by millimetres, so the choice between them shows
        assert max(errors) - min(errors) > 5e-3
        best = inspect(arm, pipe, q, f, X_far)
        assert not best.success
        e_best = np.linalg.norm(arm.fk(best.q, f)[:3, 3] - X_far[:3, 3])
        assert e_best == pytest.approx(min(errors), abs=1e-9)
        assert best.position_error == pytest.approx(e_best, abs=1e-9)


# ------------------------------------------------------------------ reach map
def test_default_feed_range_is_clamped_at_zero():
    """default_feed_range: "from the whole arm behind the mouth to the base at the
    mouth", and never above zero at its lower end (zero feed is a setting)."""
    arm = SnakeArm.paper()  # 2 m long
    near = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    assert default_feed_range(arm, near) == pytest.approx((0.4 - 2.0, 0.4))
    far = Pipe([[2.6, 0, 0], [3.6, 0, 0]], 0.14)
    assert default_feed_range(arm, far) == (0.0, 2.6)
    rmap = reach_map(arm, far, depths=[0.1], rolls=2, workers=1, progress=False)
    assert rmap.feed_range == (0.0, 2.6)


def _one_arc(row):
    """Whether the True cells of a circular row form one run (or none, or all)."""
    starts = np.count_nonzero(row & ~np.roll(row, 1))
    return starts <= 1


def test_the_roll_sweep_ends_at_its_first_roll_not_found():
    """ReachMap's fixed-base rows: from the start shape's roll the tool turns each way
    "one roll of the grid at a time ... a way ends at its first roll not found", so
    the cells reached at a depth form one arc of the roll circle. At these depths
    (found on this pipe: the random restarts are seeded by the depth's index) some
    rolls cannot be reached on the way round."""
    arm = SnakeArm.paper()
    pipe = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    rmap = reach_map(
        arm,
        pipe,
        depths=np.linspace(0.0, 1.2, 7),
        rolls=72,
        clearance_margin=MARGIN,
        feed_range=None,
        workers=1,
        progress=False,
    )
    for row in rmap.fixed:
        assert _one_arc(row), "".join("#" if v else "." for v in row)
    # at 0.4 and 1.2 m the way round is interrupted
    for row in rmap.fixed[[2, 6]]:
        assert row.any() and not row.all()


def test_the_roll_sweep_turns_both_ways():
    """0.2 m into the pipe the tool can take every roll, and the sweep turns "each way"
    from the start's roll: the whole row is reached, on either side of the start, on
    a grid of 36 rolls and of 72."""
    arm = SnakeArm.paper()
    pipe = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    for rolls in (36, 72):
        rmap = reach_map(
            arm,
            pipe,
            depths=[0.2],
            rolls=rolls,
            clearance_margin=MARGIN,
            feed_range=None,
            workers=1,
            progress=False,
        )
        assert rmap.fixed[0].all(), "".join("#" if v else "." for v in rmap.fixed[0])


# ------------------------------------------------------------------ scene
def _ball(name="ball", xyz=(1.0, 0.0, 0.1), radius=0.05):
    from types import SimpleNamespace

    return SimpleNamespace(
        name=name, shape="sphere", size=[radius], xyz=list(xyz), rpy=[0.0, 0.0, 0.0]
    )


def test_clearance_queries_ignore_collision_filters():
    """clearance_from_query / clearances_from_query: "the geometries among are
    measured whatever SceneGraph's collision filters say"; with among=None only the
    geometries SceneGraph does not filter count."""
    arm = SnakeArm.paper()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    record = add_scene(plant, arm, obstacles=[_ball()])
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
    # the straight arm's link axis runs along x; the ball's centre is 0.1 m above it
    expected = 0.1 - 0.05 - 0.0275
    ball = record.obstacle_geometry_ids
    got = clearance_from_query(query, record.arm_geometry_ids, ball, max_distance=0.2)
    assert got == pytest.approx(expected, abs=1e-9)
    groups = clearances_from_query(query, record.arm_geometry_ids, {"ball": ball}, 0.2)
    assert groups["ball"] == pytest.approx(expected, abs=1e-9)
    assert clearance_from_query(query, record.arm_geometry_ids, None, 0.2) == math.inf


def _contact_boxes(X_WB):
    arm = SnakeArm.paper(X_WB=X_WB)
    pipe = Pipe([[0.3, 0.0, 0.0], [1.5, 0.0, 0.0], [1.5, 3.0, 0.0]], 0.14, 0.6)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    record = add_scene(plant, arm, pipe, pipe_wall="contact")
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    out = {}
    for g in record.pipe_contact_geometry_ids:
        shape = inspector.GetShape(g)
        size = np.array([shape.width(), shape.depth(), shape.height()])
        out[inspector.GetName(g)] = (inspector.GetPoseInFrame(g).GetAsMatrix4(), size)
    return arm, out


def test_the_contact_ring_is_chosen_around_the_base_wherever_it_stands():
    """add_pipe_contact_ring leaves out "every box farther than reach from the base
    origin": a base 3 m from the world origin and turned keeps the same pieces of the
    ring as the base at the origin (each along the same segment of the pipe, moved
    with the base), every one of them within reach of the base."""
    _, at_origin = _contact_boxes(np.eye(4))
    X_WB = RigidTransform(RollPitchYaw(0.3, -0.4, 2.0), [3.0, -1.0, 0.5]).GetAsMatrix4()
    arm, moved = _contact_boxes(X_WB)
    assert at_origin and sorted(moved) == sorted(at_origin)
    reach = arm.length + float(np.max(arm.link_radii))
    for name, (X, size) in moved.items():
        X0, size0 = at_origin[name]
        # (the ring's turn about its axis follows the world's axes, so the mitred box
        # lengths differ a little; the width and the thickness do not)
        np.testing.assert_allclose(size[1:], size0[1:], atol=1e-12)
        # the box runs along its segment: its x axis, moved with the base
        np.testing.assert_allclose(X[:3, 0], X_WB[:3, :3] @ X0[:3, 0], atol=1e-9)
        assert np.linalg.norm(X[:3, 3] - X_WB[:3, 3]) - 0.5 * np.linalg.norm(size) <= reach


def test_a_transformed_pipe_keeps_its_chord_tolerance():
    """Pipe.transformed: "the same pipe expressed in frame A" -- with its sampling
    (chord_tolerance) too, so its vertices and distances are the moved ones."""
    pipe = Pipe([[0.3, 0, 0], [1.2, 0, 0], [1.2, 0.9, 0.3]], 0.1, 0.4, chord_tolerance=2e-6)
    X = RigidTransform(RollPitchYaw(0.5, 0.2, -1.0), [0.7, -2.0, 3.0]).GetAsMatrix4()
    moved = pipe.transformed(X)
    assert moved.vertices.shape == pipe.vertices.shape
    np.testing.assert_allclose(moved.vertices, pipe.vertices @ X[:3, :3].T + X[:3, 3], atol=1e-9)
    rng = np.random.default_rng(3)
    P = rng.uniform([0.0, -0.3, -0.3], [1.5, 1.2, 0.6], (50, 3))
    np.testing.assert_allclose(
        moved.distance(P @ X[:3, :3].T + X[:3, 3]), pipe.distance(P), atol=1e-9
    )


# ------------------------------------------------------------------ rate limit
def test_an_arm_inside_the_margin_steps_away_from_the_wall():
    """rate_limited_step takes the step when it keeps "at least min(margin, clearance
    of q_from)": an arm that starts 1 mm above a floor, under a 5 mm margin, may move
    away from it (the first link's root stays 1 mm above it, the rest rises), not
    towards it."""
    radius, gap, step = 0.01, 0.001, math.radians(3.0)
    arm = SnakeArm(3, 0.1, radius, -math.radians(45.0), math.radians(45.0))
    point, normal = [0.0, 0.0, -(radius + gap)], [0.0, 0.0, 1.0]
    floor = Obstacles(points=[point], normals=[normal])

    def clearance(q):
        return half_space_clearance(arm.link_lengths, arm.link_radii, q, [point], [normal], [-1])

    q0 = np.zeros(6)
    up, down = np.zeros(6), np.zeros(6)
    up[1], down[1] = -math.radians(20.0), math.radians(20.0)
    q, motion = rate_limited_step(arm, q0, up, step, obstacles=floor, margin=0.005)
    assert motion == MOVING
    np.testing.assert_allclose(q, -step * (up != 0), atol=1e-15)
    assert clearance(q0) == pytest.approx(gap, abs=1e-12)
    assert clearance(q) >= clearance(q0) - 1e-12
    # the next step from there is still inside the margin and still allowed
    q2, motion = rate_limited_step(arm, q, up, step, obstacles=floor, margin=0.005)
    assert motion == MOVING
    np.testing.assert_allclose(q2, -2.0 * step * (up != 0), atol=1e-15)
    q, motion = rate_limited_step(arm, q0, down, step, obstacles=floor, margin=0.005)
    assert motion == HELD
    np.testing.assert_array_equal(q, q0)


# ------------------------------------------------------------------ track
def test_the_move_after_a_held_waypoint_starts_where_the_tool_is():
    """track(): a waypoint that fails holds the last q, and "the next move starts from
    where the tool is": the waypoint after it is reached as if the failed one had not
    been asked for (the same event and q), over six random cases."""
    limit = math.radians(60.0)
    arm = SnakeArm(5, 0.1, 0.01, [-limit, -limit], [limit, limit])
    rng = np.random.default_rng(1)
    for _ in range(6):
        qa = rng.uniform(-0.5, 0.5, arm.nq)
        qc = qa + rng.uniform(-0.3, 0.3, arm.nq)
        A, C = arm.fk(qa), arm.fk(qc)
        B = A.copy()
        B[:3, 3] *= 0.7 / np.linalg.norm(A[:3, 3])  # 0.7 m out: beyond the 0.5 m arm
        with_miss = track(arm, [A, B, C], mode="pose", q0=qa)
        without = track(arm, [A, C], mode="pose", q0=qa)
        assert with_miss.events[1] == "held"
        assert with_miss.events[2] == without.events[1]
        assert with_miss.tracked[2]
        np.testing.assert_allclose(with_miss.results[2].q, without.results[1].q, atol=1e-9)
        R, p = tool_pose(arm.link_lengths, with_miss.results[2].q)
        assert np.linalg.norm(p - C[:3, 3]) <= 1e-4


# ------------------------------------------------------------------ plant check
def _plant_of(arm, sdf=None):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), builder)
    if sdf is None:
        instance = add_arm(plant, arm)
    else:
        (instance,) = Parser(plant).AddModelsFromString(sdf, "sdf")
        base = plant.GetFrameByName("rail" if arm.has_feed else "base", instance)
        plant.WeldFrames(plant.world_frame(), base, RigidTransform(arm.X_WB))
    plant.Finalize()
    return plant, scene_graph, instance


def test_the_plant_check_compares_the_upper_end_of_the_feed_range():
    """The arm is checked against the plant "the feed range included": an arm that may
    feed 0.1 m further than the plant's rail is a ValueError naming feed_range."""
    pipe = _pipe_ahead(0.07)
    plant, _, instance = _plant_of(SnakeArm.paper(feed_range=(0.0, 2.0)))
    longer = SnakeArm.paper(feed_range=(0.0, 2.1))
    with pytest.raises(ValueError, match="feed_range"):
        InsertionController(longer, pipe, 0.01, plant=plant, model_instance=instance)
    same = SnakeArm.paper(feed_range=(0.0, 2.0))
    InsertionController(same, pipe, 0.01, plant=plant, model_instance=instance)


def test_the_plant_check_sees_a_base_turned_by_half_a_milliradian():
    """A base 0.5 mrad (a third of the default orientation tolerance) off the plant's
    is a ValueError naming X_WB: the check is far tighter than the task's tolerance."""
    plant, _, instance = _plant_of(SnakeArm.paper())
    turned = SnakeArm.paper(X_WB=RigidTransform(RollPitchYaw(0.0, 0.0, 5e-4), [0, 0, 0]))
    with pytest.raises(ValueError, match="X_WB"):
        ScfabrikController(turned, 0.01, plant=plant, model_instance=instance)
    ScfabrikController(SnakeArm.paper(), 0.01, plant=plant, model_instance=instance)


def test_a_plant_whose_tool_frame_is_turned_is_not_a_snake_arm():
    """SnakeArm.from_plant checks the plant's tool pose against the arm's FK: a tool
    frame turned by 0.5 mrad about its x axis is a ValueError, and so is a controller
    built on that plant."""
    arm = SnakeArm(4, 0.2, 0.02, -math.radians(50.0), math.radians(50.0))
    sdf = arm_sdf(arm, "turned_tool")
    n = arm.n_modules
    head = f'<frame name="tool" attached_to="link_{n - 1}">'
    start = sdf.index(head)
    pose_start = sdf.index("<pose>", start)
    pose_end = sdf.index("</pose>", pose_start)
    fields = sdf[pose_start + len("<pose>") : pose_end].split()
    assert fields[3:] == ["0", "0", "0"]
    fields[3] = "0.0005"
    sdf = sdf[: pose_start + len("<pose>")] + " ".join(fields) + sdf[pose_end:]
    plant, scene_graph, instance = _plant_of(arm, sdf)
    with pytest.raises(ValueError, match="kinematics"):
        SnakeArm.from_plant(plant, instance, link_radius=0.02)
    with pytest.raises(ValueError):
        ScfabrikController(arm, 0.01, plant=plant, model_instance=instance)
