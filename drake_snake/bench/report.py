"""The bench's report: the headline figures against their goals, the markdown tables,
the paper's figures beside ours, and the files (bench.json, bench.csv, tables.md)."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict

import numpy as np

from drake_snake.bench import sets
from drake_snake.bench.paper_sections import PAPER
from drake_snake.bench.runner import DRAKE_IK, DRAKE_IK_TWO_PHASE
from drake_snake.bench.stats import ratio

__all__ = [
    "GOALS",
    "MAIN_COLUMNS",
    "headline",
    "markdown_table",
    "paper_comparison",
    "tables_text",
    "write_outputs",
]


# ---------------------------------------------------------------------- tables
def _fmt(v, spec):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else "-inf"
    return format(v, spec)


def _pct(v):
    return "-" if v is None else f"{100 * v:.1f}%"


#: (header, key, format) of the main tables
MAIN_COLUMNS = [
    ("method", "method", "s"),
    ("n", "targets", "d"),
    ("success", "success", "pct"),
    ("pos err med/max mm", ("pos_err_median_mm", "pos_err_max_mm"), ".2g"),
    ("ori err med/max deg", ("ori_err_median_deg", "ori_err_max_deg"), ".2g"),
    ("t med ms", "time_median_ms", ".3g"),
    ("t p95 ms", "time_p95_ms", ".3g"),
    ("iters", "iterations_median", ".0f"),
    ("max abs q med deg", "max_abs_q_median_deg", ".1f"),
    ("var med deg2", "variance_median_deg2", ".1f"),
]


def _cell(row, key, spec):
    if isinstance(key, tuple):
        return "/".join(_fmt(row.get(k), spec) for k in key)
    v = row.get(key)
    return _pct(v) if spec == "pct" else _fmt(v, spec)


def markdown_table(rows, columns):
    """A GitHub-markdown table of ``rows`` (dicts) with (header, key, format) columns;
    a "|" inside a cell is escaped."""
    head = "| " + " | ".join(c[0] for c in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = [
        "| " + " | ".join(_cell(r, k, f).replace("|", "\\|") for _, k, f in columns) + " |"
        for r in rows
    ]
    return "\n".join([head, rule, *body])


def tables_text(bench):
    """All tables as markdown text (what is printed and written to tables.md)."""
    R = bench.rows
    out = [headline_text(bench)] if R.get("cold") else []
    if R.get("cold"):
        cols = [
            ("mode", "mode", "s"),
            *MAIN_COLUMNS[:7],
            ("cpu med ms", "cpu_median_ms", ".3g"),
            ("cpu p95 ms", "cpu_p95_ms", ".3g"),
            *MAIN_COLUMNS[7:],
        ]
        out += [
            "### Cold FK-random targets per mode (paper arm, q uniform in +-45 deg)",
            "",
            markdown_table(R["cold"], cols),
            "",
        ]
    if R.get("random"):
        out += [
            "### Random reachable pose targets (paper arm, q uniform in +-45 deg, cold start)",
            "",
            markdown_table(R["random"], MAIN_COLUMNS),
            "",
        ]
    if R.get("path"):
        cols = MAIN_COLUMNS + [
            ("warm step med ms", "warm_step_median_ms", ".3g"),
            ("max step deg", "max_joint_step_deg", ".2f"),
        ]
        out += ["### Smooth pose path, warm-started", "", markdown_table(R["path"], cols), ""]
    if R.get("pipe"):
        cols = [
            ("scenario", "set", "s"),
            *MAIN_COLUMNS[:5],
            ("t/step mean ms", "time_mean_ms", ".3g"),
            ("substeps", "substeps", "d"),
            ("max step deg", "max_joint_step_deg", ".2f"),
            ("min clear mm", "min_clearance_mm", ".1f"),
            ("pipe-aware", "pipe_aware", ""),
        ]
        out += [
            "### Pipe scenarios, tracked with `track()` (Alg. 4), warm-started",
            "",
            markdown_table(R["pipe"], cols),
            "",
        ]
    if R.get("roll_shapes"):
        cols = [
            ("method", "method", "s"),
            ("status", "status", "s"),
            ("roll added deg", "roll_deg", ".1f"),
            ("largest joint change deg", "max_joint_change_deg", ".1f"),
            ("var T0 deg2", "variance_t0_deg2", ".1f"),
            ("var T1 deg2", "variance_t1_deg2", ".1f"),
            ("clearance mm", "clearance_mm", ".1f"),
            ("pipe-aware", "pipe_aware", ""),
        ]
        out += [
            f"### Figs. 16/18-like: solving the roll in the pipe ({R['roll_shapes'][0]['set']})",
            "",
            "T0: SCFABRIK's position + pointing solution, shared; T1: each method's full pose,"
            " warm-started from T0.",
            "",
            markdown_table(R["roll_shapes"], cols),
            "",
        ]
    if R.get("scaling"):
        cols = [
            ("modules", "modules", "d"),
            *MAIN_COLUMNS[:3],
            ("t med ms", "time_median_ms", ".3g"),
            ("t p95 ms", "time_p95_ms", ".3g"),
            ("iters", "iterations_median", ".0f"),
        ]
        out += [
            "### Scaling: pose mode against the module count",
            "",
            markdown_table(R["scaling"], cols),
            "",
        ]
    if R.get("insertion"):
        from drake_snake.bench.insertion_section import ANCHORS

        cols = [
            ("mode", "mode", "s"),
            ("pipes, steps", "set", "s"),
            ("depths", "depths", "d"),
            ("ms/depth (call)", "time_per_depth_ms", ".3g"),
            ("worst pipe ms", "time_per_depth_worst_ms", ".3g"),
            ("plan med ms", "plan_time_median_ms", ".3g"),
            ("plan p95 ms", "plan_time_p95_ms", ".3g"),
            ("success", "success", "pct"),
            ("exact", "exact", "pct"),
            ("max dev mm", "max_deviation_mm", ".3g"),
            ("min clear mm", "min_clearance_mm", ".1f"),
            ("max step deg", "max_joint_step_deg", ".2f"),
        ]
        out += [
            "### Follow-the-leader insertion on a base feed (`insert()`, paper arm, feed 0-2.1 m)",
            "",
            "The two-bend pipe and gauntlet pipes turned onto the feed axis; depths from "
            "the mouth to 1.95 m. ms/depth: the whole call (swept path included) over its "
            "depths, the median over the pipes; plan: each depth's own time. Published: "
            + "; ".join(ANCHORS)
            + ".",
            "",
            markdown_table(R["insertion"], cols),
            "",
        ]
    if R.get("table_iii"):
        cols = [
            ("method", "method", "s"),
            ("mode", "mode", "s"),
            ("joint limits", "arm", "s"),
            ("n", "targets", "d"),
            ("success", "success", "pct"),
            ("t med ms", "time_median_ms", ".3g"),
            ("iters", "iterations_median", ".0f"),
            ("max angle, target 1 deg", "max_joint_angle_first_deg", ".1f"),
            ("max abs q med deg", "max_abs_q_median_deg", ".1f"),
            ("max abs q worst deg", "max_abs_q_worst_deg", ".1f"),
            ("var med deg2", "variance_median_deg2", ".1f"),
        ]
        p = PAPER["table_iii"]
        out += [
            "### Table III-like: maximum joint angle (§5.1)",
            "",
            markdown_table(R["table_iii"], cols),
            "",
            f"Paper (MATLAB, {p['note']}): traditional FABRIK "
            f"{p['traditional FABRIK (ref. [22])']['time_s'] * 1e3:.1f} ms, max joint angle "
            f"{p['traditional FABRIK (ref. [22])']['max_joint_angle_deg']:.2f} deg; SCFABRIK "
            f"{p['SCFABRIK']['time_s'] * 1e3:.1f} ms, {p['SCFABRIK']['max_joint_angle_deg']:.2f}"
            " deg.",
            "",
        ]
    if R.get("table_iv"):
        cols = [
            ("method", "method", "s"),
            ("status", "status", "s"),
            ("pos err mm", "pos_err_max_mm", ".2g"),
            ("ori err deg", "ori_err_max_deg", ".2g"),
            ("variance deg2 (Eq. 6)", "variance_deg2", ".2f"),
            ("max angle deg", "max_joint_angle_deg", ".1f"),
            ("t med ms", "time_median_ms", ".3g"),
            ("clearance mm", "clearance_mm", ".1f"),
            ("pipe-aware", "pipe_aware", ""),
        ]
        p = PAPER["table_iv"]
        two, sc = p["two-layer (ref. [22])"], p["SCFABRIK"]
        out += [
            f"### Table IV-like: one pipe target ({R['table_iv'][0]['set']}, cold start)",
            "",
            markdown_table(R["table_iv"], cols),
            "",
            f"Paper (MATLAB, {p['note']}): two-layer {two['variance_deg2']:.2f} deg2, "
            f"{two['time_s'] * 1e3:.1f} ms; SCFABRIK {sc['variance_deg2']:.2f} deg2, "
            f"{sc['time_s'] * 1e3:.1f} ms.",
            "",
        ]
    if R.get("gauntlet"):
        from drake_snake.bench.gauntlet_section import GAUNTLET_COLUMNS

        margin = R["gauntlet"][0]["margin_mm"]
        out += [
            f"### Pipe gauntlet, tracked with `track()` (Alg. 4), margin {margin:.0f} mm",
            "",
            "Certified waypoints only; clearances by dense sampling of the links "
            "(`gauntlet.dense_clearance`), not the solver's measure; max step over the dense "
            "path; in wall: configurations with negative clearance; times per tracking step, "
            "the cold start excluded. Methods without a pipe model track without it.",
            "",
            markdown_table(R["gauntlet"], GAUNTLET_COLUMNS),
            "",
        ]
    if R.get("obstacles"):
        from drake_snake.bench.obstacle_section import OBSTACLE_COLUMNS

        out += [
            "### Obstacle gauntlet: one wall through the bulge of a helix-like answer",
            "",
            "Certified cases only (Drake IK + SNOPT with the wall on the sampled body, "
            "`benchmarks/obstacle_certify.py`); solved clear: CONVERGED, within the "
            "tolerances by FK and clear of the wall by the margin by dense sampling "
            "(`obstacle_gauntlet.sampled_clearance`); flips: status changes when the margin "
            "grows by 1e-6 m.",
            "",
            markdown_table(R["obstacles"], OBSTACLE_COLUMNS),
            "",
        ]
    comparison = paper_comparison(bench)
    if comparison:
        cols = [("claim", "claim", "s"), ("paper (MATLAB)", "paper", "s"), ("ours", "ours", "s")]
        out += [
            "### The paper's figures beside ours",
            "",
            markdown_table(comparison, cols),
            "",
        ]
    return "\n".join(out)


def _find(rows, **match):
    return next((r for r in rows if all(r.get(k) == v for k, v in match.items())), None)


def paper_comparison(bench):
    """Rows (claim, paper, ours) for the paper's Tables III and IV and the Drake IK timing."""
    R = bench.rows
    out = []
    t3 = R.get("table_iii", [])
    p3 = PAPER["table_iii"]
    for label, m, key in (
        ("traditional FABRIK", "fabrik", "traditional FABRIK (ref. [22])"),
        ("SCFABRIK", "scfabrik", "SCFABRIK"),
    ):
        r = _find(t3, method=m, mode="pointing", arm="free")
        if r is None:
            continue
        out.append(
            {
                "claim": f"Table III max joint angle, {label} (position + pointing, no limits)",
                "paper": f"{p3[key]['max_joint_angle_deg']:.2f} deg (one target)",
                "ours": f"{r['max_joint_angle_first_deg']:.1f} deg on target 1; |largest| median "
                f"{_fmt(r['max_abs_q_median_deg'], '.1f')}, worst "
                f"{_fmt(r['max_abs_q_worst_deg'], '.1f')} deg over {r['targets']} targets",
            }
        )
        out.append(
            {
                "claim": f"Table III time, {label}",
                "paper": f"{1e3 * p3[key]['time_s']:.1f} ms (15 iterations)",
                "ours": f"{_fmt(r['time_median_ms'], '.3g')} ms median "
                f"({_fmt(r['iterations_median'], '.0f')} iterations)",
            }
        )
    r = _find(t3, method="two_layer", mode="pose", arm="free")
    if r is not None:
        out.append(
            {
                "claim": "max joint angle, two-layer (full pose, no limits)",
                "paper": "-",
                "ours": f"{r['max_joint_angle_first_deg']:.1f} deg on target 1; |largest| median "
                f"{_fmt(r['max_abs_q_median_deg'], '.1f')} deg, success {_pct(r['success'])}",
            }
        )
    t4 = R.get("table_iv", [])
    p4 = PAPER["table_iv"]
    for label, m, key in (
        ("two-layer", "two_layer", "two-layer (ref. [22])"),
        ("SCFABRIK", "scfabrik", "SCFABRIK"),
    ):
        r = _find(t4, method=m)
        if r is None:
            continue
        out.append(
            {
                "claim": f"Table IV joint-angle variance (Eq. 6), {label}, one pipe target",
                "paper": f"{p4[key]['variance_deg2']:.2f} deg2",
                "ours": f"{r['variance_deg2']:.2f} deg2 ({r['status']}, {r['set']})",
            }
        )
        out.append(
            {
                "claim": f"Table IV time, {label}",
                "paper": f"{1e3 * p4[key]['time_s']:.1f} ms",
                "ours": f"{_fmt(r['time_median_ms'], '.3g')} ms median of {r['repeats']}",
            }
        )
    rnd = R.get("random", [])
    sc = _find(rnd, method="scfabrik")
    for m in (DRAKE_IK, DRAKE_IK_TWO_PHASE, "drake_ik_ipopt", "dls", "two_layer"):
        r = _find(rnd, method=m)
        if sc is None or r is None:
            continue
        out.append(
            {
                "claim": f"random pose targets: SCFABRIK vs {m} (median time, success)",
                "paper": "-",
                "ours": f"{_fmt(sc['time_median_ms'], '.3g')} ms, {_pct(sc['success'])} vs "
                f"{_fmt(r['time_median_ms'], '.3g')} ms, {_pct(r['success'])}",
            }
        )
    return out


# ---------------------------------------------------------------------- output files
def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else None)
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_outputs(bench, out_dir, machine, elapsed, quick, pipes=False, obstacles=False):
    """bench.json (everything), bench.csv (one row per measurement), tables.md."""
    out_dir.mkdir(parents=True, exist_ok=True)
    doc = {
        "command": "drake-snake bench"
        + (" --pipes" if pipes else "")
        + (" --obstacles" if obstacles else "")
        + (" --quick" if quick else ""),
        "quick": quick,
        "machine": machine,
        "elapsed_s": elapsed,
        "methods": list(bench.methods),
        "sizes": asdict(bench.sizes),
        "seeds": dict(sets.SEEDS),
        "hot_loop": bench.hot_loop,
        "peer": DRAKE_IK,
        "peer_two_phase": DRAKE_IK_TWO_PHASE,
        "tolerances": {"position_m": 1e-5, "orientation_deg": 0.01},
        "paper": PAPER,
        "headline": headline(bench),
        "goals": {k: {"comparison": op, "bound": b} for k, (op, b) in GOALS.items()},
        "compiled_while_timing": bench.compiled_while_timing,
        "sections": bench.rows,
        "paper_comparison": paper_comparison(bench),
        "notes": bench.notes,
        "errors": bench.errors,
    }
    (out_dir / "bench.json").write_text(json.dumps(_jsonable(doc), indent=1) + "\n")
    rows = [r for sec in bench.rows.values() for r in sec]
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(out_dir / "bench.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: _jsonable(r.get(k)) for k in keys})
    (out_dir / "tables.md").write_text(tables_text(bench) + "\n")


# ---------------------------------------------------------------------- headline
#: goals of the headline figures: key -> (comparison, bound)
GOALS = {
    "pose_speed_ratio": (">=", 10.0),
    "pose_median_us": ("<=", 60.0),
    "pose_p95_us": ("<=", 200.0),
    "pointing_median_us": ("<=", 50.0),
    "position_median_us": ("<=", 15.0),
    "path_step_median_us": ("<=", 20.0),
    "path_max_step_deg": ("<=", 2.0),
    "scaling_ratio": ("<=", 2.5),
    "position_success": (">=", 1.0),
    "pointing_success": (">=", 0.999),
    "pose_success": (">=", 0.994),
    "variance_ratio": ("<=", 1.0),
}
#: the rows of the headline table: (figure, ours, the lean Drake IK's, ratio, the
#: two-phase Drake IK's, its ratio, format); a key is None where there is no figure
HEADLINE_ROWS = [
    *[
        (f"{mode}, cold: {stat}", f"{mode}_{stat}_us", f"{mode}_drake_ik_{stat}_us",
         f"{mode}_speed_ratio" if stat == "median" else f"{mode}_p95_ratio",
         f"{mode}_two_phase_{stat}_us",
         f"{mode}_two_phase_speed_ratio" if stat == "median" else f"{mode}_two_phase_p95_ratio",
         ".3g")
        for mode in ("pose", "pointing", "position")
        for stat in ("median", "p95")
    ],
    *[
        (f"{mode}, cold: process CPU {stat}", f"{mode}_cpu_{stat}_us",
         f"{mode}_drake_ik_cpu_{stat}_us", f"{mode}_cpu_{stat}_ratio",
         f"{mode}_two_phase_cpu_{stat}_us", f"{mode}_two_phase_cpu_{stat}_ratio", ".3g")
        for mode in ("pose", "pointing", "position")
        for stat in ("median", "p95")
    ],
    *[
        (f"{mode}, cold: success", f"{mode}_success", f"{mode}_drake_ik_success", None,
         f"{mode}_two_phase_success", None, "pct")
        for mode in ("pose", "pointing", "position")
    ],
    ("pose, cold: median max abs q deg (solved)", "pose_max_abs_q_deg",
     "pose_drake_ik_max_abs_q_deg", None, "pose_two_phase_max_abs_q_deg", None, ".1f"),
    ("pose, cold: median over targets of Eq. 6 variance, ours / the peer's",
     None, None, "variance_ratio", None, "variance_ratio_two_phase", ".3f"),
    ("warm path: step median us", "path_step_median_us", None, None, None, None, ".3g"),
    ("warm path: step process CPU median us", "path_step_cpu_median_us",
     None, None, None, None, ".3g"),
    ("warm path: max joint step deg", "path_max_step_deg", None, None, None, None, ".2f"),
    ("warm path: success", "path_success", None, None, None, None, "pct"),
    ("100-module / 10-module pose median", "scaling_ratio", None, None, None, None, ".2f"),
]  # fmt: skip


def _us(row, key):
    v = None if row is None else row.get(key)
    return None if v is None else 1e3 * v


def headline(bench):
    """The headline figures from the rows of one run (times in us, success fractions,
    ratios): SCFABRIK against both Drake IK + SNOPT peers on the same cold targets per
    mode (``drake_ik_``: the lean one, whose ratios are the headline's; ``two_phase_``:
    the two-phase one), the warm path, the module-count ratio, the shape ratios."""
    R = bench.rows
    cold = {(r["method"], r["mode"]): r for r in R.get("cold", [])}
    h = {}
    for mode in ("position", "pointing", "pose"):
        ours, peer = cold.get(("scfabrik", mode)), cold.get((DRAKE_IK, mode))
        two = cold.get((DRAKE_IK_TWO_PHASE, mode))
        for name, row in (("", ours), ("drake_ik_", peer), ("two_phase_", two)):
            h[f"{mode}_{name}median_us"] = _us(row, "time_median_ms")
            h[f"{mode}_{name}p95_us"] = _us(row, "time_p95_ms")
            h[f"{mode}_{name}cpu_median_us"] = _us(row, "cpu_median_ms")
            h[f"{mode}_{name}cpu_p95_us"] = _us(row, "cpu_p95_ms")
            h[f"{mode}_{name}success"] = None if row is None else row["success"]
            h[f"{mode}_{name}max_abs_q_deg"] = None if row is None else row["max_abs_q_median_deg"]
            h[f"{mode}_{name}targets"] = None if row is None else row["targets"]
        h[f"{mode}_speed_ratio"] = ratio(h[f"{mode}_drake_ik_median_us"], h[f"{mode}_median_us"])
        h[f"{mode}_p95_ratio"] = ratio(h[f"{mode}_drake_ik_p95_us"], h[f"{mode}_p95_us"])
        for stat in ("median", "p95"):
            h[f"{mode}_cpu_{stat}_ratio"] = ratio(
                h[f"{mode}_drake_ik_cpu_{stat}_us"], h[f"{mode}_cpu_{stat}_us"]
            )
        h[f"{mode}_two_phase_speed_ratio"] = ratio(
            h[f"{mode}_two_phase_median_us"], h[f"{mode}_median_us"]
        )
        h[f"{mode}_two_phase_p95_ratio"] = ratio(h[f"{mode}_two_phase_p95_us"], h[f"{mode}_p95_us"])
        for stat in ("median", "p95"):
            h[f"{mode}_two_phase_cpu_{stat}_ratio"] = ratio(
                h[f"{mode}_two_phase_cpu_{stat}_us"], h[f"{mode}_cpu_{stat}_us"]
            )
    pose = cold.get(("scfabrik", "pose")) or {}
    h["variance_ratio"] = pose.get("variance_ratio_median")
    h["variance_ratio_targets"] = pose.get("variance_ratio_targets")
    h["variance_ratio_two_phase"] = pose.get(f"variance_ratio_{DRAKE_IK_TWO_PHASE}_median")
    h["variance_ratio_two_phase_targets"] = pose.get(f"variance_ratio_{DRAKE_IK_TWO_PHASE}_targets")
    path = _find(R.get("path", []), method="scfabrik")
    h["path_step_median_us"] = _us(path, "warm_step_median_ms")
    h["path_step_cpu_median_us"] = _us(path, "warm_step_cpu_median_ms")
    h["path_max_step_deg"] = None if path is None else path["max_joint_step_deg"]
    h["path_success"] = None if path is None else path["success"]
    scaling = R.get("scaling", [])
    big, small = (
        _find(scaling, method="scfabrik", modules=100),
        _find(scaling, method="scfabrik", modules=10),
    )
    h["scaling_ratio"] = ratio(
        None if big is None else big["time_median_ms"],
        None if small is None else small["time_median_ms"],
    )
    return h


def goal_met(key, value):
    """Whether a headline figure meets its goal (None: no goal, or no figure)."""
    if key not in GOALS or value is None:
        return None
    op, bound = GOALS[key]
    return value >= bound if op == ">=" else value <= bound


def headline_rows(h):
    """The headline table's rows (dicts) from :func:`headline`'s figures."""
    rows = []
    for label, ours, peer, rat, two, rat_two, spec in HEADLINE_ROWS:
        # the shape ratios near 1 keep their third decimal
        ratio_spec = spec if spec == ".3f" else ".3g"
        goal_key = rat if rat in GOALS else ours
        op_bound = GOALS.get(goal_key)
        goal = "-"
        if op_bound is not None:
            op, bound = op_bound
            shown = _pct(bound) if spec == "pct" else f"{bound:g}"
            goal = f"{'ratio ' if goal_key == rat else ''}{op} {shown}"

        def cell(key, fmt=spec):
            v = h.get(key) if key else None
            return _pct(v) if fmt == "pct" else _fmt(v, fmt)

        rows.append(
            {
                "figure": label,
                "scfabrik": cell(ours),
                "drake_ik": cell(peer),
                "ratio": cell(rat, ratio_spec),
                "two_phase": cell(two),
                "ratio_two_phase": cell(rat_two, ratio_spec),
                "goal": goal,
                "met": goal_met(goal_key, h.get(goal_key)),
            }
        )
    return rows


HEADLINE_COLUMNS = [
    ("figure", "figure", "s"),
    ("SCFABRIK", "scfabrik", "s"),
    ("Drake IK + SNOPT", "drake_ik", "s"),
    ("ratio (Drake IK / ours)", "ratio", "s"),
    ("two-phase Drake IK + SNOPT", "two_phase", "s"),
    ("ratio (two-phase / ours)", "ratio_two_phase", "s"),
    ("goal", "goal", "s"),
    ("met", "met", ""),
]


def headline_text(bench):
    """The headline table (markdown), with the set sizes it was measured on."""
    h = headline(bench)
    n = h.get("pose_targets")
    return "\n".join(
        [
            f"### Headline: SCFABRIK against Drake IK + SNOPT, the same {n} cold FK-random "
            "targets per mode (paper arm), measured in this run",
            "",
            f"Drake IK + SNOPT ({DRAKE_IK}, the peer of the goals): InverseKinematics built "
            "once per arm and mode, position + orientation (pointing: angle-between-vectors) "
            "constraints updated per target, one SNOPT feasibility solve from the straight "
            f"arm. Two-phase ({DRAKE_IK_TWO_PHASE}): a program built per solve, a cost "
            "phase then a constraint phase (two SNOPT solves).",
            "",
            "Times in us per solve: wall clock, and the process CPU time (which a loaded "
            "machine's preemption does not inflate). The goals apply to the wall clock.",
            "",
            markdown_table(headline_rows(h), HEADLINE_COLUMNS),
            "",
        ]
    )
