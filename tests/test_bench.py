"""`drake-snake bench`: the summary arithmetic on hand-computed data, the progress line,
the plots' object API, and one quick run end to end with its figures recomputed."""

import csv
import io
import json
import math
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

from drake_snake import SnakeArm, solve
from drake_snake.bench import build_parser
from drake_snake.bench.paper_sections import roll_about_x
from drake_snake.bench.report import goal_met, headline, markdown_table
from drake_snake.bench.runner import (
    ALL_METHODS,
    DRAKE_IK,
    DRAKE_IK_PEERS,
    DRAKE_IK_TWO_PHASE,
    Bench,
)
from drake_snake.bench.sets import QUICK
from drake_snake.bench.stats import (
    eq6_variance,
    fraction,
    max_joint_step_deg,
    mean,
    median,
    p95,
    ratio,
    signed_max_angle,
    summarize,
)
from drake_snake.progress import Progress

MODES = ("position", "pointing", "pose")


# ---------------------------------------------------------------------- statistics
#: uneven data: mean 22, median 3, p95 (linear between order statistics) 80.8
UNEVEN = [4.0, 1.0, 100.0, 3.0, 2.0]


def test_statistics_on_uneven_data_match_hand_computed_values():
    assert median(UNEVEN) == pytest.approx(3.0)
    assert mean(UNEVEN) == pytest.approx(22.0)
    # rank 0.95 * (5 - 1) = 3.8 in the sorted 1, 2, 3, 4, 100: 4 + 0.8 * 96
    assert p95(UNEVEN) == pytest.approx(80.8)
    assert median([4.0, 1.0, 3.0, 2.0]) == pytest.approx(2.5)
    assert fraction([True, False, False, True, True]) == pytest.approx(0.6)
    assert ratio(6.0, 4.0) == pytest.approx(1.5)
    for empty in (median, mean, p95, fraction):
        assert empty([]) is None
    assert ratio(1.0, 0.0) is None and ratio(None, 2.0) is None and ratio(2.0, None) is None


@dataclass
class FakeResult:
    """What summarize reads of an IkResult."""

    q: np.ndarray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int


def test_summarize_matches_hand_computed_row():
    qs = [np.radians(v) for v in ([10, -20, 30], [0, 0, 60], [5, 5, 5], [-90, 0, 0], [1, 2, 3])]
    ok = [True, True, False, True, False]
    results = [
        FakeResult(q, s, pe, oe, it)
        for q, s, pe, oe, it in zip(
            qs,
            ok,
            [1e-6, 2e-6, 5e-3, 3e-6, 4e-6],
            np.radians([0.001, 0.002, 1.0, 0.003, 0.004]),
            [10, 20, 400, 30, 40],
            strict=True,
        )
    ]
    times_s = [1e-3 * t for t in UNEVEN]
    row = summarize(results, times_s, method="m", mode="pose")
    assert row["method"] == "m" and row["mode"] == "pose" and row["targets"] == 5
    assert row["success"] == pytest.approx(0.6)
    assert row["time_median_ms"] == pytest.approx(3.0)
    assert row["time_mean_ms"] == pytest.approx(22.0)
    assert row["time_p95_ms"] == pytest.approx(80.8)
    assert row["pos_err_median_mm"] == pytest.approx(3e-3)
    assert row["pos_err_max_mm"] == pytest.approx(5.0)
    assert row["ori_err_median_deg"] == pytest.approx(0.003)
    assert row["ori_err_max_deg"] == pytest.approx(1.0)
    assert row["iterations_median"] == pytest.approx(30.0)
    # shape over the successful three only: |q| max 30, 60, 90 deg
    assert row["max_abs_q_median_deg"] == pytest.approx(60.0)
    assert row["max_abs_q_worst_deg"] == pytest.approx(90.0)
    # Eq. 6 variances (population, deg^2): 1400/3 * ..., computed by hand
    v1 = ((10 - 20 / 3) ** 2 + (-20 - 20 / 3) ** 2 + (30 - 20 / 3) ** 2) / 3
    v2 = (2 * 20**2 + 40**2) / 3
    v4 = ((-90 + 30) ** 2 + 2 * 30**2) / 3
    assert row["variance_median_deg2"] == pytest.approx(sorted([v1, v2, v4])[1])
    with pytest.raises(ValueError, match="length"):
        summarize(results, times_s[:4])
    # process CPU times: sorted 0.5, 0.5, 0.5, 0.5, 9 ms; p95 at rank 3.8: 0.5 + 0.8 * 8.5
    cpu = summarize(results, times_s, cpu_times=[5e-4, 5e-4, 5e-4, 9e-3, 5e-4])
    assert cpu["cpu_median_ms"] == pytest.approx(0.5)
    assert cpu["cpu_p95_ms"] == pytest.approx(7.3)
    assert "cpu_median_ms" not in row
    with pytest.raises(ValueError, match="cpu_times"):
        summarize(results, times_s, cpu_times=[1e-3])


def test_eq6_variance_and_signed_max_angle():
    q = np.radians([10.0, -20.0, 30.0, 0.0])
    assert eq6_variance(q) == pytest.approx((5**2 + 25**2 + 25**2 + 5**2) / 4)
    assert signed_max_angle(q) == pytest.approx(30.0)
    assert signed_max_angle(np.radians([5.0, -40.0, 30.0])) == pytest.approx(-40.0)


def test_max_joint_step_is_the_largest_change_between_consecutive_results():
    seq = [FakeResult(np.radians(q), True, 0, 0, 1) for q in ([0, 0], [3, -1], [2, 6], [2, 5])]
    # steps: (3, 1), (1, 7), (0, 1) deg
    assert max_joint_step_deg(seq) == pytest.approx(7.0)
    assert max_joint_step_deg(seq[:1]) == 0.0
    assert max_joint_step_deg(seq[:1], q_start=np.radians([0, 9])) == pytest.approx(9.0)


def test_headline_ratios_and_goals_from_rows():
    bench = Bench(sizes=QUICK, methods=("scfabrik",), progress=Progress("t", enabled=False))
    for mode, ours, theirs, two in (
        ("pose", 0.05, 1.2, 8.0),
        ("pointing", 0.04, 0.9, 6.0),
        ("position", 0.02, 0.5, 1.0),
    ):
        for m, t in (("scfabrik", ours), (DRAKE_IK, theirs), (DRAKE_IK_TWO_PHASE, two)):
            bench.add(
                "cold",
                {"method": m, "mode": mode, "time_median_ms": t, "time_p95_ms": 3 * t,
                 "cpu_median_ms": 0.5 * t, "cpu_p95_ms": t,
                 "success": 0.995, "max_abs_q_median_deg": 20.0, "targets": 7},
            )  # fmt: skip
    bench.rows["cold"][0]["variance_ratio_median"] = 0.97  # scfabrik, pose
    bench.rows["cold"][0][f"variance_ratio_{DRAKE_IK_TWO_PHASE}_median"] = 0.99
    bench.rows["cold"][2]["success"] = 0.999  # the two-phase peer, pose
    bench.add("path", {"method": "scfabrik", "warm_step_median_ms": 0.018, "success": 1.0,
                       "max_joint_step_deg": 1.5})  # fmt: skip
    bench.add("scaling", {"method": "scfabrik", "modules": 10, "time_median_ms": 0.1})
    bench.add("scaling", {"method": "scfabrik", "modules": 100, "time_median_ms": 0.3})
    h = headline(bench)
    assert h["pose_speed_ratio"] == pytest.approx(24.0)
    assert h["pointing_speed_ratio"] == pytest.approx(22.5)
    assert h["pose_median_us"] == pytest.approx(50.0) and h["pose_p95_us"] == pytest.approx(150)
    assert h["pose_drake_ik_median_us"] == pytest.approx(1200.0)
    assert h["pose_cpu_median_us"] == pytest.approx(25.0)
    assert h["pose_cpu_median_ratio"] == pytest.approx(24.0)
    assert h["position_drake_ik_cpu_p95_us"] == pytest.approx(500.0)
    assert h["scaling_ratio"] == pytest.approx(3.0)
    assert h["path_step_median_us"] == pytest.approx(18.0)
    assert h["variance_ratio"] == pytest.approx(0.97)
    # the second peer's ratios and success, beside the headline peer's
    assert h["pose_two_phase_speed_ratio"] == pytest.approx(160.0)
    assert h["position_two_phase_speed_ratio"] == pytest.approx(50.0)
    assert h["pose_two_phase_cpu_p95_ratio"] == pytest.approx(160.0)
    assert h["pose_two_phase_success"] == pytest.approx(0.999)
    assert h["pose_drake_ik_success"] == pytest.approx(0.995)
    assert h["variance_ratio_two_phase"] == pytest.approx(0.99)
    assert goal_met("pose_speed_ratio", 24.0) and not goal_met("pose_speed_ratio", 9.9)
    assert goal_met("scaling_ratio", 3.0) is False and goal_met("pose_median_us", 50.0)
    assert not goal_met("position_success", 0.995) and goal_met("pose_success", 0.995)
    assert goal_met("no such figure", 1.0) is None and goal_met("pose_median_us", None) is None


def test_markdown_table_escapes_bars_and_shows_missing_values():
    text = markdown_table([{"a": "x|y", "b": None}], [("A", "a", "s"), ("B", "b", ".2f")])
    assert text.splitlines() == ["| A | B |", "|---|---|", "| x\\|y | - |"]


def test_roll_about_x_recovers_a_known_roll():
    for angle in (0.3, -2.0, 3.0):
        c, s = math.cos(angle), math.sin(angle)
        R_x = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        R0 = SnakeArm.paper().fk(np.full(20, 0.2))[:3, :3]
        assert roll_about_x(R0, R0 @ R_x) == pytest.approx(angle)


# ---------------------------------------------------------------------- progress
class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_silent_unless_enabled_on_a_terminal():
    for stream, enabled in ((io.StringIO(), True), (FakeTerminal(), False)):
        p = Progress("bench", stream=stream, enabled=enabled)
        p.start("task", 10)
        for _ in range(10):
            p.step()
        p.finish("done")
        assert stream.getvalue() == ""
    tty = FakeTerminal()
    p = Progress("bench", stream=tty)
    p.start("task", 4)
    p.step(2)
    assert p.fraction() == pytest.approx(0.5)
    p.finish("done")
    out = tty.getvalue()
    assert out.startswith("\r") and out.endswith("  done\n") and "task: 2/4" in out
    assert "task: 4/4" in out and out.count("\n") == 1
    tty = FakeTerminal()
    p = Progress("run", stream=tty)
    p.start("scene", 2.0, percent=True)
    p.update(0.5, "t = 0.5 s")
    assert "scene:  25%" in tty.getvalue() and "t = 0.5 s" in tty.getvalue()


# ---------------------------------------------------------------------- command line
def test_bench_help_lists_every_option_with_its_help():
    proc = subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", "bench", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())
    options = [a for a in build_parser()._actions if a.option_strings]
    assert {o for a in options for o in a.option_strings} >= {
        "--quick", "--out", "--methods", "--no-plots", "--no-progress",
    }  # fmt: skip
    for action in options:
        assert action.help, action.option_strings
        for opt in action.option_strings:
            assert opt in text, opt
        assert " ".join(action.help.split()[:3]) in text, action.help


def test_unknown_method_is_a_value_error(tmp_path):
    from drake_snake.bench import main

    with pytest.raises(ValueError, match="--methods"):
        main(["--quick", "--out", str(tmp_path), "--methods", "scfabrik,nope"])


def test_plots_use_no_pyplot_and_no_backend_switch(tmp_path):
    code = (
        "import sys, matplotlib\n"
        "from drake_snake.bench.plots import new_figure\n"
        "fig, ax = new_figure()\n"
        "ax.plot([0, 1], [1, 0])\n"
        f"fig.savefig({str(tmp_path / 'x.png')!r})\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "x.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------------- the quick run
@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """`drake-snake bench --quick --out DIR` through the console entry point, once
    (stderr is a pipe here, not a terminal)."""
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", "bench", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    doc = json.loads((out / "bench.json").read_text())
    return proc, out, doc


def _rows(doc, section, **match):
    return [r for r in doc["sections"][section] if all(r.get(k) == v for k, v in match.items())]


def _one(doc, section, **match):
    rows = _rows(doc, section, **match)
    assert len(rows) == 1, (section, match, rows)
    return rows[0]


def test_quick_run_has_every_section_and_method(quick_run):
    proc, out, doc = quick_run
    assert doc["quick"] is True and doc["errors"] == []
    # every kernel was compiled by the warm-up, none inside a timed loop
    assert doc["compiled_while_timing"] == []
    assert doc["methods"] == list(ALL_METHODS)
    assert set(doc["sections"]) == {
        "cold", "path", "random", "pipe", "table_iii", "table_iv", "roll_shapes", "scaling",
        "insertion", "obstacles",
    }  # fmt: skip
    assert [(r["mode"], r["cases"]) for r in doc["sections"]["obstacles"]] == [
        (mode, 20) for mode in ("position", "pointing", "pose")
    ]
    ins = doc["sections"]["insertion"]
    assert {(r["mode"], r["step_mm"]) for r in ins} == {
        (mode, step) for mode in MODES for step in (50.0, 5.0)
    }
    for r in ins:
        # the exact follow-the-leader shape in position and pointing mode on these pipes
        assert r["pipes"] == 3 and r["success"] > 0.9, r
        assert r["min_clearance_mm"] >= 2.0 - 1e-6
        if r["mode"] == "position":
            assert r["exact"] == 1.0 and r["max_deviation_mm"] < 1e-6
    assert "Follow-the-leader insertion" in proc.stdout and "Mech. Sci. 2022" in proc.stdout
    assert {(r["method"], r["mode"]) for r in doc["sections"]["cold"]} == {
        (m, mode) for m in ("scfabrik", *DRAKE_IK_PEERS) for mode in MODES
    }
    assert doc["peer"] == DRAKE_IK == "drake_ik_lean"
    assert doc["peer_two_phase"] == DRAKE_IK_TWO_PHASE == "drake_ik_snopt"
    for section in ("random", "table_iv"):
        assert [r["method"] for r in doc["sections"][section]] == list(ALL_METHODS), section
    assert [r["method"] for r in doc["sections"]["path"]] == list(ALL_METHODS)
    names = {r["set"] for r in doc["sections"]["pipe"]}
    assert names >= {"curved_pipe", "straight_roll", "s_bend"}
    for name in names:
        assert [r["method"] for r in _rows(doc, "pipe", set=name)] == list(ALL_METHODS), name
    assert {r["method"] for r in doc["sections"]["scaling"]} == {"scfabrik", "fabrik", "dls"}
    assert {r["modules"] for r in doc["sections"]["scaling"]} == {5, 10, 20, 50, 100}
    t3 = {(r["method"], r["mode"], r["arm"]) for r in doc["sections"]["table_iii"]}
    assert ("fabrik", "pointing", "free") in t3 and ("two_layer", "pose", "+-45 deg") in t3
    assert {r["method"] for r in doc["sections"]["roll_shapes"]} == {"two_layer", "scfabrik", "dls"}
    for key in ("cpu", "cores", "python", "drake", "numpy", "numba"):
        assert doc["machine"][key], key
    assert doc["paper"]["table_iv"]["SCFABRIK"]["variance_deg2"] == 13.9553


def test_quick_run_figures_are_sane(quick_run):
    proc, out, doc = quick_run
    h = doc["headline"]
    for mode in MODES:
        ours = _one(doc, "cold", method="scfabrik", mode=mode)
        peer = _one(doc, "cold", method=DRAKE_IK, mode=mode)
        two = _one(doc, "cold", method=DRAKE_IK_TWO_PHASE, mode=mode)
        assert ours["targets"] == peer["targets"] == two["targets"] == doc["sizes"]["cold"]
        assert ours["success"] >= 0.95, mode
        assert peer["success"] >= 0.8 and two["success"] >= 0.8, mode
        # faster than both Drake IK + SNOPT peers on the same targets (by far more than
        # any load can blur), and each ratio is theirs / ours
        assert ours["time_median_ms"] < peer["time_median_ms"], mode
        assert ours["time_median_ms"] < two["time_median_ms"], mode
        assert h[f"{mode}_speed_ratio"] == pytest.approx(
            peer["time_median_ms"] / ours["time_median_ms"]
        )
        assert h[f"{mode}_two_phase_speed_ratio"] == pytest.approx(
            two["time_median_ms"] / ours["time_median_ms"]
        )
        assert h[f"{mode}_drake_ik_success"] == peer["success"]
        assert h[f"{mode}_two_phase_success"] == two["success"]
        assert h[f"{mode}_median_us"] == pytest.approx(1e3 * ours["time_median_ms"])
        assert h[f"{mode}_success"] == ours["success"]
        assert ours["time_p95_ms"] >= ours["time_median_ms"] > 0.0
        assert ours["cpu_p95_ms"] >= ours["cpu_median_ms"] > 0.0
    assert _one(doc, "cold", method="scfabrik", mode="position")["success"] == 1.0
    path = _one(doc, "path", method="scfabrik")
    assert path["success"] >= 0.95 and 0.0 < path["max_joint_step_deg"] < 90.0
    assert h["path_max_step_deg"] == path["max_joint_step_deg"]
    big = _one(doc, "scaling", method="scfabrik", modules=100)
    small = _one(doc, "scaling", method="scfabrik", modules=10)
    assert h["scaling_ratio"] == pytest.approx(big["time_median_ms"] / small["time_median_ms"])
    assert big["success"] >= 0.75 and small["success"] >= 0.75
    for name in ("curved_pipe", "straight_roll", "s_bend"):
        r = _one(doc, "pipe", set=name, method="scfabrik")
        assert r["success"] == 1.0, name
        assert r["min_clearance_mm"] >= r["clearance_margin_mm"] - 1e-6, name
    # the progress line goes to a terminal only: none in a pipe; the tables to stdout
    assert "[bench" not in proc.stderr and "[bench" not in proc.stdout
    assert "Headline" in proc.stdout and "Table III-like" in proc.stdout


def _fk_random(arm, count, seed):
    """The cold set, written again here: q uniform within the limits, tool pose by FK."""
    rng = np.random.default_rng(seed)
    return [arm.fk(q) for q in rng.uniform(arm.q_lower, arm.q_upper, size=(count, arm.nq))]


def test_quick_run_pose_figures_recomputed_independently(quick_run):
    proc, out, doc = quick_run
    arm = SnakeArm.paper()
    k = MODES.index("pose")
    targets = _fk_random(arm, doc["sizes"]["cold"], doc["seeds"]["cold"] + k)
    ours = [solve(arm, X, mode="pose") for X in targets]
    peer = [solve(arm, X, mode="pose", method=DRAKE_IK) for X in targets]
    two = [solve(arm, X, mode="pose", method=DRAKE_IK_TWO_PHASE) for X in targets]

    def var(q):
        d = np.degrees(q)
        return float(np.mean((d - d.mean()) ** 2))

    row = _one(doc, "cold", method="scfabrik", mode="pose")
    ok = [r for r in ours if r.success]
    assert row["success"] == pytest.approx(len(ok) / len(ours))
    assert row["variance_median_deg2"] == pytest.approx(np.median([var(r.q) for r in ok]))
    assert row["max_abs_q_median_deg"] == pytest.approx(
        np.median([np.degrees(np.max(np.abs(r.q))) for r in ok])
    )
    assert row["pos_err_max_mm"] == pytest.approx(1e3 * max(r.position_error for r in ours))
    for theirs, key, peer_name in (
        (peer, "variance_ratio", DRAKE_IK),
        (two, "variance_ratio_two_phase", DRAKE_IK_TWO_PHASE),
    ):
        both = [
            var(a.q) / var(b.q)
            for a, b in zip(ours, theirs, strict=True)
            if a.success and b.success
        ]
        assert row[f"variance_ratio_{peer_name}_targets"] == len(both)
        assert doc["headline"][key] == pytest.approx(np.median(both), rel=1e-6)
        peer_row = _one(doc, "cold", method=peer_name, mode="pose")
        assert peer_row["success"] == pytest.approx(np.mean([r.success for r in theirs]))
    assert row["variance_ratio_targets"] == row[f"variance_ratio_{DRAKE_IK}_targets"]


def test_quick_run_path_step_recomputed_independently(quick_run):
    proc, out, doc = quick_run
    arm = SnakeArm.paper()
    # the smooth path, written again: a slow joint-space sinusoid within 60 % of the limits
    rng = np.random.default_rng(doc["seeds"]["path"])
    phase, freq = rng.uniform(0, 2 * np.pi, arm.nq), rng.uniform(0.5, 1.5, arm.nq)
    t = np.linspace(0.0, 2 * np.pi, 200)[: doc["sizes"]["path_steps"]]
    mid, amp = 0.5 * (arm.q_upper + arm.q_lower), 0.3 * (arm.q_upper - arm.q_lower)
    q, Q, ok = None, [], []
    for ti in t:
        r = solve(arm, arm.fk(mid + amp * np.sin(freq * ti + phase)), mode="pose", q0=q)
        q = r.q
        Q.append(q)
        ok.append(r.success)
    step = np.degrees(np.max(np.abs(np.diff(np.array(Q), axis=0))))
    row = _one(doc, "path", method="scfabrik")
    assert row["max_joint_step_deg"] == pytest.approx(step)
    assert row["success"] == pytest.approx(np.mean(ok))


def test_quick_run_writes_csv_tables_and_plots(quick_run):
    proc, out, doc = quick_run
    with open(out / "bench.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == sum(len(v) for v in doc["sections"].values())
    tables = (out / "tables.md").read_text()
    assert "Headline" in tables and "Table III-like" in tables and "-170.35" in tables
    for name in (
        "fig11_joint_angles.png",
        "fig13_joint_limits.png",
        "fig16_18_roll_in_pipe.png",
        "table_iv_pipe_target.png",
        "scaling.png",
    ):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name


def test_compiled_kernels_sees_a_first_call():
    """The warm-up check is not vacuous: a fresh process's first solve shows up."""
    code = (
        "import drake_snake\n"
        "from drake_snake.bench.runner import compiled_kernels\n"
        "arm = drake_snake.SnakeArm.paper()\n"
        "before = compiled_kernels()\n"
        "drake_snake.solve(arm, arm.fk([0.1] * arm.nq))\n"
        "after = compiled_kernels()\n"
        "print(sum(after[k] > before.get(k, 0) for k in after))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout.split()[-1]) >= 1


def test_hot_loop_uses_a_solver_object_built_once(monkeypatch):
    import drake_snake
    from drake_snake.bench.runner import run_set

    calls = []
    real = drake_snake.Solver

    class CountingSolver(real):
        def __init__(self, arm, *, mode, method):
            calls.append(("build", mode, method))
            super().__init__(arm, mode=mode, method=method)

        def solve(self, X_BT, *, q0=None, obstacles=None):
            calls.append(("solve", q0 is None))
            return super().solve(X_BT, q0=q0, obstacles=obstacles)

    monkeypatch.setattr(drake_snake, "Solver", CountingSolver)
    arm = SnakeArm.paper()
    targets = [arm.fk(np.full(arm.nq, 0.1)), arm.fk(np.full(arm.nq, 0.12))]
    results, times, cpu = run_set(arm, targets, "pose", "scfabrik", warm=True)
    assert calls == [("build", "pose", "scfabrik"), ("solve", True), ("solve", False)]
    assert len(times) == len(cpu) == 2 and all(r.success for r in results)
    ref = solve(arm, targets[0], mode="pose")
    np.testing.assert_array_equal(results[0].q, ref.q)
