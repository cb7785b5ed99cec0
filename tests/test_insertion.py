"""Follow-the-leader insertion on a base feed: the shape, its invariants, sharp bends,
retraction and the inspection pose, checked against independent geometry."""

from __future__ import annotations

import numpy as np
import pytest

import drake_snake
from drake_snake import Pipe, SnakeArm, Status
from drake_snake.insertion import SweptPath, follow_the_leader, insert, inspect, tangent_frame

MOUTH_X = 2.1
BEND_RADIUS = 0.5


def two_bend_pipe(radius=0.07, blend=BEND_RADIUS):
    """Mouth 2.1 m ahead of the base on its x axis; a 60 deg bend in the x-y plane,
    then a 50 deg climb out of that plane."""
    m = np.array([MOUTH_X, 0.0, 0.0])
    c1 = m + [0.6, 0.0, 0.0]
    d1 = np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    c2 = c1 + 0.7 * d1
    d2 = np.r_[d1[:2] * np.cos(np.radians(50)), np.sin(np.radians(50))]
    return Pipe([m, c1, c2, c2 + 1.2 * d2], radius, blend_radius=blend)


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper(feed_range=(0.0, MOUTH_X))


@pytest.fixture(scope="module")
def pipe():
    return two_bend_pipe()


def path_distance(pipe, p):
    """Independent oracle: distance of p to the swept path (the smooth centerline by
    Pipe.closest_point, and the straight line behind the mouth on B's x axis)."""
    c, _, _ = pipe.closest_point(p)
    d_pipe = float(np.linalg.norm(p - c))
    x = min(p[0], pipe.entry_point[0])
    d_back = float(np.linalg.norm(p - [x, 0.0, 0.0]))
    return min(d_pipe, d_back)


def sampled_clearance(arm, pipe, P, samples=41):
    """Independent oracle: bore radius - link radius - the largest distance of sampled
    points of each link's axis (past the mouth's plane) from the smooth centerline."""
    worst = np.inf
    for k in range(arm.n_modules):
        for t in np.linspace(0.0, 1.0, samples):
            p = (1 - t) * P[k] + t * P[k + 1]
            if (p - pipe.entry_point) @ pipe.entry_normal < 0.0:
                continue
            c, _, _ = pipe.closest_point(p)
            worst = min(worst, pipe.radius - arm.link_radii[k] - np.linalg.norm(p - c))
    return worst


def test_package_exports_insert():
    assert drake_snake.insert is insert
    assert drake_snake.InsertionResult.__name__ == "InsertionResult"


def test_follow_the_leader_invariants(arm, pipe):
    margin = 0.005
    depths = np.linspace(0.0, arm.length, 101)
    res = insert(arm, pipe, depths, clearance_margin=margin)
    assert res.success and all(s is Status.CONVERGED for s in res.status)
    assert res.on_path.all()
    # feed within the range, never through the mouth, monotone with the depth
    assert np.all(res.feed >= 0.0) and np.all(res.feed <= MOUTH_X)
    assert np.all(np.diff(res.feed) > 0.0)
    for d, q, f in zip(depths, res.q, res.feed, strict=True):
        assert arm.within_limits(q)
        P = arm.joint_points(q, f)
        tip, _ = pipe.point_at(d)
        assert np.linalg.norm(P[-1] - tip) <= 1e-5
        # every joint on the swept path (within the path sampling's 0.1 um)
        assert max(path_distance(pipe, p) for p in P) <= 1e-6
        assert sampled_clearance(arm, pipe, P) >= margin - 1e-9
    assert res.max_deviation <= 1e-6
    assert res.min_clearance >= margin
    # the angles change continuously: exact follow-the-leader moves a joint by about
    # depth step / bend radius as the path enters a bend
    step = depths[1] - depths[0]
    assert res.max_joint_step <= step / BEND_RADIUS + np.radians(1.0)
    assert res.max_joint_step > 0.5 * step / BEND_RADIUS  # the bends are felt
    # at full depth the base has come up to (not through) the mouth's plane
    assert res.feed[-1] > MOUTH_X - 0.1


def test_retraction_retraces_the_insertion(arm, pipe):
    depths = np.linspace(0.1, 1.9, 37)
    fwd = insert(arm, pipe, depths)
    back = insert(arm, pipe, depths[::-1])
    assert back.success
    assert np.all(np.diff(back.feed) < 0.0)
    np.testing.assert_allclose(back.feed, fwd.feed[::-1], atol=1e-12)
    np.testing.assert_allclose(back.q, fwd.q[::-1], atol=1e-12)


def test_follow_the_leader_shape_has_the_link_lengths(arm, pipe):
    path = SweptPath(pipe, 5.0)
    f, P = follow_the_leader(arm, path, 1.3)
    np.testing.assert_allclose(np.linalg.norm(np.diff(P, axis=0), axis=1), arm.link_lengths)
    assert P[0, 0] == f and abs(P[0, 1]) < 1e-12 and abs(P[0, 2]) < 1e-12


def test_sharp_bend_leaves_the_path_but_not_the_bore():
    # a 90 deg corner rounded at 0.15 m: consecutive 0.2 m chords there would turn
    # by 2 asin(0.2 / 0.3) = 84 deg, more than the 45 deg joints allow
    pipe = Pipe([[1.0, 0, 0], [1.6, 0, 0], [1.6, 0.8, 0]], 0.12, blend_radius=0.15)
    arm = SnakeArm.paper(feed_range=(-1.2, 1.0))
    margin = 0.002
    depths = np.linspace(0.0, 1.33, 28)
    res = insert(arm, pipe, depths, clearance_margin=margin)
    assert res.on_path[:5].all() and not res.on_path.all()
    assert np.all(np.diff(res.feed) >= 0.0)  # the feed still only advances
    deviations = []
    for i, (q, f) in enumerate(zip(res.q, res.feed, strict=True)):
        assert arm.within_limits(q)
        assert -1.2 <= f <= 1.0
        P = arm.joint_points(q, f)
        # never in the wall, by the independent measure
        assert sampled_clearance(arm, pipe, P) >= margin - 1e-6
        dev = max(path_distance(pipe, p) for p in P)
        deviations.append(dev)
        assert res.deviation[i] == pytest.approx(dev, abs=1e-6)
        if res.status[i] is Status.CONVERGED:
            assert np.linalg.norm(P[-1] - pipe.point_at(depths[i])[0]) <= 1e-5
    # the deviation is reported where the corner forces the body off the path
    assert res.max_deviation > 0.01
    assert res.max_deviation == pytest.approx(max(deviations), abs=1e-6)
    assert np.mean([s is Status.CONVERGED for s in res.status]) >= 0.8


def test_pointing_mode_moves_only_the_last_joint_off_the_path(arm, pipe):
    depths = np.linspace(0.0, arm.length, 21)
    res = insert(arm, pipe, depths, mode="pointing")
    assert res.success
    n = arm.n_modules
    for d, q, f in zip(depths, res.q, res.feed, strict=True):
        X = arm.fk(q, f)
        _, tangent = pipe.point_at(d)
        assert np.degrees(np.arccos(min(1.0, X[:3, 0] @ tangent))) <= 0.01
        P = arm.joint_points(q, f)
        for k in [*range(n), n]:
            if k != n - 1:
                assert path_distance(pipe, P[k]) <= 1e-6
    # in the 0.5 m bends the last joint sits off the arc by sqrt(R^2 + a^2) - R
    expected = np.hypot(BEND_RADIUS, 0.2) - BEND_RADIUS
    assert res.max_deviation == pytest.approx(expected, rel=1e-3)
    assert np.all(res.distal == 1)


def test_inspection_by_the_distal_modules(arm, pipe):
    depths = np.linspace(0.0, arm.length, 21)
    plain = insert(arm, pipe, depths)
    X = arm.fk(plain.q[-1], plain.feed[-1])
    c, s = np.cos(0.2), np.sin(0.2)
    X_look = X.copy()
    X_look[:3, :3] = X[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    X_look[:3, 3] = X[:3, 3] + 0.015 * X[:3, 2] - 0.05 * X[:3, 0]
    res = insert(arm, pipe, depths, inspection=X_look)
    ins = res.inspection
    assert ins.success and arm.within_limits(ins.q)
    X_got = arm.fk(ins.q, res.feed[-1])
    assert np.linalg.norm(X_got[:3, 3] - X_look[:3, 3]) <= 1e-5
    # the proximal body did not move: it is still on the path
    moved = np.abs(ins.q - plain.q[-1]).reshape(-1, 2).max(axis=1) > 0
    first_moved = int(np.argmax(moved))
    assert first_moved >= arm.n_modules - 5
    P = arm.joint_points(ins.q, res.feed[-1])
    for k in range(first_moved + 1):
        assert path_distance(pipe, P[k]) <= 1e-6
    assert sampled_clearance(arm, pipe, P) >= -1e-9
    # inspect() directly, with a fixed module count
    direct = inspect(arm, pipe, plain.q[-1], plain.feed[-1], X_look, n_distal=5)
    assert direct.success


def test_swept_path_samples_lie_on_the_centerline(arm, pipe):
    path = SweptPath(pipe, 3.0)
    assert path.s[0] == -3.0 and path.s[1] == 0.0
    np.testing.assert_allclose(path.points[0], pipe.entry_point - [3.0, 0.0, 0.0], atol=1e-15)
    assert np.all(np.diff(path.s[1:]) > 0.0)
    for s, p, t in zip(path.s[1:], path.points[1:], path.tangents[1:], strict=True):
        p_ref, t_ref = pipe.point_at(s)
        np.testing.assert_allclose(p, p_ref, atol=1e-12)
        np.testing.assert_allclose(t, t_ref, atol=1e-12)
    # the chords are within the path tolerance of the arcs: the middle of each chord
    # is that close to the centerline
    mid = 0.5 * (path.points[1:-1] + path.points[2:])
    far = max(np.linalg.norm(m - pipe.closest_point(m)[0]) for m in mid[::7])
    assert far <= 1.01e-7
    # the normals: unit, normal to the tangents
    np.testing.assert_allclose(np.linalg.norm(path.normals, axis=1), 1.0, atol=1e-12)
    assert np.max(np.abs(np.sum(path.normals * path.tangents, axis=1))) < 1e-9
    rng = np.random.default_rng(2)
    for s in rng.uniform(0.0, pipe.length, 20):
        for u, v in zip(path.point_at(s), pipe.point_at(s), strict=True):
            np.testing.assert_allclose(u, v, atol=1e-15)
        # the deviation kernel against the old construction: the polyline to s by
        # the package's point-to-polyline kernel
        P = path.points[path.index(s)] + rng.normal(0.0, 0.05, (5, 3))
        j = path.index(s)
        V = np.vstack([path.points[: j + 1], pipe.point_at(s)[0]])
        d = np.diff(V, axis=0)
        lens = np.linalg.norm(d, axis=1)
        dirs = np.divide(d, lens[:, None], out=np.zeros_like(d), where=lens[:, None] > 0)
        ref = np.array(
            [min(_point_segment(p, V[k], dirs[k], lens[k]) for k in range(j + 1)) for p in P]
        )
        np.testing.assert_allclose(path.deviation(P, s), ref, atol=1e-12)


def _point_segment(p, a, u, length):
    t = min(max(float((p - a) @ u), 0.0), length)
    return float(np.linalg.norm(p - a - t * u))


def test_compiled_shape2angle_is_the_arms(arm):
    from drake_snake.insertion import _shape_angles

    rng = np.random.default_rng(4)
    for q in rng.uniform(-1.2, 1.2, (20, arm.nq)):
        P = arm.joint_points(q)
        out = np.empty(arm.nq)
        _shape_angles(P + [0.7, -0.2, 0.1], out)  # relative to P[0], wherever it is
        np.testing.assert_allclose(out, arm.angles_from_points(P), atol=1e-12)


def test_tangent_frame_is_rolled_about_the_tangent(pipe):
    X0, X1 = tangent_frame(pipe, 1.0), tangent_frame(pipe, 1.0, roll=0.5)
    _, t = pipe.point_at(1.0)
    np.testing.assert_allclose(X0[:3, 0], t, atol=1e-15)
    np.testing.assert_allclose(X1[:3, 0], t, atol=1e-15)
    assert np.arccos(X0[:3, 1] @ X1[:3, 1]) == pytest.approx(0.5)
    np.testing.assert_allclose(X1[:3, :3].T @ X1[:3, :3], np.eye(3), atol=1e-14)
    assert np.linalg.det(X1[:3, :3]) == pytest.approx(1.0)


def test_roll_reference_is_carried_without_twist(pipe):
    path = SweptPath(pipe)
    depths = np.linspace(0.0, pipe.length, 600)
    frames = [path.frame(d) for d in depths]
    np.testing.assert_allclose(frames[0][:3, :3], np.eye(3), atol=1e-15)  # level with B
    # the first bend is in B's x-y plane: there the frame turns about B's z only
    first = [X for d, X in zip(depths, frames, strict=True) if d < 1.0]
    for X in first:
        np.testing.assert_allclose(X[:3, 2], [0.0, 0.0, 1.0], atol=1e-9)
    # continuous everywhere, also where the tangent swings round to B's y and up
    for Xa, Xb in zip(frames[:-1], frames[1:], strict=True):
        R = Xa[:3, :3].T @ Xb[:3, :3]
        angle = np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0))
        assert angle < 2.0 * (depths[1] - depths[0]) / BEND_RADIUS
        # no twist: the turn between neighbours has no component about the tangent
        twist = 0.5 * (R[2, 1] - R[1, 2])
        assert abs(twist) < 1e-5


def test_fixed_base_arm_inserts_only_its_slack():
    # a fixed base 0.1 m behind the mouth: only the depth that fits is exact
    pipe = Pipe([[1.9, 0, 0], [3.0, 0, 0]], 0.07)
    res = insert(SnakeArm.paper(), pipe, [0.1, 0.3])
    assert np.all(res.feed == 0.0)
    assert res.on_path[0] and res.status[0] is Status.CONVERGED
    assert res.status[1] is not Status.CONVERGED  # beyond the fixed arm's reach


def test_bad_input(arm, pipe):
    with pytest.raises(ValueError, match="arm"):
        insert("arm", pipe, [0.1])
    with pytest.raises(ValueError, match="pipe"):
        insert(arm, None, [0.1])
    with pytest.raises(ValueError, match="mode"):
        insert(arm, pipe, [0.1], mode="fly")
    with pytest.raises(ValueError, match="depths"):
        insert(arm, pipe, [0.1, np.nan])
    with pytest.raises(ValueError, match="depths"):
        insert(arm, pipe, [pipe.length + 1.0])
    with pytest.raises(ValueError, match="depths"):
        insert(arm, pipe, [])
    with pytest.raises(ValueError, match="roll"):
        insert(arm, pipe, [0.1], mode="position", roll=0.3)
    with pytest.raises(ValueError, match="roll"):
        insert(arm, pipe, [0.1, 0.2], mode="pose", roll=[0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="clearance_margin"):
        insert(arm, pipe, [0.1], clearance_margin=-1.0)
    with pytest.raises(ValueError, match="mouth"):
        insert(arm, Pipe([[2.1, 0.1, 0], [3.0, 0.1, 0]], 0.07), [0.1])
    with pytest.raises(ValueError, match="feed_range"):
        insert(SnakeArm.paper(feed_range=(2.5, 3.0)), pipe, [0.1])
    with pytest.raises(ValueError, match="n_distal"):
        inspect(arm, pipe, np.zeros(arm.nq), 0.1, np.eye(4), n_distal=0)


def test_pose_mode_rolls_the_tool_about_the_tangent():
    # the wide curved pipe: the base fed from 1.6 m behind the mouth up to it
    pipe = Pipe([[0.4, 0, 0], [1.55, 0, 0], [1.55, 1.5, 0]], 0.14, blend_radius=1.0)
    arm = SnakeArm.paper(feed_range=(-1.6, 0.4))
    margin = 0.005
    depths = np.linspace(1.0, 2.0, 11)
    a = insert(arm, pipe, depths, mode="pose", roll=0.0, clearance_margin=margin)
    b = insert(arm, pipe, depths, mode="pose", roll=np.radians(5.0), clearance_margin=margin)
    assert a.success
    both = [i for i in range(depths.size) if b.status[i] is Status.CONVERGED]
    assert len(both) >= 5
    for res in (a, b):
        for i, (q, f) in enumerate(zip(res.q, res.feed, strict=True)):
            assert arm.within_limits(q)
            P = arm.joint_points(q, f)
            assert sampled_clearance(arm, pipe, P) >= margin - 1e-6
            if res.status[i] is Status.CONVERGED:
                X = arm.fk(q, f)
                p, t = pipe.point_at(depths[i])
                assert np.linalg.norm(X[:3, 3] - p) <= 1e-5
                assert np.degrees(np.arccos(min(1.0, X[:3, 0] @ t))) <= 0.01
    # whatever the roll's reference, the two plans differ by 5 deg about the tool's x
    for i in both:
        R = arm.fk(a.q[i], a.feed[i])[:3, :3].T @ arm.fk(b.q[i], b.feed[i])[:3, :3]
        assert np.degrees(np.arctan2(R[2, 1], R[1, 1])) == pytest.approx(5.0, abs=0.02)
        assert abs(R[0, 1]) < 1e-3 and abs(R[0, 2]) < 1e-3
