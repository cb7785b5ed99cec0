"""The pipe gauntlet on a general serial chain (§4.2, Alg. 4): the alternating-axis
snake of the paper arm's length (models/corpus/alternating_snake_20.urdf) on pipes
generated and certified for it by an independent Drake IK on its own plant, tracked
by SCFABRIK and judged by dense sampling of its body against the centerline."""

import math

import numpy as np
import pytest

from drake_snake import track
from drake_snake.chain import SerialChain
from drake_snake.gauntlet import (
    FAMILIES,
    certified_path,
    corpus_chain,
    corpus_plant,
    dense_clearance,
    fit_points,
    generate,
    laid_along,
    load_certified,
)
from drake_snake.solvers import orientation_error

MODEL = "alternating_snake_20.urdf"
MARGIN = 0.005
TOL_P, TOL_R = 1e-5, math.radians(0.01)
#: the subset tracked here: the first certified pipes of each mode (families in turn)
TRACKED_PIPES = {"pose": 10, "pointing": 5}


@pytest.fixture(scope="module")
def chain_certified():
    return load_certified(model=MODEL)


@pytest.fixture(scope="module")
def plant_fk():
    """The tool pose X_WT by the model's own MultibodyPlant (root welded at the origin)."""
    plant, _, instance = corpus_plant(MODEL)
    context = plant.CreateDefaultContext()
    tool = plant.GetFrameByName("tool", instance)
    chain = corpus_chain(MODEL)
    starts = [plant.GetJointByName(n, instance).position_start() for n in chain.joint_names]

    def fk(q):
        x = np.zeros(plant.num_positions())
        x[starts] = q
        plant.SetPositions(context, x)
        return plant.CalcRelativeTransform(context, plant.world_frame(), tool).GetAsMatrix4()

    return fk


def test_the_chain_is_the_paper_arms_length():
    chain = corpus_chain(MODEL)
    assert isinstance(chain, SerialChain) and chain.nq == 20
    np.testing.assert_allclose(chain.segment_lengths, 0.1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(chain.link_radii, 0.0275)
    np.testing.assert_allclose(chain.q_upper, math.pi / 4)
    assert chain.length == pytest.approx(2.0, abs=1e-12)


def test_generate_for_the_chain_keeps_the_pipes_and_lays_the_chain_along_them():
    chain = corpus_chain(MODEL)
    mine, paper = generate(5, arm=chain), generate(5)
    assert [g.family for g in mine] == list(FAMILIES)
    for g, h in zip(mine, paper, strict=True):
        # one arm length (the chain's to round-off), one set of pipes; the paths are
        # the chain's own
        np.testing.assert_allclose(g.centerline, h.centerline, rtol=0, atol=1e-12)
        assert not np.allclose(g.roll, h.roll)
        pipe = g.pipe()
        q = laid_along(chain, pipe)
        assert chain.within_limits(q)
        # the laid-along chain is in the bore, and its tip is where the path ends
        assert dense_clearance(chain, pipe, q) > 0.0
        s_tip = pipe.closest_point(chain.fk(q)[:3, 3])[1]
        assert max(g.s[0], g.s[-1]) <= s_tip + 1e-9


def test_fit_points_reproduces_a_reachable_polyline():
    chain = corpus_chain(MODEL)
    q = np.random.default_rng(4).uniform(-0.5, 0.5, chain.nq)
    q_fit = fit_points(chain, chain.joint_points(q))
    np.testing.assert_allclose(chain.joint_points(q_fit), chain.joint_points(q), atol=1e-7)
    with pytest.raises(ValueError, match="P must be"):
        fit_points(chain, np.zeros((3, 3)))


def test_generate_refuses_a_chain_with_a_feed():
    chain = corpus_chain(MODEL).with_feed_range((0.0, 1.0))
    with pytest.raises(ValueError, match="feed"):
        generate(1, arm=chain)


def test_dense_clearance_of_the_chain_agrees_with_the_exact_measure():
    chain = corpus_chain(MODEL)
    g = generate(1, arm=chain)[0]
    pipe = g.pipe()
    rng = np.random.default_rng(5)
    q_laid = laid_along(chain, pipe)
    for _ in range(20):
        q = chain.clip(q_laid + rng.uniform(-0.1, 0.1, chain.nq))
        exact = pipe.clearance(chain, q)[1]
        dense = dense_clearance(chain, pipe, q, samples=400)
        assert dense >= exact - 1e-9
        assert dense - exact < 2e-3


def test_the_certified_set_is_the_chains_and_every_answer_checks(chain_certified, plant_fk):
    cert = chain_certified
    assert cert["model"] == MODEL and isinstance(cert["arm"], SerialChain)
    assert cert["margin"] == MARGIN and cert["done"].sum() >= 20
    chain = cert["arm"]
    checked = 0
    for i in np.nonzero(cert["done"])[0][::7]:
        g = cert["pipes"][i]
        pipe = g.pipe()
        X = g.targets(pipe)
        for mode in ("pose", "pointing"):
            feas = cert[mode]["feasible"][i]
            Q = cert[mode]["q_minvar"][i]
            for j in np.nonzero(feas)[0]:
                assert chain.within_limits(Q[j])
                T = plant_fk(Q[j])  # the plant's FK, not the chain's
                assert np.linalg.norm(T[:3, 3] - X[j, :3, 3]) <= TOL_P
                assert orientation_error(mode, T[:3, :3], X[j, :3, :3]) <= TOL_R
                assert dense_clearance(chain, pipe, Q[j]) >= MARGIN
                checked += 1
    assert checked >= 100


def test_load_certified_refuses_another_models_file(tmp_path):
    with pytest.raises(ValueError, match="model"):
        load_certified(certified_path(MODEL), model="alternating_snake_16.urdf")
    with pytest.raises(ValueError, match="model"):
        load_certified(model="alternating_snake_16.urdf.missing")
    # a file whose stored paths are not the generator's
    with np.load(certified_path(MODEL), allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    data["roll"] = data["roll"] + 0.01
    bad = tmp_path / "bad.npz"
    np.savez(bad, **data)
    with pytest.raises(ValueError, match="does not match"):
        load_certified(bad)


@pytest.mark.parametrize("mode", ["pose", "pointing"])
def test_scfabrik_tracks_the_chain_gauntlet_clear_with_small_steps(chain_certified, plant_fk, mode):
    """>= 99 % of the certified waypoints of the first pipes tracked and clear by the
    margin (dense sampling), every joint step of the dense path <= 3 deg, no
    configuration in the wall, each tracked waypoint confirmed by the plant's FK."""
    cert = chain_certified
    chain = cert["arm"]
    idx = [i for i in np.nonzero(cert["done"])[0] if np.any(cert[mode]["feasible"][i])]
    idx = idx[: TRACKED_PIPES[mode]]
    assert len(idx) == TRACKED_PIPES[mode]
    n = ok = 0
    for i in idx:
        g = cert["pipes"][i]
        pipe = g.pipe()
        X = g.targets(pipe)[cert[mode]["feasible"][i]]
        res = track(chain, X, mode=mode, pipe=pipe, clearance_margin=MARGIN)
        path = np.asarray(res.path)
        assert np.all(np.abs(np.diff(path, axis=0)) <= math.radians(3.0) + 1e-9), g.name
        assert all(chain.within_limits(q) for q in path)
        assert min(dense_clearance(chain, pipe, q) for q in path) >= 0.0, g.name
        for k, (r, tracked) in enumerate(zip(res.results, res.tracked, strict=True)):
            n += 1
            if not tracked:
                continue
            T = plant_fk(r.q)
            assert np.linalg.norm(T[:3, 3] - X[k, :3, 3]) <= TOL_P, g.name
            assert orientation_error(mode, T[:3, :3], X[k, :3, :3]) <= TOL_R + 1e-12, g.name
            ok += dense_clearance(chain, pipe, r.q) >= MARGIN - 1e-9
    assert ok >= 0.99 * n, (mode, ok, n)


def test_bench_pipes_runs_the_chains_gauntlet(chain_certified, tmp_path):
    """``drake-snake bench --pipes --quick --model``: SCFABRIK only (the baselines serve
    the paper arm), rows labelled with the model, the figures by dense sampling, the
    worst-case plot drawn for the chain."""
    from drake_snake.bench.command import build_parser, main, run_pipes
    from drake_snake.bench.plots import draw_plots
    from drake_snake.progress import Progress

    a = build_parser().parse_args(["--pipes", "--model", MODEL])
    assert a.model == MODEL
    with pytest.raises(ValueError, match="--model goes with --pipes"):
        main(["--model", MODEL])
    bench = run_pipes(True, ("scfabrik", "fabrik"), Progress("t", enabled=False),
                      certified=chain_certified, count=2)  # fmt: skip
    rows = bench.rows["gauntlet"]
    assert {(r["method"], r["mode"]) for r in rows} == {
        ("scfabrik", "pose"),
        ("scfabrik", "pointing"),
    }
    assert all(r["arm"] == MODEL and r["pipes"] == 2 for r in rows)
    assert all(r["var_ratio_median"] is None for r in rows)  # the set is not polished
    for r in rows:
        assert r["ok_frac"] >= 0.99 and r["max_step_deg"] <= 3.0 + 1e-7 and r["contacts"] == 0
    written = draw_plots(bench, tmp_path)
    assert any(str(p).endswith("gauntlet_worst_case.png") for p in written)
