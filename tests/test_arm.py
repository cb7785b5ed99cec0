"""SnakeArm against its Drake model and its own kinematics (paper §2.1)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import SnakeArm
from drake_snake.model import joint_names

N_SAMPLES = 1000


def random_q(arm, rng, n):
    """n joint vectors uniform in the arm's limits, shape (n, nq)."""
    return rng.uniform(arm.q_lower, arm.q_upper, size=(n, arm.nq))


def random_points(arm, rng):
    """Joint points from random unit link directions with the arm's link lengths (not FK)."""
    u = rng.normal(size=(arm.n_modules, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return np.vstack([np.zeros(3), np.cumsum(arm.link_lengths[:, None] * u, axis=0)])


def random_q_unlimited(arm, rng, max_pitch):
    """q beyond the joint limits: |yaw| < 180 deg, |pitch| <= max_pitch."""
    q = np.empty(arm.nq)
    q[0::2] = rng.uniform(-np.pi, np.pi, arm.n_modules) * (1.0 - 1e-12)
    q[1::2] = rng.uniform(-max_pitch, max_pitch, arm.n_modules)
    return q


# ---------------------------------------------------------------- against the plant


def test_fk_equals_plant_tool_pose(arm_plant, rng):
    ap = arm_plant
    worst = 0.0
    for q in random_q(ap.arm, rng, N_SAMPLES):
        ap.plant.SetPositions(ap.context, q)
        X_WT = ap.plant.CalcRelativeTransform(ap.context, ap.plant.world_frame(), ap.tool)
        worst = max(worst, np.max(np.abs(X_WT.GetAsMatrix4() - ap.arm.X_WB @ ap.arm.fk(q))))
    assert worst <= 1e-12


def test_link_frames_equal_plant_link_tips(arm_plant, rng):
    # link_frames()[k] is link_k's frame moved to the link's tip
    ap = arm_plant
    plant = ap.plant
    links = [plant.GetBodyByName(f"link_{k}", ap.instance) for k in range(ap.arm.n_modules)]
    tip = np.eye(4)
    for q in random_q(ap.arm, rng, 50):
        plant.SetPositions(ap.context, q)
        frames = ap.arm.link_frames(q)
        for k, body in enumerate(links):
            tip[0, 3] = ap.arm.link_lengths[k]
            X_WL = plant.EvalBodyPoseInWorld(ap.context, body).GetAsMatrix4() @ tip
            np.testing.assert_allclose(X_WL, ap.arm.X_WB @ frames[k], rtol=0, atol=1e-12)


def test_plant_positions_are_in_q_order(arm_plant):
    ap = arm_plant
    assert ap.plant.num_positions() == ap.arm.nq
    for i, name in enumerate(joint_names(ap.arm)):
        assert ap.plant.GetJointByName(name, ap.instance).position_start() == i


def test_plant_joint_limits_equal_arm_limits(arm_plant):
    ap = arm_plant
    np.testing.assert_array_equal(ap.plant.GetPositionLowerLimits(), ap.arm.q_lower)
    np.testing.assert_array_equal(ap.plant.GetPositionUpperLimits(), ap.arm.q_upper)


def test_zero_configuration_is_straight_along_base_x(arm_plant):
    ap = arm_plant
    ap.plant.SetPositions(ap.context, np.zeros(ap.arm.nq))
    X_WT = ap.plant.CalcRelativeTransform(ap.context, ap.plant.world_frame(), ap.tool)
    X_BT = np.linalg.inv(ap.arm.X_WB) @ X_WT.GetAsMatrix4()
    expected = np.eye(4)
    expected[0, 3] = ap.arm.length
    np.testing.assert_allclose(X_BT, expected, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- Shape2angle round trips


def test_points_round_trip(sample_arms, rng):
    for arm in sample_arms.values():
        for _ in range(200):
            P = random_points(arm, rng)
            np.testing.assert_allclose(
                arm.joint_points(arm.angles_from_points(P)), P, rtol=0, atol=1e-12
            )


def test_angles_round_trip_well_conditioned(sample_arms, rng):
    for arm in sample_arms.values():
        for _ in range(200):
            q = random_q_unlimited(arm, rng, np.radians(60.0))
            np.testing.assert_allclose(
                arm.angles_from_points(arm.joint_points(q)), q, rtol=0, atol=1e-12
            )


def test_angles_round_trip_near_pitch_singularity(sample_arms, rng):
    # up to 89 deg of pitch: each near-singular module scales a rounding error in the
    # frames by about 1/cos(pitch), so the 25-module chain keeps ~1e-9 rad, not 1e-12
    for arm in sample_arms.values():
        for _ in range(200):
            q = random_q_unlimited(arm, rng, np.radians(89.0))
            np.testing.assert_allclose(
                arm.angles_from_points(arm.joint_points(q)), q, rtol=0, atol=1e-8
            )


def test_angles_at_pitch_singularity_reproduce_points(sample_arms):
    arm = sample_arms["three"]
    q = np.radians([30.0, 90.0, 40.0, -20.0, -15.0, 10.0])
    P = arm.joint_points(q)
    q_back = arm.angles_from_points(P)
    assert q_back[0] == 0.0  # yaw is undefined at |pitch| = 90 deg; 0 by contract
    assert q_back[1] == pytest.approx(np.pi / 2, abs=1e-12)
    np.testing.assert_allclose(arm.joint_points(q_back), P, rtol=0, atol=1e-12)


def test_points_off_length_rejected():
    arm = SnakeArm.paper()
    P = arm.joint_points(np.zeros(arm.nq))
    P[3:, 0] += 1e-4  # segment 2 is now 0.2001 m
    with pytest.raises(ValueError, match="P segment 2"):
        arm.angles_from_points(P)
    P[3:, 0] -= 1e-4 - 1e-7  # within the default 1e-6 m tolerance
    arm.angles_from_points(P)


# ---------------------------------------------------------------- construction and errors


def test_paper_arm():
    arm = SnakeArm.paper()
    assert arm.n_modules == 10 and arm.nq == 20
    assert arm.length == pytest.approx(2.0, abs=1e-15)
    np.testing.assert_array_equal(arm.link_radii, np.full(10, 0.0275))
    np.testing.assert_array_equal(arm.q_upper, np.full(20, np.radians(45.0)))
    np.testing.assert_array_equal(arm.q_lower, -arm.q_upper)
    np.testing.assert_array_equal(arm.X_WB, np.eye(4))


def test_limits_broadcast_from_scalar_pair_and_per_joint():
    pair = SnakeArm(3, 0.1, 0.01, [-0.5, -0.2], [0.6, 0.3])
    np.testing.assert_array_equal(pair.q_lower, np.tile([-0.5, -0.2], 3))
    np.testing.assert_array_equal(pair.q_upper, np.tile([0.6, 0.3], 3))
    per_joint = SnakeArm(2, [0.1, 0.2], [0.01, 0.02], -np.arange(1.0, 5.0), np.arange(1.0, 5.0))
    np.testing.assert_array_equal(per_joint.q_upper, [1.0, 2.0, 3.0, 4.0])
    assert per_joint.length == pytest.approx(0.3)


def test_within_limits_and_clip():
    arm = SnakeArm.paper()
    q = np.zeros(arm.nq)
    q[5] = np.radians(45.0) + 1e-9
    assert not arm.within_limits(q)
    assert arm.within_limits(q, tol=1e-8)
    assert arm.within_limits(arm.clip(q))


def _good(**overrides):
    kwargs = dict(n_modules=3, link_length=0.2, link_radius=0.02, joint_lower=-0.5, joint_upper=0.5)
    kwargs.update(overrides)
    return kwargs


@pytest.mark.parametrize(
    "overrides, match",
    [
        (dict(n_modules=0), "n_modules"),
        (dict(n_modules=-2), "n_modules"),
        (dict(n_modules=2.5), "n_modules"),
        (dict(n_modules=True), "n_modules"),
        (dict(link_length=0.0), "link_length"),
        (dict(link_length=[0.2, -0.1, 0.2]), "link_length"),
        (dict(link_length=[0.2, 0.2]), "link_length"),
        (dict(link_length=np.nan), "link_length"),
        (dict(link_length=np.inf), "link_length"),
        (dict(link_length="long"), "link_length"),
        (dict(link_radius=0.0), "link_radius"),
        (dict(link_radius=-0.01), "link_radius"),
        (dict(link_radius=[0.01, np.nan, 0.01]), "link_radius"),
        (dict(joint_lower=np.inf), "joint_lower"),
        (dict(joint_upper=[0.1, 0.2, 0.3]), "joint_upper"),
        (dict(joint_lower=0.6), "joint_lower must not exceed joint_upper"),
        (dict(joint_lower=[-0.1, 0.3], joint_upper=[0.1, 0.2]), "joint_lower"),
        (dict(X_WB=np.eye(3)), "X_WB"),
        (dict(X_WB=np.full((4, 4), np.nan)), "X_WB"),
        (dict(X_WB=2.0 * np.eye(4)), "X_WB"),
    ],
)
def test_constructor_rejects_bad_input(overrides, match):
    with pytest.raises(ValueError, match=match):
        SnakeArm(**_good(**overrides))


@pytest.mark.parametrize(
    "method, value, match",
    [
        ("fk", np.zeros(5), r"q must have shape \(6,\)"),
        ("fk", np.zeros((6, 1)), r"q must have shape"),
        ("joint_points", [0, 0, 0, np.nan, 0, 0], "q contains NaN"),
        ("link_frames", [0, 0, np.inf, 0, 0, 0], "q contains NaN or inf"),
        ("within_limits", np.zeros(7), "q must have shape"),
        ("angles_from_points", np.zeros((3, 3)), r"P must have shape \(4, 3\)"),
        ("angles_from_points", np.full((4, 3), np.nan), "P contains NaN"),
        ("angles_from_points", np.ones((4, 3)), r"P\[0\]"),
        ("angles_from_points", np.zeros((4, 3)), "P segment 0"),
    ],
)
def test_methods_reject_bad_input(method, value, match):
    arm = SnakeArm(**_good())
    with pytest.raises(ValueError, match=match):
        getattr(arm, method)(value)


def test_feed_translates_every_frame_along_base_x(sample_arms, rng):
    for fixed in sample_arms.values():
        arm = SnakeArm(
            fixed.n_modules,
            fixed.link_lengths,
            fixed.link_radii,
            fixed.q_lower,
            fixed.q_upper,
            X_WB=fixed.X_WB,
            feed_range=(-0.1, 0.9),
        )
        assert arm.has_feed and arm.feed_range == (-0.1, 0.9)
        assert not fixed.has_feed and fixed.feed_range is None
        q = rng.uniform(arm.q_lower, arm.q_upper)
        f = float(rng.uniform(-0.1, 0.9))
        P0, P = fixed.joint_points(q), arm.joint_points(q, feed=f)
        np.testing.assert_allclose(P - P0, np.tile([f, 0.0, 0.0], (arm.n_modules + 1, 1)))
        np.testing.assert_array_equal(arm.joint_points(q, feed=0.0), P0)
        T = np.eye(4)
        T[0, 3] = f
        np.testing.assert_allclose(arm.fk(q, feed=f), T @ fixed.fk(q), atol=1e-15)
        np.testing.assert_allclose(arm.link_frames(q, f), T @ fixed.link_frames(q), atol=1e-15)
        # angles_from_points is the joint-angle inverse: the base offset removed
        np.testing.assert_allclose(arm.angles_from_points(P - P[0]), q, atol=1e-9)


def test_feed_validation_and_equality():
    with pytest.raises(ValueError, match="feed_range"):
        SnakeArm.paper(feed_range=(1.0, 0.0))
    with pytest.raises(ValueError, match="feed_range"):
        SnakeArm.paper(feed_range=(0.0, float("nan")))
    with pytest.raises(ValueError, match="feed_range"):
        SnakeArm.paper(feed_range=0.5)
    q = np.zeros(20)
    with pytest.raises(ValueError, match="feed"):
        SnakeArm.paper().fk(q, feed=0.1)  # a fixed base has no feed
    with pytest.raises(ValueError, match="feed"):
        SnakeArm.paper(feed_range=(0.0, 1.0)).fk(q, feed=float("inf"))
    a, b = SnakeArm.paper(feed_range=(0.0, 1.0)), SnakeArm.paper(feed_range=(0.0, 1.0))
    assert a == b and hash(a) == hash(b)
    assert a != SnakeArm.paper() and a != SnakeArm.paper(feed_range=(0.0, 1.1))
    assert "feed in [0, 1] m" in repr(a) and "feed" not in repr(SnakeArm.paper())


def test_with_feed_range_keeps_everything_but_the_feed():
    X_WB = np.eye(4)
    X_WB[:3, 3] = [0.1, -0.2, 0.3]
    arm = SnakeArm(3, [0.3, 0.15, 0.25], [0.03, 0.02, 0.02], -0.6, [0.5, 0.6, 0.7] * 2, X_WB=X_WB)
    fed = arm.with_feed_range((-0.2, 0.4))
    assert fed.feed_range == (-0.2, 0.4) and not arm.has_feed
    assert fed == SnakeArm(
        3,
        [0.3, 0.15, 0.25],
        [0.03, 0.02, 0.02],
        -0.6,
        [0.5, 0.6, 0.7] * 2,
        X_WB=X_WB,
        feed_range=(-0.2, 0.4),
    )
    assert fed.with_feed_range(None) == arm
    with pytest.raises(ValueError, match="feed"):
        arm.with_feed_range((1.0, 0.0))
