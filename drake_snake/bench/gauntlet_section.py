"""The bench's pipe gauntlet (Alg. 4, §4.2, on pipes of :mod:`drake_snake.gauntlet`):
every certified waypoint tracked with :func:`drake_snake.track` per method and mode,
judged by :func:`drake_snake.gauntlet.dense_clearance`, not by the solver's own measure.

Per method and mode: waypoints tracked (converged, reached along the path, see
``TrackResult.tracked``) and clear by the margin, cold starts (the first waypoint)
so, the largest joint step over the dense path, the minimum clearance and the
configurations inside the wall (waypoints and dense path), time per tracking step
(median / p95, the cold start excluded), the extra sub-step solves, and the median
ratio of the Eq. 6 variance to the certifier's least-variance configuration.
The paper arm's gauntlet by default; a corpus chain's (``model``) on its own certified
set, SCFABRIK only (the baselines serve the paper arm's Hooke modules).
"""

from __future__ import annotations

import math
import time

import numpy as np

from drake_snake.bench.paper_sections import PIPE_BLIND
from drake_snake.gauntlet import dense_clearance, load_certified
from drake_snake.solvers import Solver
from drake_snake.solvers.constraints import pack_constraints
from drake_snake.solvers.kinematics import as_c
from drake_snake.solvers.scfabrik import NO_STATUS, clearance_of, decide_status
from drake_snake.tracking import track

__all__ = [
    "GAUNTLET_COLUMNS",
    "GAUNTLET_MARGIN",
    "GAUNTLET_METHODS",
    "QUICK_PIPES",
    "certified_pipes",
    "chosen_pipes",
    "pipe_figures",
    "section_gauntlet",
    "summarise_pipes",
    "warm_fallbacks",
]

#: the clearance margin of the gauntlet's figures (m)
GAUNTLET_MARGIN = 0.005
#: the methods of the gauntlet: SCFABRIK, the baselines, and Drake IK in the full run
GAUNTLET_METHODS = ("scfabrik", "fabrik", "dls", "two_layer", "drake_ik_snopt")
#: how many certified pipes the quick variant tracks (the first ones, families in turn)
QUICK_PIPES = 3
MODES = ("pose", "pointing")
#: (header, key, format) of the gauntlet table
GAUNTLET_COLUMNS = [
    ("method", "method", "s"),
    ("mode", "mode", "s"),
    ("pipes", "pipes", "d"),
    ("waypoints", "waypoints", "d"),
    ("tracked+clear", "ok_frac", "pct"),
    ("pipes all ok", "pipes_all_ok", "d"),
    ("cold clear", "cold_frac", "pct"),
    ("max step deg", "max_step_deg", ".2f"),
    ("pipes >3 deg", "pipes_over_3deg", "d"),
    ("min clear mm", "min_clear_mm", ".1f"),
    ("in wall", "contacts", "d"),
    ("t med ms", "t_med_ms", ".3g"),
    ("t p95 ms", "t_p95_ms", ".3g"),
    ("substeps", "substeps", "d"),
    ("wall ms / wp", "wall_ms_per_wp", ".3g"),
    ("CPU ms / wp", "cpu_ms_per_wp", ".3g"),
    ("var / certified min (Eq. 6)", "var_ratio_median", ".2f"),
    ("pipe-aware", "pipe_aware", ""),
]


def certified_pipes(certified, mode, count=None):
    """Indices of the pipes the certifier went through with a feasible waypoint in
    ``mode``; the first ``count`` of them (all if None)."""
    out = [
        i
        for i in range(len(certified["pipes"]))
        if certified["done"][i] and np.any(certified[mode]["feasible"][i])
    ]
    return out if count is None else out[:count]


def chosen_pipes(certified, mode, count=None, only=None):
    """:func:`certified_pipes` of ``mode`` (the first ``count``), kept to those that
    ``only`` names (None: all): each item a pipe index, a pipe name such as
    "017_double_bend", or a family such as "helix". ValueError for an item that names
    no gauntlet pipe."""
    idx = certified_pipes(certified, mode)
    if only is not None:
        pipes = certified["pipes"]
        keys = [str(k).strip() for k in only if str(k).strip()]

        def names(i):
            return {str(i), pipes[i].name, pipes[i].family}

        known = set().union(*(names(i) for i in range(len(pipes))))
        keys = [str(int(k)) if k.isdigit() else k for k in keys]
        bad = [k for k in keys if k not in known]
        if bad or not keys:
            raise ValueError(f"only must name gauntlet pipes (index, name or family), got {bad}")
        idx = [i for i in idx if names(i) & set(keys)]
    return idx if count is None else idx[:count]


def pipe_figures(arm, pipe, res, margin, q_minvar=None):
    """One pipe's figures from its TrackResult; clearances by ``dense_clearance``;
    with ``q_minvar`` (the certifier's least-variance q per waypoint) the ratio of
    each tracked waypoint's Eq. 6 variance to it."""
    Q = np.array([r.q for r in res.results])
    path = Q if res.path is None or len(res.path) == 0 else np.asarray(res.path)
    steps = np.abs(np.diff(path, axis=0)) if len(path) > 1 else np.zeros((1, arm.nq))
    path_clear = np.array([dense_clearance(arm, pipe, q) for q in path])
    # a result that is its row of the dense path has that row's clearance already
    rows = res.path_index
    clear = np.array(
        [
            path_clear[rows[i]]
            if path is not Q and i < len(rows) and np.array_equal(path[rows[i]], q)
            else dense_clearance(arm, pipe, q)
            for i, q in enumerate(Q)
        ]
    )
    ok = np.array(res.tracked, dtype=bool) & (clear >= margin - 1e-9)
    times = np.asarray(res.step_times, float)
    ratio = np.zeros(0)
    if q_minvar is not None:
        var = np.var(np.degrees(Q), axis=1)
        vmin = np.var(np.degrees(np.asarray(q_minvar)), axis=1)
        keep = ok & np.isfinite(vmin) & (vmin > 0.0)
        ratio = var[keep] / vmin[keep]
    return {
        "var_ratio": ratio,
        "n": len(Q),
        "ok": int(ok.sum()),
        "cold_clear": bool(ok[0]),
        "max_step": float(steps.max()),
        "min_clearance": float(min(clear.min(), path_clear.min())),
        "contacts": _contacts(Q, clear, path, path_clear, res.path_index),
        "times": times[1:],
        "substeps": int(res.substeps),
        "statuses": [r.status.value for r in res.results],
        "events": list(res.events),
        "path_len": len(path),
    }


def _contacts(Q, clear, path, path_clear, path_index):
    """Configurations inside the wall, each counted once: the dense path's, and the
    results' that are not on the path (a result is its row ``path_index[i]``)."""
    if path is Q:
        return int(np.sum(clear < 0.0))
    on_path = [
        i < len(path_index) and np.array_equal(path[path_index[i]], Q[i]) for i in range(len(Q))
    ]
    return int(np.sum(path_clear < 0.0)) + int(np.sum((clear < 0.0) & ~np.array(on_path)))


def summarise_pipes(rows):
    """The table row of one method and mode from its per-pipe figures."""
    n = sum(r["n"] for r in rows)
    times = np.concatenate([r["times"] for r in rows] or [np.zeros(0)])
    ratios = np.concatenate([r["var_ratio"] for r in rows] or [np.zeros(0)])
    events = {}
    for r in rows:
        for e in r["events"]:
            events[e] = events.get(e, 0) + 1
    return {
        "pipes": len(rows),
        "waypoints": n,
        "ok_frac": sum(r["ok"] for r in rows) / n if n else None,
        "pipes_all_ok": sum(r["ok"] == r["n"] for r in rows),
        "cold_frac": float(np.mean([r["cold_clear"] for r in rows])) if rows else None,
        "max_step_deg": math.degrees(max((r["max_step"] for r in rows), default=0.0)),
        "pipes_over_3deg": sum(r["max_step"] > math.radians(3.0) + 1e-9 for r in rows),
        "min_clear_mm": 1e3 * min((r["min_clearance"] for r in rows), default=math.inf),
        "contacts": sum(r["contacts"] for r in rows),
        "t_med_ms": 1e3 * float(np.median(times)) if len(times) else None,
        "t_p95_ms": 1e3 * float(np.percentile(times, 95)) if len(times) else None,
        "substeps": sum(r["substeps"] for r in rows),
        "var_ratio_median": float(np.median(ratios)) if len(ratios) else None,
        "events": events,
    }


def warm_fallbacks(arm, pipe, margin):
    """Compile (or load) the kernels that track() calls from Python only on its
    fallbacks (a joint-space move's clearance, a held waypoint's status and FK), which
    a short warm-up track may never reach, so that no timed step compiles them (the
    paper arm's, or a SerialChain's through its Solver's clearance measure)."""
    if not hasattr(arm, "link_lengths"):
        measure = Solver(arm, mode="pose", pipe=pipe, clearance_margin=margin).clearance_measure()
        c = measure(np.zeros(arm.nq))
        arm.fk(np.zeros(arm.nq))
        decide_status(0.0, 0.0, c, 1e-4, 1e-3, margin, NO_STATUS, False)
        return c
    cons = pack_constraints(arm, pipe, None, margin)
    q = as_c(np.zeros(arm.nq))
    c = float(clearance_of(q, as_c(arm.link_lengths), cons))
    arm.fk(q)
    decide_status(0.0, 0.0, c, 1e-4, 1e-3, margin, NO_STATUS, False)
    return c


def _worst_key(row):
    # fewest waypoints tracked and clear, then the largest step, then the least clearance
    return (row["ok"] - row["n"], -row["max_step"], row["min_clearance"])


def section_gauntlet(
    bench,
    quick,
    certified=None,
    margin=GAUNTLET_MARGIN,
    methods=None,
    only=None,
    count=None,
    model=None,
):
    """The gauntlet table (``bench.rows["gauntlet"]``), the TrackResults and the worst
    case of SCFABRIK for the plot (``bench.plots["gauntlet"]``). Quick: the first
    :data:`QUICK_PIPES` certified pipes and no Drake IK. ``only`` / ``count``: the
    pipes chosen by :func:`chosen_pipes` (a subset for quick comparisons). ``model``:
    a corpus model's certified set (its file in models/corpus/) instead of the paper
    arm's; the arm is the one the set was certified for."""
    cert = load_certified(model=model) if certified is None else certified
    arm = cert["arm"]
    general = cert.get("model") is not None
    if methods is None:
        methods = [m for m in GAUNTLET_METHODS if m in bench.methods]
    if general:
        methods = [m for m in methods if m == "scfabrik"]
    if quick:
        methods = [m for m in methods if not m.startswith("drake_ik")]
    _warm_up(bench, cert, arm, methods, margin)
    store = bench.plots.setdefault("gauntlet", {"tracks": {}, "worst": None, "margin": margin})
    store["certified"] = cert
    for method in methods:
        blind = method in PIPE_BLIND
        for mode in MODES:
            n_pipes = QUICK_PIPES if quick else None
            if count is not None:
                n_pipes = count if n_pipes is None else min(n_pipes, count)
            idx = chosen_pipes(cert, mode, n_pipes, only)
            bench.progress.start(f"gauntlet {method} {mode}", len(idx))
            t0 = time.perf_counter()
            rows, tracks, wall, cpu = _track_pipes(bench, cert, method, mode, idx, margin)
            if not rows:
                continue
            s = summarise_pipes(rows)
            s.update(
                section="gauntlet",
                arm=cert.get("model") or "paper arm",
                method=method,
                mode=mode,
                margin_mm=1e3 * margin,
                pipe_aware=not blind,
                total_s=time.perf_counter() - t0,
                # the whole track() calls (cold starts included) per waypoint: the
                # process CPU beside the wall time shows how much the load took
                wall_ms_per_wp=1e3 * wall / max(1, s["waypoints"]),
                cpu_ms_per_wp=1e3 * cpu / max(1, s["waypoints"]),
                per_pipe=[
                    {
                        k: v
                        for k, v in r.items()
                        if k not in ("times", "events", "statuses", "var_ratio")
                    }
                    for r in rows
                ],
            )
            bench.add("gauntlet", s)
            store["tracks"][(method, mode)] = tracks
            if method == "scfabrik":
                _keep_worst(store, mode, rows, tracks)
            bench.progress.finish(f"tracked+clear {100 * (s['ok_frac'] or 0):.1f}%")
    return bench.rows.get("gauntlet", [])


def _warm_up(bench, cert, arm, methods, margin):
    """Compile (or load) every kernel the methods use before anything is timed."""
    first = certified_pipes(cert, "pose", 1)
    for method in methods:
        for mode in MODES if first else ():
            gp = cert["pipes"][first[0]]
            pipe = gp.pipe()
            kw = dict(mode=mode, method=method, clearance_margin=0.0)
            bench.guarded(f"gauntlet warm-up {method}", track, arm, gp.targets(pipe)[:2], **kw)
            bench.guarded(
                f"gauntlet warm-up {method} pipe", track, arm, gp.targets(pipe)[:2], pipe=pipe, **kw
            )
    if first:
        gp = cert["pipes"][first[0]]
        bench.guarded("gauntlet warm-up fallbacks", warm_fallbacks, arm, gp.pipe(), margin)


def _track_pipes(bench, cert, method, mode, idx, margin):
    """(per-pipe figures, (index, TrackResult) pairs, wall s, CPU s) of one method and mode."""
    arm = cert["arm"]
    blind = method in PIPE_BLIND
    rows, tracks = [], []
    wall = cpu = 0.0
    for i in idx:
        gp = cert["pipes"][i]
        feas = cert[mode]["feasible"][i]
        pipe = gp.pipe()
        X = gp.targets(pipe)[feas]
        w0, c0 = time.perf_counter(), time.process_time()
        res = bench.timed(
            f"gauntlet {method} {mode} {gp.name}",
            track,
            arm,
            X,
            mode=mode,
            pipe=None if blind else pipe,
            method=method,
            clearance_margin=0.0 if blind else margin,
        )
        wall += time.perf_counter() - w0
        cpu += time.process_time() - c0
        bench.progress.step()
        if res is None:
            continue
        q_minvar = cert[mode]["q_minvar"][i][feas] if cert.get("polished", True) else None
        fig = pipe_figures(arm, pipe, res, margin, q_minvar)
        fig.update(pipe=gp.name, index=i, family=gp.family)
        rows.append(fig)
        tracks.append((i, res))
    return rows, tracks, wall, cpu


def _keep_worst(store, mode, rows, tracks):
    """Keep SCFABRIK's worst pipe so far (by :func:`_worst_key`) in ``store["worst"]``."""
    w = min(range(len(rows)), key=lambda k: _worst_key(rows[k]))
    prev = store["worst"]
    if prev is None or _worst_key(rows[w]) < _worst_key(prev["row"]):
        i, res = tracks[w]
        store["worst"] = {"mode": mode, "row": rows[w], "res": res, "index": i}
