"""Independent oracles for every figure the solver reports.

Forward kinematics, orientation errors, pipe and obstacle clearances are recomputed
here by code written for the test (rotations about world axes by Rodrigues' formula,
angles from chord lengths, distances by dense sampling), never by the functions that
produced the figures. The limits are checked on the method's own q (``IkResult.q_raw``),
before the final clip that makes every returned q lie within them.
"""

import math

import numpy as np
import pytest

from drake_snake import SnakeArm, Status, solve
from drake_snake.bench.sets import random_set
from drake_snake.pipe import Pipe
from drake_snake.solvers import Obstacles

METHODS = ("scfabrik", "fabrik", "improved", "two_layer", "dls")


# ---------------------------------------------------------------------- the oracles
def _rodrigues(axis, angle):
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def chain(arm, q):
    """Joint points (n+1, 3) and tool rotation in B, from the kinematics contract alone:
    each module turns by its yaw about the current z axis, then by its pitch about the
    (new) y axis, then advances its link length along the (new) x axis. The turns are
    applied as world-axis rotations on the left (Rodrigues), not as local products."""
    R = np.eye(3)
    p = np.zeros(3)
    points = [p.copy()]
    for k in range(arm.n_modules):
        R = _rodrigues(R[:, 2], q[2 * k]) @ R
        R = _rodrigues(R[:, 1], q[2 * k + 1]) @ R
        p = p + arm.link_lengths[k] * R[:, 0]
        points.append(p.copy())
    return np.array(points), R


def angle_between_vectors(u, v):
    """Angle from the chord lengths |u - v| = 2 sin(a/2), |u + v| = 2 cos(a/2)."""
    return 2.0 * math.atan2(np.linalg.norm(u - v), np.linalg.norm(u + v))


def rotation_angle(Ra, Rb):
    """Angle of Ra^T Rb from the Frobenius chords: |Ra - Rb|^2 = 8 sin^2(a/2) and
    |Ra + Rb|^2 = 4 + 8 cos^2(a/2)."""
    d = np.linalg.norm(Ra - Rb)
    c2 = max(np.linalg.norm(Ra + Rb) ** 2 - 4.0, 0.0)
    return 2.0 * math.atan2(d / math.sqrt(8.0), math.sqrt(c2 / 8.0))


def task_errors(arm, q, X_target, mode):
    P, R = chain(arm, q)
    pos = float(np.linalg.norm(P[-1] - X_target[:3, 3]))
    if mode == "position":
        return pos, 0.0
    if mode == "pointing":
        return pos, angle_between_vectors(R[:, 0], X_target[:3, 0])
    return pos, rotation_angle(R, X_target[:3, :3])


def sample_links(P, count=1201):
    """count points along every link (n, count, 3)."""
    t = np.linspace(0.0, 1.0, count)[None, :, None]
    return P[:-1, None, :] + t * (P[1:, None, :] - P[:-1, None, :])


def polyline_distance(X, verts):
    """Distance of points X (..., 3) to the polyline verts, by projection on each piece."""
    best = np.full(X.shape[:-1], np.inf)
    for a, b in zip(verts[:-1], verts[1:], strict=True):
        ab = b - a
        t = np.clip(((X - a) @ ab) / (ab @ ab), 0.0, 1.0)
        d = np.linalg.norm(X - (a + t[..., None] * ab), axis=-1)
        best = np.minimum(best, d)
    return best


def sampled_pipe_clearance(P, radii, verts, bore, count=1201):
    """Per link: bore - link radius - the largest sampled distance to the centerline of
    its part past the entry plane (the plane through verts[0] normal to the first
    piece); +inf for a link entirely before the plane. Returns (per_link, step) where
    step bounds the sampling error (half the sample spacing)."""
    X = sample_links(P, count)
    normal = (verts[1] - verts[0]) / np.linalg.norm(verts[1] - verts[0])
    inside = (X - verts[0]) @ normal >= 0.0
    d = np.where(inside, polyline_distance(X, verts), -np.inf)
    per_link = bore - radii - np.max(d, axis=1)
    step = 0.5 * np.max(np.linalg.norm(np.diff(P, axis=0), axis=1)) / (count - 1)
    return per_link, step


def sampled_half_space_clearance(P, radii, points, normals, links):
    """Per link: min over the rows binding it of the signed distance of its sampled
    points to the plane, minus the link radius."""
    X = sample_links(P, 201)
    out = np.full(P.shape[0] - 1, np.inf)
    for p, n, link in zip(points, normals, links, strict=True):
        n = n / np.linalg.norm(n)
        h = np.min((X - p) @ n, axis=1) - radii
        binds = np.arange(out.size) == link if link >= 0 else np.ones(out.size, bool)
        out = np.where(binds, np.minimum(out, h), out)
    return out


# ---------------------------------------------------------------------- FK
def test_fk_equals_the_independent_chain(sample_arms, rng):
    for name, arm in sample_arms.items():
        for scale in (1.0, 3.0):  # within the limits and well beyond them
            for _ in range(20):
                q = scale * rng.uniform(arm.q_lower, arm.q_upper)
                P, R = chain(arm, q)
                X = arm.fk(q)
                np.testing.assert_allclose(X[:3, 3], P[-1], atol=1e-12, err_msg=name)
                np.testing.assert_allclose(X[:3, :3], R, atol=1e-12, err_msg=name)
                np.testing.assert_allclose(arm.joint_points(q), P, atol=1e-12, err_msg=name)


def test_link_frames_point_each_link_along_its_x_axis(sample_arms, rng):
    arm = sample_arms["three"]
    q = rng.uniform(arm.q_lower, arm.q_upper)
    P, _ = chain(arm, q)
    frames = arm.link_frames(q)
    for k in range(arm.n_modules):
        d = (P[k + 1] - P[k]) / arm.link_lengths[k]
        np.testing.assert_allclose(frames[k][:3, 0], d, atol=1e-12)


def test_angles_from_points_inverts_the_independent_chain(sample_arms, rng):
    for arm in sample_arms.values():
        q = rng.uniform(arm.q_lower, arm.q_upper)
        P, _ = chain(arm, q)
        np.testing.assert_allclose(arm.angles_from_points(P), q, atol=1e-9)


def test_error_oracles_agree_on_known_rotations():
    # the oracles themselves, on angles known in closed form
    for a in (0.0, 1e-7, 0.3, 2.0, math.pi - 1e-6):
        R = _rodrigues([1.0, 2.0, -0.5], a)
        assert rotation_angle(np.eye(3), R) == pytest.approx(a, abs=1e-9)
        assert angle_between_vectors(np.array([1.0, 0, 0]), R[:, 0]) <= a + 1e-12


# ---------------------------------------------------------------------- reported errors
@pytest.fixture(scope="module")
def limited_arm():
    """Per-joint, asymmetric limits (no two joints alike, yaw and pitch different)."""
    k = np.arange(8)
    lo = -np.radians(30.0 + 3.0 * k) * np.where(k % 2 == 0, 1.0, 0.6)
    hi = np.radians(25.0 + 2.0 * k) * np.where(k % 2 == 0, 0.7, 1.2)
    return SnakeArm(4, [0.3, 0.25, 0.2, 0.15], 0.02, lo, hi)


def _targets(arm, count, seed):
    """Reachable targets (FK within the limits) and some beyond the limits."""
    wide = SnakeArm(arm.n_modules, arm.link_lengths, 0.02, 2.0 * arm.q_lower, 2.0 * arm.q_upper)
    return random_set(arm, count, seed) + random_set(arm, count, seed + 1, sample_arm=wide)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_reported_errors_status_and_limits_by_independent_measures(limited_arm, method, mode):
    arm = limited_arm
    tol_p, tol_o = 1e-5, math.radians(0.01)
    for X in _targets(arm, 6, seed=31):
        res = solve(arm, X, mode=mode, method=method)
        pos, ori = task_errors(arm, res.q, X, mode)
        assert res.position_error == pytest.approx(pos, abs=1e-11)
        assert res.orientation_error == pytest.approx(ori, abs=1e-9)
        # the method's own answer respects the limits (not only the clipped one)
        assert np.all(res.q_raw >= arm.q_lower - 1e-9), (method, res.q_raw)
        assert np.all(res.q_raw <= arm.q_upper + 1e-9), (method, res.q_raw)
        np.testing.assert_array_equal(res.q, np.clip(res.q_raw, arm.q_lower, arm.q_upper))
        met = pos <= tol_p and ori <= tol_o
        assert (res.status is Status.CONVERGED) == met, (method, pos, ori, res.status)
        if not met:
            far = np.linalg.norm(X[:3, 3]) > arm.length
            assert res.status is (Status.UNREACHABLE if far else Status.MAX_ITERATIONS)


@pytest.mark.parametrize("method", METHODS)
def test_every_method_keeps_its_own_q_within_tight_asymmetric_limits(method):
    """Tight limits that the targets ask to exceed: the methods' raw answers stay inside."""
    arm = SnakeArm(6, 0.2, 0.02, np.radians([-5.0, -30.0]), np.radians([35.0, 8.0]))
    wide = SnakeArm(6, 0.2, 0.02, -1.0, 1.0)
    for X in random_set(arm, 4, 70, sample_arm=wide):
        for mode in ("position", "pose"):
            res = solve(arm, X, mode=mode, method=method)
            assert np.all(res.q_raw >= arm.q_lower - 1e-9), (mode, res.q_raw - arm.q_lower)
            assert np.all(res.q_raw <= arm.q_upper + 1e-9), (mode, arm.q_upper - res.q_raw)


# ---------------------------------------------------------------------- clearances
def _pipes():
    return {
        "bend": Pipe([[0.1, 0.0, 0.0], [0.9, 0.0, 0.0], [1.2, 0.6, 0.0]], 0.14),
        "s_bend": Pipe([[0.2, 0.0, 0.0], [0.7, 0.0, 0.0], [1.0, 0.0, 0.25], [1.6, 0.0, 0.3]], 0.15),
        "blended": Pipe([[0.0, 0.0, 0.0], [0.8, 0.0, 0.0], [1.3, 0.5, 0.2]], 0.14, 0.5),
    }


@pytest.mark.parametrize("name", ["bend", "s_bend", "blended"])
def test_pipe_clearance_equals_dense_sampling(name, rng):
    pipe = _pipes()[name]
    arm = SnakeArm(8, 0.2, np.linspace(0.03, 0.018, 8), -0.6, 0.6)
    verts = np.array(pipe.vertices)
    qs = [rng.uniform(-0.4, 0.4, arm.nq) for _ in range(6)]
    # and configurations the solver finds inside (they sit close to the wall)
    for s in (0.9, 1.1, 1.3, 1.4):
        c, t = pipe.point_at(s)
        X = np.eye(4)
        X[:3, 3] = c
        res = solve(arm, X, mode="position", pipe=pipe, clearance_margin=0.003)
        qs.append(res.q)
        P, _ = chain(arm, res.q)
        per_link, step = sampled_pipe_clearance(P, arm.link_radii, verts, pipe.radius)
        # the reported clearance is the exact minimum: never above the sampled one, and
        # below it by at most the sampling error
        assert res.clearance <= np.min(per_link) + 1e-12
        assert res.clearance >= np.min(per_link) - step - 1e-12
        if res.status is Status.CONVERGED:
            assert np.min(per_link) >= 0.003 - 1e-9
        if s >= 1.3 and name != "blended":
            # deep in: the slack is small, the tapered arm fits with its margin
            assert res.success, (name, s, res.status)
    for q in qs:
        P, _ = chain(arm, q)
        per_link, step = sampled_pipe_clearance(P, arm.link_radii, verts, pipe.radius)
        got, lowest = pipe.clearance(arm, q)
        finite = np.isfinite(per_link)
        np.testing.assert_array_equal(np.isfinite(got), finite)
        assert np.all(got[finite] <= per_link[finite] + 1e-12)
        assert np.all(got[finite] >= per_link[finite] - step - 1e-12)
        assert lowest == pytest.approx(np.min(got))


def test_obstacle_clearance_equals_an_independent_distance(rng):
    arm = SnakeArm(6, 0.2, np.linspace(0.03, 0.02, 6), -0.5, 0.5)
    points = np.array([[0.6, 0.25, 0.0], [0.9, -0.3, 0.1], [0.5, 0.0, -0.2]])
    normals = np.array([[0.0, -1.0, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 2.0]])  # not unit
    for links in (None, [2, -1, 4]):
        obs = Obstacles(points, normals, None if links is None else np.array(links))
        link_rows = [-1, -1, -1] if links is None else links
        for X in random_set(arm, 4, 12):
            res = solve(arm, X, method="dls", obstacles=obs)
            P, _ = chain(arm, res.q)
            ref = sampled_half_space_clearance(P, arm.link_radii, points, normals, link_rows)
            assert res.clearance == pytest.approx(np.min(ref), abs=1e-12)
            np.testing.assert_allclose(obs.signed_distances(P, arm.link_radii), ref, atol=1e-12)
            met = res.position_error <= 1e-5 and res.orientation_error <= math.radians(0.01)
            if met:
                clear = np.min(ref) >= -1e-9
                assert res.status is (Status.CONVERGED if clear else Status.OBSTRUCTED)


#: the obstacle family: helix-like targets (FK of q = [a, b] per module), one wall
#: through the free answer's bulge at a fraction of its height, margins 2-6 mm
OBSTACLE_FAMILY = 40
#: the share of the family each mode must solve clear (measured 40/40 in position and
#: 39/40 in pose, the same with numpy's OpenBLAS on its Haswell, Sandy Bridge and
#: Prescott kernels; 36/40 in both before a solve with obstacles spent its iterations
#: left on other starts, solvers/obstacle_retry.py). Single cases flipped with the last
#: bit of the plane (one did with the BLAS kernel numpy picks for an AMD EPYC), so the
#: test asserts a rate over the family.
OBSTACLE_FAMILY_SOLVED = {"pose": 0.925, "position": 0.95}


def obstacle_family(arm, mode, count=OBSTACLE_FAMILY, seed=3):
    """(target, plane point, plane normal, margin) per case of the family."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        a, b = rng.uniform(0.1, 0.4), rng.uniform(-0.4, 0.4)
        frac, margin = rng.uniform(0.4, 0.8), rng.uniform(0.002, 0.006)
        X = arm.fk(np.tile([a, b], arm.n_modules))
        P0, _ = chain(arm, solve(arm, X, mode=mode).q)
        chord = P0[-1] / np.linalg.norm(P0[-1])
        side = P0 - np.outer(P0 @ chord, chord)
        k = int(np.argmax(np.linalg.norm(side, axis=1)))
        d = side[k] / np.linalg.norm(side[k])
        assert (
            np.min(
                sampled_half_space_clearance(
                    P0, arm.link_radii, [frac * side[k] @ d * d], [-d], [-1]
                )
            )
            < 0
        )
        yield X, frac * float(side[k] @ d) * d, -d, margin


@pytest.mark.parametrize("mode", ["position", "pose"])
def test_scfabrik_clearance_with_obstacles_is_the_independent_one(mode):
    """A wall through the free solution's bulge, base and tip well clear of it: on every
    case of the family the reported clearance is the independent one, every converged
    answer is clear by it, and most of the family is solved."""
    arm = SnakeArm.paper()
    solved = 0
    for X, point, normal, margin in obstacle_family(arm, mode):
        points, normals = np.array([point]), np.array([normal])
        res = solve(
            arm, X, mode=mode, obstacles=Obstacles(points, normals), clearance_margin=margin
        )
        P, _ = chain(arm, res.q)
        ref = sampled_half_space_clearance(P, arm.link_radii, points, normals, [-1])
        assert res.clearance == pytest.approx(np.min(ref), abs=1e-12)
        if res.success:
            assert np.min(ref) >= margin - 1e-9
            solved += 1
    assert solved >= OBSTACLE_FAMILY_SOLVED[mode] * OBSTACLE_FAMILY, solved


@pytest.mark.parametrize("depth, roll_deg", [(1.9, 0.0), (1.9, 20.0), (1.8, 0.0)])
def test_alternating_link_radii_wind_clear_of_the_wall(depth, roll_deg):
    """Thick (6 cm) and thin (2 cm) links alternate, so every joint is shared by one of
    each; the slack of a tool held 1.8-1.9 m deep winds the arm against the bore, where
    the thick link's end, not the thin one's, must keep the margin (measured: the joints
    sit 78 mm off the axis, 0.14 - 0.06 - 0.002 m)."""
    pipe = Pipe([[0.0, 0.0, 0.0], [2.5, 0.0, 0.0]], 0.14)
    radii = np.where(np.arange(10) % 2 == 0, 0.06, 0.02)
    arm = SnakeArm(10, 0.2, radii, -math.radians(45.0), math.radians(45.0))
    X = np.eye(4)
    X[:3, :3] = _rodrigues([1.0, 0.0, 0.0], math.radians(roll_deg))
    X[:3, 3] = [depth, 0.0, 0.0]
    res = solve(arm, X, pipe=pipe, clearance_margin=0.002)
    assert res.success, res.status
    P, _ = chain(arm, res.q)
    per_link, step = sampled_pipe_clearance(P, radii, np.array(pipe.vertices), pipe.radius)
    assert np.min(per_link) >= 0.002 - 1e-9
    # the case is tight: some joint sits at the thick links' limit (or the 1 mm inside
    # it where the Eq. 6 descent holds the check points)
    assert np.max(np.hypot(P[:, 1], P[:, 2])) > 0.14 - 0.06 - 0.002 - 1e-3 - 1e-6
