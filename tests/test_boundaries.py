"""Every validated number of the public API at its boundary: zero, a negative value,
NaN (and infinity where only finite values are valid) are a ValueError that names the
parameter; the smallest valid value is accepted and does what it says. Then the
geometries with a base away from the origin and turned: what is given in the world
and what the solver sees in the base frame agree."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw

from drake_snake import Pipe, SnakeArm, Solver, insert, solve, track
from drake_snake.controller import ControllerParams, InsertionController, ScfabrikController
from drake_snake.reachability import reach_map
from drake_snake.scenario import ArmConfig, PipeConfig, Scenario, TargetsConfig, load_scenario
from drake_snake.station import MakeSnakeStation, pd_gains

NAN, INF = float("nan"), float("inf")
TINY = 5e-324  # the smallest positive float

POSITIVE_PARAMS = (
    "tol_position",
    "tol_orientation",
    "influence_distance",
    "max_joint_speed",
    "max_feed_speed",
)


# ------------------------------------------------------------------ ControllerParams
@pytest.mark.parametrize("name", POSITIVE_PARAMS)
@pytest.mark.parametrize("value", [0.0, -0.0, -1e-12, NAN, INF, -INF, "0.1", None, True])
def test_controller_params_positive_fields_reject_their_boundary(name, value):
    params = ControllerParams(**{name: value})
    with pytest.raises(ValueError, match=rf"^controller\.{name} must be a positive finite"):
        params.validate()
    with pytest.raises(ValueError, match=rf"params\.{name}"):
        ScfabrikController(SnakeArm.paper(), 0.01, params)


@pytest.mark.parametrize("name", POSITIVE_PARAMS)
def test_controller_params_positive_fields_accept_the_smallest_positive(name):
    ControllerParams(**{name: TINY}).validate()
    ControllerParams(**{name: np.float32(1e-30)}).validate()


@pytest.mark.parametrize("value", [-1e-12, NAN, INF, "0.005", None, False])
def test_clearance_margin_rejects_its_boundary(value):
    with pytest.raises(ValueError, match=r"controller\.clearance_margin"):
        ControllerParams(clearance_margin=value).validate()


def test_clearance_margin_zero_is_valid():
    ControllerParams(clearance_margin=0.0).validate()
    ControllerParams(clearance_margin=TINY).validate()


@pytest.mark.parametrize("value", [0, -1, 1.0, 1.5, True, "3"])
def test_max_iterations_must_be_a_positive_integer(value):
    with pytest.raises(ValueError, match=r"controller\.max_iterations"):
        ControllerParams(max_iterations=value).validate()


def test_max_iterations_one_is_valid():
    ControllerParams(max_iterations=1).validate()
    ControllerParams(max_iterations=np.int64(1)).validate()


@pytest.mark.parametrize("name", ["use_q_measured", "use_pipe"])
@pytest.mark.parametrize("value", [0, 1, "yes", None])
def test_bool_fields_must_be_bools(name, value):
    with pytest.raises(ValueError, match=rf"controller\.{name} must be a bool"):
        ControllerParams(**{name: value}).validate()


def _insertion_setup():
    arm = SnakeArm.paper(feed_range=(0.0, 2.1))
    m = np.array([2.1, 0.0, 0.0])
    pipe = Pipe([m, m + [0.6, 0.0, 0.0], m + [1.2, 0.4, 0.0]], 0.07, blend_radius=0.5)
    return arm, pipe


@pytest.mark.parametrize("value", [0.0, -0.1, NAN])
def test_insertion_controller_rejects_a_feed_speed_of_zero_or_less(value):
    """A zero feed speed would leave the depth step 0/0 at the first update."""
    arm, pipe = _insertion_setup()
    with pytest.raises(ValueError, match=r"params\.max_feed_speed"):
        InsertionController(arm, pipe, 0.01, ControllerParams(max_feed_speed=value))


def test_insertion_controller_with_a_tiny_feed_speed_moves_by_that_speed():
    arm, pipe = _insertion_setup()
    ctrl = InsertionController(arm, pipe, 0.01, ControllerParams(max_feed_speed=1e-9))
    assert ctrl.max_feed_step == pytest.approx(1e-11, rel=1e-12)


@pytest.mark.parametrize("time_step", [0.0, -0.01, NAN, INF, True, "0.01"])
def test_controllers_reject_a_bad_time_step(time_step):
    with pytest.raises(ValueError, match="time_step"):
        ScfabrikController(SnakeArm.paper(), time_step)
    arm, pipe = _insertion_setup()
    with pytest.raises(ValueError, match="time_step"):
        InsertionController(arm, pipe, time_step)


# ------------------------------------------------------------------ the station
@pytest.mark.parametrize("name", ["pd_bandwidth", "pd_damping"])
@pytest.mark.parametrize("value", [0.0, -1.0, NAN, INF])
def test_station_gains_reject_zero_negative_and_nan(name, value):
    """A zero bandwidth would make a station whose joints feel no spring."""
    scenario = load_scenario("obstacle")
    with pytest.raises(ValueError, match=name):
        MakeSnakeStation(scenario, **{name: value})


@pytest.mark.parametrize(
    ("bandwidth", "damping"), [(0.0, 1.0), (-5.0, 1.0), (NAN, 1.0), (30.0, 0.0), (30.0, NAN)]
)
def test_pd_gains_rejects_what_the_station_rejects(bandwidth, damping):
    from pydrake.multibody.plant import MultibodyPlant

    from drake_snake.model import add_arm

    plant = MultibodyPlant(0.0)
    instance = add_arm(plant, SnakeArm(2, 0.2, 0.02, -1.0, 1.0))
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    with pytest.raises(ValueError, match="bandwidth|damping"):
        pd_gains(plant, ctx, instance, bandwidth, damping)
    kp, kd = pd_gains(plant, ctx, instance, 1e-3, 1e-3)
    assert np.all(kp > 0.0) and np.all(kd > 0.0)


# ------------------------------------------------------------------ scenario timing
def _base():
    """A built-in scenario (a pipe, centerline targets) to change one field of."""
    return load_scenario("curved_pipe")


@pytest.mark.parametrize("name", ["controller_period", "segment_duration"])
@pytest.mark.parametrize("value", [0.0, -0.1, NAN, INF])
def test_scenario_periods_must_be_positive(name, value):
    scenario = dataclasses.replace(_base(), **{name: value})
    with pytest.raises(ValueError, match=rf"^{name} must be"):
        scenario.validate()


@pytest.mark.parametrize("value", [-1e-9, NAN, INF])
def test_settle_time_must_be_finite_and_not_negative(value):
    with pytest.raises(ValueError, match=r"^settle_time must be"):
        dataclasses.replace(_base(), settle_time=value).validate()


def test_the_smallest_valid_timing_is_accepted_and_timed():
    scenario = dataclasses.replace(
        _base(), settle_time=0.0, segment_duration=1e-6, controller_period=1e-6
    ).validate()
    times = scenario.waypoint_times()
    assert times[0] == 0.0
    np.testing.assert_allclose(np.diff(times), 1e-6, rtol=1e-12)
    assert scenario.duration() == pytest.approx(1e-6 * (len(times) - 1), rel=1e-12)


@pytest.mark.parametrize("value", [0.0, -1e-3, NAN])
def test_the_plant_must_be_discrete(value):
    scenario = _base()
    scenario.plant_config.time_step = value
    with pytest.raises(ValueError, match=r"^plant_config\.time_step must be"):
        scenario.validate()


def test_a_realtime_rate_of_zero_is_valid_and_a_negative_one_is_not():
    scenario = _base()
    scenario.simulator_config.target_realtime_rate = 0.0
    scenario.validate()
    for bad in (-1.0, NAN):
        scenario.simulator_config.target_realtime_rate = bad
        with pytest.raises(ValueError, match=r"^simulator_config\.target_realtime_rate must"):
            scenario.validate()


# ------------------------------------------------------------------ scenario arm / pipe
@pytest.mark.parametrize("value", [0.0, -0.1, NAN, INF])
def test_arm_joint_limit_must_be_positive(value):
    with pytest.raises(ValueError, match=r"^arm\.joint_limit must be"):
        dataclasses.replace(_base(), arm=ArmConfig(joint_limit=value)).validate()


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("n_modules", 0),
        ("n_modules", -1),
        ("link_length", 0.0),
        ("link_length", -0.2),
        ("link_length", NAN),
        ("link_radius", -0.01),
        ("link_radius", NAN),
    ],
)
def test_arm_sizes_at_their_boundary(field, value):
    with pytest.raises(ValueError, match=rf"^{field}\b"):
        ArmConfig(**{field: value}).make_arm()


def test_the_smallest_arm_is_valid():
    arm = ArmConfig(n_modules=1, link_length=1e-3, joint_limit=1e-6).make_arm()
    assert arm.nq == 2 and arm.length == pytest.approx(1e-3)


@pytest.mark.parametrize("feed", [[0.5, 0.4], [0.0, NAN], [0.0], [0.0, 1.0, 2.0]])
def test_arm_feed_range_at_its_boundary(feed):
    with pytest.raises(ValueError, match=r"^arm\.feed_range"):
        ArmConfig(feed_range=feed).make_arm()


def test_an_empty_feed_range_is_valid():
    arm = ArmConfig(feed_range=[0.3, 0.3]).make_arm()
    assert arm.feed_range == (0.3, 0.3)


def _pipe_scenario(**pipe):
    base = {"centerline": [[0.3, 0, 0], [2.0, 0, 0]], "radius": 0.1}
    base.update(pipe)
    return dataclasses.replace(
        Scenario(),
        pipe=PipeConfig(**base),
        targets=TargetsConfig(kind="centerline", s_start=0.5, s_end=1.0, count=3),
    )


@pytest.mark.parametrize("value", [0.0, -0.1, NAN, INF])
def test_pipe_radius_must_be_positive(value):
    with pytest.raises(ValueError, match=r"^radius must be"):
        _pipe_scenario(radius=value).validate()


@pytest.mark.parametrize(
    "centerline",
    [[[0.3, 0, 0], [2.0, NAN, 0]], [[0.3, 0], [2.0, 0]], [0.3, 0.0, 0.0], [[[0.3, 0, 0]]]],
)
def test_pipe_centerline_is_named_by_its_full_path(centerline):
    with pytest.raises(ValueError, match=r"^pipe\.centerline"):
        _pipe_scenario(centerline=centerline).validate()


@pytest.mark.parametrize("value", [-1e-9, NAN])
def test_pipe_blend_radius_must_not_be_negative(value):
    with pytest.raises(ValueError, match=r"^blend_radius must be"):
        _pipe_scenario(blend_radius=value).validate()


@pytest.mark.parametrize("count", [0, -1, 1.5])
def test_target_count_must_be_a_positive_integer(count):
    scenario = _pipe_scenario()
    scenario.targets.count = count
    with pytest.raises(ValueError, match=r"^targets\.count must be"):
        scenario.validate()


def test_one_target_is_valid():
    scenario = _pipe_scenario()
    scenario.targets.count = 1
    assert scenario.validate().make_targets().shape == (1, 4, 4)


# ------------------------------------------------------------------ solve / Solver / track
SOLVE_BAD = [
    ("tol_position", 0.0),
    ("tol_position", -1e-6),
    ("tol_position", NAN),
    ("tol_orientation", 0.0),
    ("tol_orientation", -1e-6),
    ("tol_orientation", NAN),
    ("clearance_margin", -1e-9),
    ("clearance_margin", NAN),
    ("max_iterations", 0),
    ("max_iterations", -3),
]


@pytest.mark.parametrize(("name", "value"), SOLVE_BAD)
def test_solver_options_at_their_boundary(name, value):
    arm = SnakeArm(3, 0.1, 0.01, -1.0, 1.0)
    X = arm.fk(np.full(arm.nq, 0.2))
    with pytest.raises(ValueError, match=name):
        solve(arm, X, **{name: value})
    with pytest.raises(ValueError, match=name):
        Solver(arm, **{name: value})
    with pytest.raises(ValueError, match=name):
        track(arm, [X], **{name: value})


def test_the_smallest_solver_options_are_valid():
    """A margin of zero, one iteration and tiny tolerances are accepted; one iteration
    from the answer itself converges."""
    arm = SnakeArm(3, 0.1, 0.01, -1.0, 1.0)
    q = np.full(arm.nq, 0.2)
    X = arm.fk(q)
    res = solve(arm, X, q0=q, clearance_margin=0.0, max_iterations=1)
    assert res.success
    Solver(arm, tol_position=TINY, tol_orientation=TINY)


@pytest.mark.parametrize(
    ("name", "value"), [("clearance_margin", -1e-9), ("clearance_margin", NAN)]
)
def test_insert_options_at_their_boundary(name, value):
    arm, pipe = _insertion_setup()
    with pytest.raises(ValueError, match=name):
        insert(arm, pipe, [0.1], **{name: value})


@pytest.mark.parametrize("depths", [[-1e-9], [NAN], [], [[0.1]]])
def test_insert_depths_at_their_boundary(depths):
    arm, pipe = _insertion_setup()
    with pytest.raises(ValueError, match="depth"):
        insert(arm, pipe, depths)


def test_insert_at_depth_zero_is_valid():
    arm, pipe = _insertion_setup()
    res = insert(arm, pipe, [0.0])
    assert res.success
    np.testing.assert_allclose(arm.fk(res.q[0], res.feed[0])[:3, 3], pipe.entry_point, atol=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"depths": 1}, "depths"),
        ({"depths": 0}, "depths"),
        ({"rolls": 0}, "rolls"),
        ({"rolls": -2}, "rolls"),
        ({"workers": 0}, "workers"),
        ({"seed": -1}, "seed"),
        ({"clearance_margin": -1e-9}, "clearance_margin"),
        ({"clearance_margin": NAN}, "clearance_margin"),
        ({"depths": [NAN]}, "depths"),
        ({"rolls": [INF]}, "rolls"),
    ],
)
def test_reach_map_arguments_at_their_boundary(kwargs, name):
    pipe = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    with pytest.raises(ValueError, match=name):
        reach_map(SnakeArm.paper(), pipe, **kwargs)


def test_the_smallest_reach_map_is_valid():
    pipe = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    rmap = reach_map(
        SnakeArm.paper(),
        pipe,
        depths=2,
        rolls=1,
        feed_range=None,
        workers=1,
        seed=0,
        progress=False,
    )
    assert rmap.fixed.shape == (2, 1) and rmap.fed is None
    np.testing.assert_allclose(rmap.depths, [0.0, pipe.length])


# ------------------------------------------------------------------ a base away from the origin
def _turned_base():
    return RigidTransform(RollPitchYaw(0.4, -0.3, 2.2), [3.0, -1.5, 0.8])


def test_a_turned_base_sees_the_world_pipe_and_targets_in_its_own_frame():
    """Scenario: the pipe and the targets are given in the world; make_pipe() is the
    same pipe in the base frame, and every target is on that pipe's centerline."""
    X_WB = _turned_base()
    R_WB = X_WB.rotation().matrix()
    C_B = np.array([[0.3, 0, 0], [1.2, 0, 0], [1.2, 0.8, 0]])
    scenario = dataclasses.replace(
        Scenario(),
        arm=ArmConfig(X_WB=Transform(X_WB)),
        pipe=PipeConfig(
            centerline=(C_B @ R_WB.T + X_WB.translation()).tolist(),
            radius=0.12,
            blend_radius=0.4,
        ),
        targets=TargetsConfig(kind="centerline", s_start=0.2, s_end=1.4, count=5),
    ).validate()
    pipe_B = scenario.make_pipe()
    np.testing.assert_allclose(pipe_B.entry_point, [0.3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pipe_B.entry_normal, [1.0, 0.0, 0.0], atol=1e-12)
    X_BW = np.linalg.inv(X_WB.GetAsMatrix4())
    for X_WT in scenario.make_targets():
        X_BT = X_BW @ X_WT
        # on the smooth centerline: within the sampled one's chord tolerance
        assert pipe_B.distance(X_BT[:3, 3][None])[0] <= 1e-4
    # and the world pipe is the base one moved by X_WB
    pipe_W = scenario.make_pipe_world()
    np.testing.assert_allclose(
        pipe_W.vertices,
        pipe_B.vertices @ R_WB.T + X_WB.translation(),
        atol=1e-9,
    )


def test_a_turned_base_arm_tool_is_the_world_fk():
    """SnakeArm.X_WB: the controller's targets are world poses; the arm's world tool
    pose is X_WB @ fk(q), for a base away from the origin and turned."""
    X_WB = _turned_base().GetAsMatrix4()
    arm = SnakeArm(3, 0.1, 0.01, -1.0, 1.0, X_WB=X_WB)
    q = np.array([0.2, -0.1, 0.3, 0.05, -0.2, 0.1])
    X_BT = arm.fk(q)
    res = solve(arm, X_BT, q0=np.zeros(arm.nq))
    assert res.success
    np.testing.assert_allclose(arm.X_WB @ arm.fk(res.q), X_WB @ X_BT, atol=1e-4)


# ------------------------------------------------------------------ the pipe's sampling
def _arc_distance(P, corner, d1, d2, R, before, after):
    """Independent oracle: distance of points P to the smooth centerline of one
    corner rounded by radius R (the straight pieces from ``before`` m ahead of the
    corner and to ``after`` m past it, and the tangent arc)."""
    turn = math.acos(float(np.clip(d1 @ d2, -1.0, 1.0)))
    t = R * math.tan(0.5 * turn)
    a, b = corner - t * d1, corner + t * d2  # the arc's ends
    n = np.cross(d1, d2) / np.linalg.norm(np.cross(d1, d2))
    c = a + R * np.cross(n, d1)  # the centre, on the inner side
    out = []
    for p in P:
        # the straight pieces
        d_in = np.linalg.norm(p - (a + float(np.clip((p - a) @ d1, t - before, 0.0)) * d1))
        d_out = np.linalg.norm(p - (b + float(np.clip((p - b) @ d2, 0.0, after - t)) * d2))
        # the arc: the nearest point of the circle, if it lies within the arc
        h = float((p - c) @ n)
        w = p - c - h * n
        best = min(d_in, d_out)
        if np.linalg.norm(w) > 1e-12:
            u = w / np.linalg.norm(w)
            ua = (a - c) / R
            ang = math.atan2(float(np.cross(ua, u) @ n), float(ua @ u))
            if 0.0 <= ang <= turn:
                best = min(best, math.hypot(h, np.linalg.norm(w) - R))
            best = min(best, np.linalg.norm(p - a), np.linalg.norm(p - b))
        out.append(best)
    return np.array(out)


@pytest.mark.parametrize("tol", [1e-4, 1e-5])
def test_pipe_distances_are_within_the_chord_tolerance_of_the_smooth_curve(tol):
    """Pipe: "every distance is exact for the polyline and within chord_tolerance of
    the distance to the smooth curve" -- checked against the arc written here, for a
    pipe whose base is away from the origin and turned."""
    X = RigidTransform(RollPitchYaw(0.7, -0.2, 1.1), [2.0, -3.0, 0.5]).GetAsMatrix4()
    corner = X[:3, :3] @ [1.0, 0.0, 0.0] + X[:3, 3]
    d1 = X[:3, :3] @ [1.0, 0.0, 0.0]
    d2 = X[:3, :3] @ [math.cos(1.0), math.sin(1.0), 0.0]
    start, end = corner - 0.8 * d1, corner + 0.9 * d2
    R = 0.35
    pipe = Pipe([start, corner, end], 0.1, R, chord_tolerance=tol)
    rng = np.random.default_rng(5)
    s = rng.uniform(0.0, pipe.length, 200)
    P = np.array([pipe.point_at(si)[0] for si in s]) + rng.normal(0.0, 0.04, (200, 3))
    err = np.abs(pipe.distance(P) - _arc_distance(P, corner, d1, d2, R, 0.8, 0.9))
    assert err.max() <= tol + 1e-12
    # on the smooth curve itself: within the tolerance, and the sampling is real
    on = np.array([pipe.point_at(si)[0] for si in s])
    d_on = pipe.distance(on)
    assert d_on.max() <= tol + 1e-12 and d_on.max() > 0.05 * tol


@pytest.mark.parametrize("tol", [0.0, -1e-4, NAN, INF])
def test_pipe_chord_tolerance_at_its_boundary(tol):
    with pytest.raises(ValueError, match="chord_tolerance"):
        Pipe([[0, 0, 0], [1, 0, 0], [1, 1, 0]], 0.1, 0.3, chord_tolerance=tol)


def test_a_chord_tolerance_finer_than_the_arc_sample_cap_is_a_value_error():
    with pytest.raises(ValueError, match="chord_tolerance"):
        Pipe([[0, 0, 0], [1, 0, 0], [1, 1, 0]], 0.1, 0.3, chord_tolerance=1e-14)


# ------------------------------------------------------------------ scenario obstacles
@pytest.mark.parametrize(
    ("shape", "size", "match"),
    [
        ("box", [0.1, NAN, 0.1], r"^obstacle 'post' size"),
        ("box", [0.1, 0.0, 0.1], r"^obstacle 'post' \(box\) size must be 3 positive"),
        ("sphere", [-0.05], r"^obstacle 'post' \(sphere\) size must be 1 positive"),
        ("cylinder", [0.05], r"^obstacle 'post' \(cylinder\) size must be 2 positive"),
        ("cone", [0.1], r"^obstacle 'post' shape must be one of"),
    ],
)
def test_obstacle_sizes_at_their_boundary(shape, size, match):
    from drake_snake.scenario import ObstacleConfig

    with pytest.raises(ValueError, match=match):
        ObstacleConfig(name="post", shape=shape, size=size).validate()


def test_the_smallest_obstacle_is_valid():
    from drake_snake.scenario import ObstacleConfig

    ObstacleConfig(name="speck", shape="sphere", size=[TINY]).validate()


@pytest.mark.parametrize("X_WO", [None, "origin", np.eye(4)])
def test_an_obstacle_pose_must_be_a_transform_named_by_the_obstacle(X_WO):
    from drake_snake.scenario import ObstacleConfig

    with pytest.raises(ValueError, match=r"^obstacle 'post' X_WO must be"):
        ObstacleConfig(name="post", X_WO=X_WO).validate()


# ------------------------------------------------------------------ scenario targets
@pytest.mark.parametrize("name", ["s_start", "s_end"])
@pytest.mark.parametrize("value", [-1e-9, NAN, INF, 1.7 + 1e-9])
def test_target_arc_lengths_at_their_boundary(name, value):
    scenario = _pipe_scenario()  # a straight pipe 1.7 m long
    setattr(scenario.targets, name, value)
    with pytest.raises(ValueError, match=rf"^targets\.{name} must"):
        scenario.validate()


def test_target_arc_lengths_at_both_ends_of_the_pipe_are_valid():
    """s in [0, length], both ends included: the first and last waypoints are the
    centerline's ends."""
    scenario = _pipe_scenario()
    scenario.targets.s_start, scenario.targets.s_end = 0.0, 1.7
    X = scenario.validate().make_targets()
    np.testing.assert_allclose(X[0, :3, 3], [0.3, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(X[-1, :3, 3], [2.0, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("depths", [[-1e-9], [NAN], [], [0.1, 99.0]])
def test_insertion_depths_at_their_boundary(depths):
    scenario = load_scenario("insertion")
    scenario.targets.depths = depths
    with pytest.raises(ValueError, match=r"^targets\.depths"):
        scenario.validate()


def test_insertion_depths_at_the_mouth_are_valid():
    scenario = load_scenario("insertion")
    scenario.targets.depths = [0.0]
    np.testing.assert_array_equal(scenario.validate().make_depths(), [0.0])
