"""`drake-snake bench --pipes --quick`: the gauntlet table recomputed from the returned
TrackResults (clearance by a finer, separate sampling of the links), its markdown/JSON
output and the worst-case plot."""

import json
import math

import numpy as np
import pytest

from drake_snake import SnakeArm
from drake_snake.bench.command import build_parser, run_pipes
from drake_snake.bench.gauntlet_section import GAUNTLET_MARGIN, QUICK_PIPES, chosen_pipes
from drake_snake.bench.machine import machine_info
from drake_snake.bench.plots import draw_plots
from drake_snake.bench.report import tables_text, write_outputs
from drake_snake.gauntlet import load_certified
from drake_snake.progress import Progress

METHODS = ("scfabrik", "fabrik", "dls", "two_layer")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gauntlet_bench")
    cert = load_certified()
    bench = run_pipes(True, METHODS, Progress("t", enabled=False), certified=cert)
    write_outputs(bench, out, machine_info(), 0.0, True, pipes=True)
    written = draw_plots(bench, out)
    return bench, cert, out, written


def _centerline_points(pipe, spacing=0.002):
    ss = np.linspace(0.0, pipe.length, int(pipe.length / spacing) + 2)
    return np.array([pipe.point_at(s)[0] for s in ss])


def _clearance(arm, pipe, C, q, samples=129):
    """Clearance of q's links: each link sampled at ``samples`` points (and where it
    crosses the entry plane) against points of the smooth centerline ``C`` 2 mm apart
    (not the polyline the bench uses); link points before the entry plane do not
    count."""
    P = arm.joint_points(q)
    worst = np.inf
    for k in range(len(P) - 1):
        t = np.linspace(0.0, 1.0, samples)
        ha, hb = (P[k : k + 2] - pipe.entry_point) @ pipe.entry_normal
        if (ha < 0.0) != (hb < 0.0):
            t = np.append(t, ha / (ha - hb))  # the link's first (or last) point inside
        pts = P[k] + t[:, None] * (P[k + 1] - P[k])
        inside = (pts - pipe.entry_point) @ pipe.entry_normal >= -1e-12
        if inside.any():
            d2 = np.min(np.sum((pts[inside][:, None, :] - C[None]) ** 2, axis=2), axis=1)
            worst = min(worst, pipe.radius - arm.link_radii[k] - float(np.sqrt(d2.max())))
    return worst


def test_parser_has_the_pipes_flag():
    a = build_parser().parse_args(["--pipes", "--quick"])
    assert a.pipes and a.quick


def test_parser_takes_a_subset_of_the_pipes():
    a = build_parser().parse_args(["--pipes", "--only", "017_double_bend,helix", "--count", "4"])
    assert a.only == "017_double_bend,helix" and a.count == 4


def test_chosen_pipes_by_index_name_and_family():
    cert = load_certified()
    pipes = cert["pipes"]
    certified = [
        i for i in range(cert["count"]) if cert["done"][i] and cert["pose"]["feasible"][i].any()
    ]
    assert chosen_pipes(cert, "pose") == certified
    assert chosen_pipes(cert, "pose", 5) == certified[:5]
    helix = [i for i in certified if pipes[i].family == "helix"]
    assert helix and chosen_pipes(cert, "pose", only=["helix"]) == helix
    name = pipes[certified[7]].name
    # an index (with or without leading zeros), a name and a family, in pipe order
    got = chosen_pipes(cert, "pose", only=[name, "3", "helix", f"{certified[2]:03d}"])
    assert got == sorted({certified[7], 3, certified[2], *helix} & set(certified))
    assert chosen_pipes(cert, "pose", 2, only=["helix"]) == helix[:2]
    for bad in (["no_such_pipe"], ["1000"], []):
        with pytest.raises(ValueError, match="only"):
            chosen_pipes(cert, "pose", only=bad)


def test_every_method_and_mode_has_a_row_on_the_quick_pipes(run):
    bench, cert, _, _ = run
    rows = bench.rows["gauntlet"]
    assert {(r["method"], r["mode"]) for r in rows} == {
        (m, mode) for m in METHODS for mode in ("pose", "pointing")
    }
    for r in rows:
        assert r["pipes"] == QUICK_PIPES
        want = [
            i
            for i in range(cert["count"])
            if cert["done"][i] and cert[r["mode"]]["feasible"][i].any()
        ][:QUICK_PIPES]
        assert [p["index"] for p in r["per_pipe"]] == want
        assert r["waypoints"] == sum(int(cert[r["mode"]]["feasible"][i].sum()) for i in want)
    assert not bench.errors


def test_figures_match_values_recomputed_from_the_track_results(run):
    bench, cert, _, _ = run
    arm = SnakeArm.paper()
    tracks = bench.plots["gauntlet"]["tracks"]
    margin = GAUNTLET_MARGIN
    for row in bench.rows["gauntlet"]:
        ok = cold = n = contacts = borderline = 0
        max_step, min_clear, times, substeps = 0.0, math.inf, [], 0
        for i, res in tracks[(row["method"], row["mode"])]:
            pipe = cert["pipes"][i].pipe()
            C = _centerline_points(pipe)
            n += len(res.results)
            path = np.asarray(res.path)
            # the dense path holds every result, at its row path_index
            for k, r in enumerate(res.results):
                np.testing.assert_array_equal(path[res.path_index[k]], r.q)
            pcl = np.array([_clearance(arm, pipe, C, q) for q in path])
            cl = pcl[list(res.path_index)]
            good = [
                r.success and e in ("cold", "step", "subdivided") and c >= margin - 1e-9
                for r, e, c in zip(res.results, res.events, cl, strict=True)
            ]
            # the two samplings differ by well under 0.2 mm: a waypoint that close to
            # the margin may be judged either way
            borderline += int(np.sum(np.abs(cl - margin) < 2e-4))
            ok += sum(good)
            cold += good[0]
            contacts += int(np.sum(pcl < 0.0))
            max_step = max(max_step, float(np.abs(np.diff(path, axis=0)).max(initial=0.0)))
            min_clear = min(min_clear, float(pcl.min()))
            times += list(res.step_times[1:])
            substeps += res.substeps
        what = f"{row['method']} {row['mode']}"
        assert row["waypoints"] == n, what
        assert abs(row["ok_frac"] * n - ok) <= borderline + 1e-9, what
        assert abs(row["cold_frac"] * row["pipes"] - cold) <= borderline + 1e-9, what
        assert row["max_step_deg"] == pytest.approx(math.degrees(max_step), abs=1e-9), what
        # clear: within 0.2 mm; deep in the wall the samplings may find the deepest
        # point on different link points (5 %)
        tol = max(0.2, 0.05 * abs(1e3 * min_clear))
        assert row["min_clear_mm"] == pytest.approx(1e3 * min_clear, abs=tol), what
        if abs(min_clear) > 2e-4:
            assert (row["contacts"] > 0) == (contacts > 0), what
        assert row["substeps"] == substeps, what
        assert row["t_med_ms"] == pytest.approx(1e3 * np.median(times), rel=1e-9), what
        assert row["t_p95_ms"] == pytest.approx(1e3 * np.percentile(times, 95), rel=1e-9), what


def test_scfabrik_never_steps_over_3_deg_nor_enters_the_wall_on_the_quick_pipes(run):
    bench, _, _, _ = run
    for row in bench.rows["gauntlet"]:
        if row["method"] == "scfabrik":
            assert row["max_step_deg"] <= 3.0 + 1e-9
            assert row["contacts"] == 0
            assert row["min_clear_mm"] >= 1e3 * GAUNTLET_MARGIN - 0.01


def test_outputs_hold_the_table_and_the_worst_case_plot(run):
    bench, _, out, written = run
    doc = json.loads((out / "bench.json").read_text())
    assert doc["command"] == "drake-snake bench --pipes --quick"
    assert len(doc["sections"]["gauntlet"]) == len(bench.rows["gauntlet"])
    text = (out / "tables.md").read_text()
    assert "### Pipe gauntlet" in text and text.strip() == tables_text(bench).strip()
    png = out / "gauntlet_worst_case.png"
    assert png in written and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    worst = bench.plots["gauntlet"]["worst"]
    rows = [p for r in bench.rows["gauntlet"] if r["method"] == "scfabrik" for p in r["per_pipe"]]
    assert worst["row"]["ok"] - worst["row"]["n"] == min(p["ok"] - p["n"] for p in rows)
