"""The pipe gauntlet: generator, certified set, independent clearance, and Alg. 4's
guarantees (bounded joint steps, honest statuses, clear q) on a few of its pipes."""

import math

import numpy as np
import pytest

from drake_snake import SnakeArm, track
from drake_snake.gauntlet import (
    CERTIFIED_PATH,
    FAMILIES,
    dense_clearance,
    generate,
    laid_along,
    load_certified,
)
from drake_snake.solvers import orientation_error
from drake_snake.tracking import MAX_JOINT_STEP

TOL_P, TOL_R = 1e-5, math.radians(0.01)


@pytest.fixture(scope="module")
def arm():
    return SnakeArm.paper()


def test_generator_is_deterministic_and_in_range():
    a, b = generate(10, seed=7), generate(10, seed=7)
    c = generate(10, seed=8)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.centerline, y.centerline)
        assert np.array_equal(x.s, y.s) and np.array_equal(x.roll, y.roll)
    assert not np.allclose(a[0].centerline, c[0].centerline)
    assert [g.family for g in a] == [FAMILIES[i % len(FAMILIES)] for i in range(10)]
    for g in a:
        assert 0.08 <= g.radius <= 0.16
        d = np.linalg.norm(g.centerline[0])
        assert 0.2 <= d <= 1.2
        if g.family not in ("straight_roll", "helix"):
            assert 0.3 <= g.blend_radius <= 1.0
        X = g.targets()
        assert X.shape == (len(g.s), 4, 4)
        # waypoints on the centerline, x along its tangent, about 5 mm apart
        pipe = g.pipe()
        assert np.all(pipe.distance(X[:, :3, 3]) < 2e-4)
        steps = np.linalg.norm(np.diff(X[:, :3, 3], axis=0), axis=1)
        assert np.all(steps < 0.0101)


def test_generate_rejects_bad_count():
    with pytest.raises(ValueError, match="count"):
        generate(0)


def test_dense_clearance_agrees_with_exact(arm):
    g = generate(3)[0]
    pipe = g.pipe()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-0.3, 0.3, arm.nq)
        exact = pipe.clearance(arm, q)[1]
        dense = dense_clearance(arm, pipe, q, samples=400)
        # sampling can only miss the worst point: dense >= exact, and close to it
        assert dense >= exact - 1e-9
        assert dense - exact < 2e-3


def test_certified_set_matches_generator_and_is_feasible(arm, certified):
    assert len(certified["pipes"]) >= 100 and certified["done"].any()
    margin = certified["margin"]
    n_checked = 0
    for i in range(0, len(certified["pipes"]), 5):
        g = certified["pipes"][i]
        pipe = g.pipe()
        X = g.targets(pipe)
        for mode in ("pose", "pointing"):
            feas = certified[mode]["feasible"][i]
            Q = certified[mode]["q_minvar"][i]
            assert feas.shape == (len(g.s),)
            assert np.all(np.isnan(Q[~feas]))
            for j in np.nonzero(feas)[0][:2]:
                T = arm.fk(Q[j])
                assert np.linalg.norm(T[:3, 3] - X[j, :3, 3]) <= TOL_P
                assert orientation_error(mode, T[:3, :3], X[j, :3, :3]) <= TOL_R
                assert dense_clearance(arm, pipe, Q[j]) >= margin
                n_checked += 1
    assert n_checked > 10


def test_generate_keeps_its_prefix_when_count_grows(certified):
    """The pipes are drawn from one rng in sequence: the first ones do not depend on
    ``count`` (so the certified set can be extended without changing its pipes)."""
    few = generate(5, seed=certified["seed"])
    more = generate(7, seed=certified["seed"])
    for a, b, c in zip(few, more, certified["pipes"], strict=False):
        for other in (b, c):
            assert a.name == other.name and a.radius == other.radius
            assert np.array_equal(a.centerline, other.centerline)
            assert np.array_equal(a.s, other.s) and np.array_equal(a.roll, other.roll)


def test_certified_set_is_complete_and_every_q_rechecks(arm, certified):
    """At least 100 pipes with certified waypoints in each mode, and every certified
    configuration meets its target (arm FK) clear of the bore by dense sampling."""
    margin = certified["margin"]
    assert certified["done"].all()
    for mode in ("pose", "pointing"):
        feas = certified[mode]["feasible"]
        assert sum(f.any() for f in feas) >= 100, mode
        bad = []
        for i, g in enumerate(certified["pipes"]):
            if not feas[i].any():
                continue
            pipe = g.pipe()
            X = g.targets(pipe)
            Q = certified[mode]["q_minvar"][i]
            assert np.all(np.isnan(Q[~feas[i]])) and np.all(np.isfinite(Q[feas[i]]))
            for j in np.nonzero(feas[i])[0]:
                T = arm.fk(Q[j])
                if not (
                    np.linalg.norm(T[:3, 3] - X[j, :3, 3]) <= TOL_P
                    and orientation_error(mode, T[:3, :3], X[j, :3, :3]) <= TOL_R
                    and np.all(Q[j] >= arm.q_lower) and np.all(Q[j] <= arm.q_upper)
                    and dense_clearance(arm, pipe, Q[j], samples=16) >= margin
                ):  # fmt: skip
                    bad.append((g.name, mode, int(j)))
        assert not bad


def _certifier_module():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "gauntlet_certify.py"
    spec = importlib.util.spec_from_file_location("gauntlet_certify", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_certifier_bore_constraint_gradient_and_one_waypoint(arm):
    """The certifier's bore constraint (sampled link points and the entry-plane
    crossing) has the gradient of its values (central differences), and its
    feasibility solve certifies a waypoint that the independent measures confirm."""
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    gc = _certifier_module()
    cert = gc.Certifier(arm)
    g = generate(3)[2]
    pipe = g.pipe()
    laid = laid_along(arm, pipe)
    fn = cert.bore_constraint(pipe, 0.05)
    rng = np.random.default_rng(3)
    crossed = 0
    for _ in range(3):
        q = cert.to_plant(laid) + rng.normal(0.0, 0.02, arm.nq)
        G = ExtractGradient(fn(InitializeAutoDiff(q)))
        eps = 1e-7
        E = np.eye(arm.nq)
        Gn = np.column_stack([(fn(q + eps * E[k]) - fn(q - eps * E[k])) / (2 * eps)
                              for k in range(arm.nq)])  # fmt: skip
        assert np.allclose(G, Gn, atol=1e-6)
        crossed += fn(q)[-1] > -1.0  # a link crosses the entry plane
    assert crossed == 3
    X = g.targets(pipe)[0]
    q = cert.feasible(pipe, X, "pose", laid, gc.MARGIN)
    assert q is not None
    T = arm.fk(q)
    assert np.linalg.norm(T[:3, 3] - X[:3, 3]) <= TOL_P
    assert orientation_error("pose", T[:3, :3], X[:3, :3]) <= TOL_R
    assert dense_clearance(arm, pipe, q, samples=400) >= gc.MARGIN


def test_certified_data_mismatch_is_a_value_error(tmp_path, certified):
    with np.load(CERTIFIED_PATH) as z:
        data = {k: z[k] for k in z.files}
    data["centerlines"] = data["centerlines"] + 1e-3
    bad = tmp_path / "bad.npz"
    np.savez(bad, **data)
    with pytest.raises(ValueError, match="does not match"):
        load_certified(bad)


@pytest.mark.parametrize("mode", ["pose", "pointing"])
def test_track_guarantees_on_gauntlet_pipes(arm, certified, mode):
    margin = certified["margin"]
    ran = 0
    for i in (0, 2, 3):
        g = certified["pipes"][i]
        feas = certified[mode]["feasible"][i]
        if not feas.any():
            continue
        pipe = g.pipe()
        X = g.targets(pipe)[feas]
        res = track(arm, X, mode=mode, pipe=pipe, clearance_margin=margin)
        ran += 1
        assert len(res.results) == len(X) and len(res.events) == len(X)
        P = res.path
        assert P.shape[1] == arm.nq and res.path_index[-1] == len(P) - 1
        for k, r in enumerate(res.results):
            assert np.array_equal(P[res.path_index[k]], r.q)
        # bounded steps along the dense path (off-path moves are bounded too)
        assert np.max(np.abs(np.diff(P, axis=0))) <= MAX_JOINT_STEP + 1e-12
        for k, (r, x) in enumerate(zip(res.results, X, strict=True)):
            T = arm.fk(r.q)
            met = (
                np.linalg.norm(T[:3, 3] - x[:3, 3]) <= TOL_P
                and orientation_error(mode, T[:3, :3], x[:3, :3]) <= TOL_R
            )
            clear = dense_clearance(arm, pipe, r.q) >= margin - 1e-6
            # honest statuses: converged exactly when the target is met clear
            assert r.success == (met and clear), (i, k, r.status)
            if res.tracked[k]:
                assert r.success
        # every intermediate configuration of the dense path is clear
        between = np.setdiff1d(np.arange(len(P)), res.path_index)
        for j in between:
            assert dense_clearance(arm, pipe, P[j]) >= margin - 1e-6
    assert ran


@pytest.mark.parametrize("mode", ["pose", "pointing"])
def test_cold_starts_are_clear_wherever_the_certifier_found_one(arm, certified, mode):
    """§3.2 start in the pipe: the first certified waypoint of every certified pipe,
    solved cold with the 5 mm margin, converges clear by dense sampling."""
    from drake_snake import solve

    bad = []
    for i, gp in enumerate(certified["pipes"]):
        feas = certified[mode]["feasible"][i]
        if not certified["done"][i] or not feas.any():
            continue
        pipe = gp.pipe()
        X = gp.targets(pipe)[feas][0]
        r = solve(arm, X, mode=mode, pipe=pipe, clearance_margin=0.005)
        if not (r.success and dense_clearance(arm, pipe, r.q) >= 0.005 - 1e-6):
            bad.append((gp.name, r.status.value))
    assert not bad


@pytest.mark.parametrize(("mode", "index"), [("pose", 1), ("pointing", 1), ("pointing", 19)])
def test_pipes_where_the_arm_wedged_are_tracked(arm, certified, mode, index):
    """Gauntlet pipes on which the arm used to ride the wall and stall (the refinement's
    step into the wall refused, the link at the entry plane unchecked): an S-bend in
    both modes (8 and 6 of 12 waypoints before) and the straight pipe with the roll
    sweep in pointing mode (5 of 12). Every certified waypoint is now tracked along
    the path, clear by dense sampling, with bounded steps on the dense path."""
    g = certified["pipes"][index]
    feas = certified[mode]["feasible"][index]
    pipe = g.pipe()
    X = g.targets(pipe)[feas]
    res = track(arm, X, mode=mode, pipe=pipe, clearance_margin=certified["margin"])
    assert all(res.tracked), res.events
    assert np.max(np.abs(np.diff(res.path, axis=0))) <= MAX_JOINT_STEP + 1e-12
    for q in res.path:
        assert dense_clearance(arm, pipe, q) >= certified["margin"] - 1e-6
    for r, x in zip(res.results, X, strict=True):
        T = arm.fk(r.q)
        assert np.linalg.norm(T[:3, 3] - x[:3, 3]) <= TOL_P
        assert orientation_error(mode, T[:3, :3], x[:3, :3]) <= TOL_R
