"""Pipe geometry: exact clearance, entry plane, projection, arc length, blending, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_snake import SnakeArm
from drake_snake.pipe import Pipe

R_LINK = 0.0275
#: a sharp 90 deg corner at (1, 0, 0): along +x, then along +y
CORNER = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])


def _piece_distances(P, v0, v1):
    """Distances (N, m) of points P to the segments v0[j] -> v1[j] (plain numpy)."""
    d = v1 - v0
    w = P[:, None, :] - v0[None, :, :]
    s = np.clip(np.einsum("nmk,mk->nm", w, d) / np.sum(d * d, axis=1), 0.0, 1.0)
    return np.linalg.norm(w - s[:, :, None] * d[None, :, :], axis=2)


def dense_max(pipe, a, b, n=100_001):
    """max over the part of ab past the entry plane of the distance to pipe.vertices,
    by sampling n points of that part (ends included) and resampling around the best
    samples at a step of 2e-10 of its length."""
    clipped = _clip(pipe, a, b)
    if clipped is None:
        return -np.inf
    a, b = clipped
    v0, v1 = pipe.vertices[:-1], pipe.vertices[1:]
    # only pieces that can be the nearest to some point of ab: with U the largest
    # distance of ab to any one piece, a piece farther than U from every point of ab
    # (here: from the ball around ab) is never the nearest
    mid, half = 0.5 * (a + b), 0.5 * np.linalg.norm(b - a)
    U = float(np.min(np.max(_piece_distances(np.array([a, b]), v0, v1), axis=0)))
    keep = _piece_distances(mid[None, :], v0, v1)[0] - half <= U
    v0, v1 = v0[keep], v1[keep]

    def sample(t):
        P = a + t[:, None] * (b - a)
        return np.concatenate(
            [
                np.min(_piece_distances(P[i], v0, v1), axis=1)
                for i in np.array_split(np.arange(t.size), max(1, t.size // 5000))
            ]
        )

    t = np.linspace(0.0, 1.0, n)
    d = sample(t)
    best = float(np.max(d))
    step = 1.0 / (n - 1)
    for i in np.argsort(d)[-3:]:
        tt = np.linspace(max(0.0, t[i] - step), min(1.0, t[i] + step), 100_001)
        best = max(best, float(np.max(sample(tt))))
    return best


def _clip(pipe, a, b):
    """The part of ab past the entry plane as its two ends, or None if there is none."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ha, hb = pipe.entry_distance(a), pipe.entry_distance(b)
    if ha < 0.0 and hb < 0.0:
        return None
    if ha < 0.0:
        a = a + ha / (ha - hb) * (b - a)
    elif hb < 0.0:
        b = a + ha / (ha - hb) * (b - a)
    return a, b


def _clipped_end_values(pipe, a, b):
    """Distances at the two ends of the part of ab past the entry plane."""
    return tuple(pipe.distance(p) for p in _clip(pipe, a, b))


def brute_distance(pipe, p):
    """Distance of p to the polyline, one piece at a time (independent of the class)."""
    v = pipe.vertices
    best = np.inf
    for j in range(v.shape[0] - 1):
        d = v[j + 1] - v[j]
        s = np.clip(np.dot(p - v[j], d) / np.dot(d, d), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(p - v[j] - s * d)))
    return best


# ---------------------------------------------------------------------- hand-computed cases
def test_link_parallel_to_axis_offset_by_d():
    pipe = Pipe([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 0.14)
    d = 0.03
    a, b = [0.5, 0.0, d], [0.7, 0.0, d]
    assert pipe.segment_distance(a, b) == pytest.approx(d, abs=1e-15)
    per_link, minimum = pipe.clearance_of_points([a, b], R_LINK)
    assert per_link.shape == (1,)
    assert minimum == pytest.approx(0.14 - R_LINK - d, abs=1e-15)


def test_tilted_link_in_straight_pipe_is_farthest_at_its_end():
    pipe = Pipe([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 0.14)
    assert pipe.segment_distance([0.5, 0.0, 0.0], [0.7, 0.03, 0.04]) == pytest.approx(0.05)


def test_chord_across_the_inside_of_a_bend_is_farthest_in_its_middle():
    # p(t) = (0.7 + 0.3 t, 0.1 t): distance 0.1 t to the first piece, 0.3 (1 - t) to
    # the second; both ends lie on the centerline and the max 0.075 is at t = 0.75
    pipe = Pipe(CORNER, 0.14)
    a, b = np.array([0.7, 0.0, 0.0]), np.array([1.0, 0.1, 0.0])
    assert pipe.distance(a) == 0.0 and pipe.distance(b) == 0.0
    assert pipe.segment_distance(a, b) == pytest.approx(0.075, abs=1e-15)
    assert pipe.distance(a + 0.75 * (b - a)) == pytest.approx(0.075, abs=1e-15)


def test_link_outside_a_bend_is_closest_in_its_middle():
    # x = 1.2: distance 0.2 beside the second piece (y >= 0), sqrt(0.04 + y^2) to the
    # corner vertex for y < 0; nearest in the middle, farthest at the y = -0.2 end
    pipe = Pipe(CORNER, 0.14)
    a, b = [1.2, -0.2, 0.0], [1.2, 0.3, 0.0]
    assert pipe.segment_distance(a, b) == pytest.approx(math.sqrt(0.08), abs=1e-15)
    assert pipe.distance([1.2, 0.1, 0.0]) == pytest.approx(0.2)


def test_link_before_the_entry_plane_is_unconstrained():
    pipe = Pipe([[0.5, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.14)
    a, b = [0.0, 1.0, 0.0], [0.4999, 2.0, 0.0]
    assert pipe.segment_distance(a, b) == -np.inf
    per_link, minimum = pipe.clearance_of_points([a, b], R_LINK)
    assert per_link[0] == np.inf and minimum == np.inf


def test_link_crossing_the_entry_plane_is_clipped_at_it():
    pipe = Pipe([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 0.14)
    # x(t) = -0.5 + 0.6 t crosses x = 0 at t = 5/6, where y = 0.1; y = 0.02 at the end
    a, b = [-0.5, 0.5, 0.0], [0.1, 0.02, 0.0]
    assert pipe.segment_distance(a, b) == pytest.approx(0.1, abs=1e-12)
    # reversed direction, same part
    assert pipe.segment_distance(b, a) == pytest.approx(0.1, abs=1e-12)
    # a point exactly on the plane counts as past it
    assert pipe.segment_distance([0.0, 0.05, 0.0], [-0.2, 0.5, 0.0]) == pytest.approx(0.05)


def test_clearance_of_the_straight_arm_in_a_straight_pipe():
    arm = SnakeArm.paper()
    pipe = Pipe([[0.5, 0.0, 0.0], [3.0, 0.0, 0.0]], 0.14)
    per_link, minimum = pipe.clearance(arm, np.zeros(arm.nq))
    # links 0, 1 end at x = 0.2, 0.4 (before the mouth); link 2 crosses it
    assert per_link[0] == np.inf and per_link[1] == np.inf
    np.testing.assert_allclose(per_link[2:], 0.14 - R_LINK, atol=1e-15)
    assert minimum == pytest.approx(0.14 - R_LINK)
    # a link cutting the wall gives a negative clearance
    q = np.zeros(arm.nq)
    q[2 * 5] = math.radians(45.0)
    per_link, minimum = pipe.clearance(arm, q)
    assert minimum < 0.0 and np.argmin(per_link) == arm.n_modules - 1


def test_clearance_matches_segment_distance_per_link():
    arm = SnakeArm.paper()
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6)
    q = np.random.default_rng(3).uniform(-0.3, 0.3, arm.nq)
    P = arm.joint_points(q)
    per_link, minimum = pipe.clearance(arm, q)
    expect = [0.14 - R_LINK - pipe.segment_distance(P[k], P[k + 1]) for k in range(10)]
    np.testing.assert_allclose(per_link, expect, rtol=0, atol=1e-15)
    assert minimum == min(expect)
    radii = np.linspace(0.01, 0.03, 10)
    per_link2, _ = pipe.clearance_of_points(P, radii)
    np.testing.assert_allclose(per_link2 - per_link, R_LINK - radii, atol=1e-15)


# ---------------------------------------------------------------------- exactness
def _random_case(rng, blended):
    k = int(rng.integers(2, 7))
    pts = np.cumsum(rng.normal(size=(k, 3)), axis=0)
    try:
        # a coarse chord tolerance keeps the dense reference affordable
        pipe = Pipe(pts, 0.3, 0.15 if blended else 0.0, chord_tolerance=1e-3)
    except ValueError:
        return None
    kind = rng.integers(3)
    if kind == 0:
        # a link near the centerline, roughly along it (the case that matters)
        c, t = pipe.point_at(rng.uniform(0.0, pipe.length))
        a = c + rng.normal(size=3) * 0.1
        d = t + 0.5 * rng.normal(size=3)
        b = a + rng.uniform(0.1, 0.6) * d / np.linalg.norm(d)
    elif kind == 1:
        # a chord across a bend, both ends near the centerline: farthest inside
        s = pipe.closest_point(pts[rng.integers(1, k - 1)] if k > 2 else pts[1])[1]
        a = pipe.point_at(s - 0.3)[0] + rng.normal(size=3) * 0.02
        b = pipe.point_at(s + 0.3)[0] + rng.normal(size=3) * 0.02
    else:
        a = pts[0] + rng.normal(size=3) * 1.5
        b = a + rng.normal(size=3)
    return pipe, a, b


@pytest.mark.parametrize("blended", [False, True])
def test_segment_distance_is_exact_against_dense_sampling(blended):
    rng = np.random.default_rng(7 if blended else 11)
    done = interior = 0
    while done < 25:
        case = _random_case(rng, blended)
        if case is None:
            continue
        pipe, a, b = case
        exact = pipe.segment_distance(a, b)
        ref = dense_max(pipe, a, b)
        if ref == -np.inf:
            assert exact == -np.inf
            continue
        # every sample is <= the exact max; the best refined sample is within 1e-9 of
        # it plus the resolution of the refinement (slope <= |b - a|, step 2e-10)
        assert exact >= ref - 1e-12
        assert exact <= ref + 1e-9 + np.linalg.norm(b - a) * 2e-10
        done += 1
        interior += exact > max(_clipped_end_values(pipe, a, b)) + 1e-6
    # the cases include maxima strictly inside the link, which end points would miss
    assert interior >= 3


def test_segment_distance_is_exact_in_a_finely_blended_pipe():
    # links inside the bore across a bend sampled finer than the default (many short,
    # nearly collinear pieces: the hard case for round-off and for the pruning)
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6, chord_tolerance=1e-5)
    assert pipe.vertices.shape[0] > 100
    rng = np.random.default_rng(5)
    interior = 0
    for i in range(6):
        if i < 2:
            # a chord of the arc (it starts at s = 0.9): farthest in its middle
            s = 1.0 + 0.5 * i
            a, b = pipe.point_at(s)[0], pipe.point_at(s + 0.2)[0]
        else:
            c, t = pipe.point_at(rng.uniform(0.5, 2.0))
            a = c + rng.normal(size=3) * 0.05
            d = t + 0.4 * rng.normal(size=3)
            b = a + 0.2 * d / np.linalg.norm(d)
        exact = pipe.segment_distance(a, b)
        ref = dense_max(pipe, a, b)
        assert ref - 1e-12 <= exact <= ref + 1e-9 + 2e-11
        interior += exact > max(_clipped_end_values(pipe, a, b)) + 1e-6
    assert interior >= 2


def test_distance_matches_a_brute_force_reference():
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6, chord_tolerance=1e-4)
    P = np.random.default_rng(2).normal(size=(20, 3)) + [1.0, 0.5, 0.0]
    np.testing.assert_allclose(pipe.distance(P), [brute_distance(pipe, p) for p in P], atol=1e-14)
    assert isinstance(pipe.distance(P[0]), float)


# ---------------------------------------------------------------------- projection
def test_projection_lands_in_the_free_bore_and_leaves_the_rest_alone():
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6)
    rng = np.random.default_rng(4)
    P = rng.uniform([-0.3, -0.4, -0.4], [1.9, 1.6, 0.4], size=(400, 3))
    r = rng.uniform(0.0, 0.12, size=400)
    Q = pipe.project_points(P, r)
    d_before = pipe.distance(P)
    d_after = pipe.distance(Q)
    past = pipe.entry_distance(P) >= 0.0
    outside = past & (d_before > r)
    assert outside.sum() > 50 and (~outside).sum() > 50
    # untouched: before the plane or already in the free bore
    np.testing.assert_array_equal(Q[~outside], P[~outside])
    # moved: now on the free bore's surface, moved by exactly the distance to it
    np.testing.assert_allclose(d_after[outside], r[outside], atol=1e-12)
    moved = np.linalg.norm(Q - P, axis=1)
    np.testing.assert_allclose(moved[outside], d_before[outside] - r[outside], atol=1e-12)
    # single-point form agrees
    i = int(np.nonzero(outside)[0][0])
    np.testing.assert_array_equal(pipe.project_point(P[i], r[i]), Q[i])
    np.testing.assert_array_equal(
        pipe.project_points(P[:5], 0.05)[0], pipe.project_point(P[0], 0.05)
    )


def test_projection_bad_input():
    pipe = Pipe(CORNER, 0.14)
    with pytest.raises(ValueError, match="free_radii"):
        pipe.project_points(np.zeros((3, 3)), [0.1, 0.1])
    with pytest.raises(ValueError, match="free_radii"):
        pipe.project_points(np.zeros((3, 3)), -0.1)
    with pytest.raises(ValueError, match="p"):
        pipe.project_point([0.0, np.nan, 0.0], 0.1)


# ---------------------------------------------------------------------- arc length
@pytest.mark.parametrize("blend", [0.0, 0.4])
def test_point_at_and_closest_point_round_trip(blend):
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 1.0, 0.3], [1.5, 2.0, -0.5]])
    pipe = Pipe(pts, 0.14, blend_radius=blend)
    for s in np.linspace(0.0, pipe.length, 57):
        p, t = pipe.point_at(s)
        assert np.linalg.norm(t) == pytest.approx(1.0)
        c, s2, t2 = pipe.closest_point(p)
        np.testing.assert_allclose(c, p, atol=1e-12)
        assert s2 == pytest.approx(s, abs=1e-9)
        if blend > 0.0:
            np.testing.assert_allclose(t2, t, atol=1e-9)
        # the smooth curve lies within the chord tolerance of the distance polyline
        assert pipe.distance(p) <= pipe.chord_tolerance * (1 + 1e-9) + 1e-15
    assert pipe.point_at(-1.0)[0] == pytest.approx(pts[0])
    assert pipe.point_at(pipe.length + 1.0)[0] == pytest.approx(pts[-1])


def test_closest_point_of_an_offset_point_is_its_foot():
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6)
    for s in np.linspace(0.1, pipe.length - 0.1, 15):
        p, t = pipe.point_at(s)
        n = np.cross(t, [0.0, 0.0, 1.0])
        c, s2, _ = pipe.closest_point(p + 0.1 * n + 0.05 * np.array([0.0, 0.0, 1.0]))
        np.testing.assert_allclose(c, p, atol=1e-12)
        assert s2 == pytest.approx(s, abs=1e-12)


def test_sharp_length_is_the_polyline_length():
    pipe = Pipe(CORNER, 0.14)
    assert pipe.length == pytest.approx(2.0)
    np.testing.assert_array_equal(pipe.vertices, CORNER)
    p, t = pipe.point_at(1.25)
    np.testing.assert_allclose(p, [1.0, 0.25, 0.0])
    np.testing.assert_allclose(t, [0.0, 1.0, 0.0])


def test_blended_centerline_is_tangent_continuous_and_within_tolerance():
    R = 0.6
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=R)
    # the arc replaces the corner: length = 2 * (1.5 - R) + R * pi / 2
    assert pipe.length == pytest.approx(2 * (1.5 - R) + R * math.pi / 2)
    s = np.linspace(0.0, pipe.length, 4001)
    pts, tans = zip(*(pipe.point_at(x) for x in s), strict=True)
    pts, tans = np.array(pts), np.array(tans)
    # tangent continuity: neighbouring tangents differ by at most the curvature step
    dt = np.linalg.norm(np.diff(tans, axis=0), axis=1)
    assert dt.max() <= (s[1] - s[0]) / R * (1 + 1e-6)
    # the tangent is the derivative of the point
    # (to first order in the step: the curvature jumps where an arc meets a line)
    fd = np.diff(pts, axis=0) / (s[1] - s[0])
    np.testing.assert_allclose(fd, 0.5 * (tans[1:] + tans[:-1]), atol=(s[1] - s[0]) / R)
    # tangent at the arc ends equals the straight segments' directions
    np.testing.assert_allclose(pipe.point_at(1.5 - R - 1e-9)[1], [1, 0, 0], atol=1e-8)
    np.testing.assert_allclose(pipe.point_at(1.5 - R + 1e-9)[1], [1, 0, 0], atol=1e-8)
    # curvature 1 / R on the arc: the curve stays R from the corner arc's centre
    on_arc = (s > 1.5 - R) & (s < 1.5 - R + R * math.pi / 2)
    np.testing.assert_allclose(np.linalg.norm(pts[on_arc] - [1.5 - R, R, 0.0], axis=1), R)
    # the distance polyline: vertices on the arc, chords within the tolerance
    v = pipe.vertices
    np.testing.assert_allclose(v[0], [0, 0, 0], atol=0)
    np.testing.assert_allclose(v[-1], [1.5, 1.5, 0], atol=1e-15)
    mids = 0.5 * (v[1:] + v[:-1])
    sag = np.array([np.linalg.norm(pipe.closest_point(m)[0] - m) for m in mids])
    assert sag.max() <= pipe.chord_tolerance * (1 + 1e-9)
    assert sag.max() >= 0.5 * pipe.chord_tolerance  # and not needlessly fine


def test_blend_meeting_arcs_and_collinear_points():
    # the two corner arcs use up the whole middle segment (tangent 0.5 each)
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0]]
    pipe = Pipe(pts, 0.14, blend_radius=0.5)
    assert np.all(np.linalg.norm(np.diff(pipe.vertices, axis=0), axis=1) > 1e-9)
    assert pipe.length == pytest.approx(0.5 + 0.5 * math.pi / 2 * 2 + 0.5)
    # a collinear interior point needs no arc
    straight = Pipe([[0, 0, 0], [1, 0, 0], [2, 0, 0]], 0.14, blend_radius=0.5)
    assert straight.length == pytest.approx(2.0)


# ---------------------------------------------------------------------- API, bad input
def test_exposed_arrays_are_read_only_and_consistent():
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6)
    for arr in (pipe.vertices, pipe.entry_point, pipe.entry_normal, pipe.directions):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    np.testing.assert_array_equal(pipe.entry_point, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(pipe.entry_normal, [1.0, 0.0, 0.0])
    assert pipe.radius == 0.14 and isinstance(pipe.radius, float)
    d = np.diff(pipe.vertices, axis=0)
    np.testing.assert_allclose(pipe.piece_lengths, np.linalg.norm(d, axis=1))
    np.testing.assert_allclose(pipe.directions * pipe.piece_lengths[:, None], d, atol=1e-15)
    assert pipe.entry_distance([[-0.1, 5.0, 0.0], [0.2, 0.0, 0.0]]) == pytest.approx([-0.1, 0.2])


def test_transformed_pipe_measures_the_same():
    from drake_snake.arm import as_pose_matrix

    c, s = math.cos(0.7), math.sin(0.7)
    X = as_pose_matrix("X", [[c, -s, 0, 0.3], [s, c, 0, -0.2], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    pipe = Pipe(CORNER * 1.5, 0.14, blend_radius=0.6)
    moved = pipe.transformed(X)
    a, b = np.array([1.2, 0.3, 0.05]), np.array([1.4, 0.35, 0.0])
    Xa, Xb = X[:3, :3] @ a + X[:3, 3], X[:3, :3] @ b + X[:3, 3]
    assert moved.segment_distance(Xa, Xb) == pytest.approx(pipe.segment_distance(a, b), abs=1e-12)
    assert moved.length == pytest.approx(pipe.length)
    # moved, not rebuilt: the same as the pipe built from the moved centerline
    rebuilt = Pipe(pipe.centerline @ X[:3, :3].T + X[:3, 3], 0.14, blend_radius=0.6)
    np.testing.assert_allclose(moved.vertices, rebuilt.vertices, atol=1e-12)
    np.testing.assert_allclose(moved.directions, rebuilt.directions, atol=1e-12)
    np.testing.assert_allclose(moved.entry_normal, rebuilt.entry_normal, atol=1e-12)
    np.testing.assert_array_equal(moved.breakpoints, rebuilt.breakpoints)
    for s_ in np.linspace(0.0, pipe.length, 37):
        for u, v in zip(moved.point_at(s_), rebuilt.point_at(s_), strict=True):
            np.testing.assert_allclose(u, v, atol=1e-12)
    kinds, data = moved.primitive_table()
    np.testing.assert_array_equal(kinds, rebuilt.primitive_table()[0])
    np.testing.assert_allclose(data, rebuilt.primitive_table()[1], atol=1e-12)
    # the original is untouched
    np.testing.assert_array_equal(pipe.entry_point, CORNER[0] * 1.5)
    # a transform that is not rigid builds the pipe again from the moved points
    S = np.diag([2.0, 2.0, 2.0, 1.0])
    scaled = Pipe(2.0 * pipe.centerline, 0.14, blend_radius=0.6)
    assert pipe.transformed(S).length == pytest.approx(scaled.length, abs=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"centerline": [[0, 0, 0]]}, "at least 2 points"),
        ({"centerline": np.zeros((0, 3))}, "at least 2 points"),
        ({"centerline": [[0, 0, 0], [1, 0, 0], [1, 0, 0]]}, "points 1 and 2 are repeated"),
        ({"centerline": [[0, 0, 0], [np.nan, 0, 0]]}, "centerline contains NaN"),
        ({"centerline": [[0, 0, 0], [np.inf, 0, 0]]}, "centerline contains NaN or inf"),
        ({"centerline": [[0, 0], [1, 0]]}, r"shape \(k, 3\)"),
        ({"centerline": [[0, 0, 0], [1, 0, 0], [0, 0, 0]]}, "folds back"),
        ({"radius": 0.0}, "radius must be positive"),
        ({"radius": -0.1}, "radius must be positive"),
        ({"radius": np.nan}, "radius must be finite"),
        ({"blend_radius": -0.1}, "blend_radius must be >= 0"),
        ({"blend_radius": 1.01}, "too large for centerline segment 0"),
        ({"chord_tolerance": 0.0}, "chord_tolerance must be positive"),
    ],
)
def test_bad_input_is_a_value_error(kwargs, match):
    args = {"centerline": CORNER, "radius": 0.14, **kwargs}
    with pytest.raises(ValueError, match=match):
        Pipe(**args)


def test_blend_too_large_for_a_middle_segment_is_named():
    pts = [[0, 0, 0], [2, 0, 0], [2, 1, 0], [4, 1, 0]]
    with pytest.raises(ValueError, match="segment 1"):
        Pipe(pts, 0.14, blend_radius=0.6)  # needs 0.6 + 0.6 of a 1 m segment


def test_check_arm_rejects_a_bore_too_narrow():
    arm = SnakeArm.paper()
    Pipe(CORNER, 0.14).check_arm(arm, 0.005)
    with pytest.raises(ValueError, match="too narrow"):
        Pipe(CORNER, 0.0275).check_arm(arm)
    with pytest.raises(ValueError, match="too narrow"):
        Pipe(CORNER, 0.03).check_arm(arm, margin=0.0025)
    with pytest.raises(ValueError, match="margin"):
        Pipe(CORNER, 0.14).check_arm(arm, margin=-1.0)


def test_query_bad_input():
    pipe = Pipe(CORNER, 0.14)
    with pytest.raises(ValueError, match="a"):
        pipe.segment_distance([0, 0], [1, 0, 0])
    with pytest.raises(ValueError, match="b contains NaN"):
        pipe.segment_distance([0, 0, 0], [np.nan, 0, 0])
    with pytest.raises(ValueError, match="radii"):
        pipe.clearance_of_points(np.zeros((3, 3)), [0.01, 0.01, 0.01])
    with pytest.raises(ValueError, match="P needs at least 2"):
        pipe.clearance_of_points(np.zeros((1, 3)), 0.01)
    with pytest.raises(ValueError, match="s must be finite"):
        pipe.point_at(np.nan)
