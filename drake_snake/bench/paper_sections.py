"""The bench sections that mirror the paper's experiments: the pipe scenarios tracked
with Alg. 4 (§4.2), Table III (§5.1, Figs. 10-11, 13), Table IV (§5.3) and the roll in
the pipe (§5.4, Figs. 16/18)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.bench import sets
from drake_snake.bench.runner import DRAKE_IK, run_set
from drake_snake.bench.stats import eq6_variance, max_joint_step_deg, signed_max_angle, summarize
from drake_snake.solvers import Status, solve
from drake_snake.tracking import track

__all__ = [
    "PAPER",
    "PIPE_BLIND",
    "PipeCase",
    "load_pipe_scenarios",
    "measured_in_pipe",
    "roll_about_x",
    "section_pipe",
    "section_roll_shapes",
    "section_table_iii",
    "section_table_iv",
]

#: methods whose solver has no pipe/obstacle model (they are reported as measured)
PIPE_BLIND = ("dls", DRAKE_IK, "drake_ik_snopt", "drake_ik_ipopt")
#: the paper's own figures (MATLAB), Tables III and IV
PAPER = {
    "table_iii": {
        "note": "Table III (§5.1): position + pointing, N = 15 iterations, no joint limits",
        "traditional FABRIK (ref. [22])": {"time_s": 0.0243, "max_joint_angle_deg": -170.3464},
        "SCFABRIK": {"time_s": 0.0269, "max_joint_angle_deg": -54.9675},
    },
    "table_iv": {
        "note": "Table IV (§5.3): one pipe target, joint-angle sample variance (Eq. 6)",
        "two-layer (ref. [22])": {"variance_deg2": 24.0217, "time_s": 0.2067},
        "SCFABRIK": {"variance_deg2": 13.9553, "time_s": 0.0436},
    },
}


@dataclass(frozen=True)
class PipeCase:
    """A pipe scenario in the arm's base frame: what the solvers take."""

    name: str
    arm: SnakeArm
    pipe: object
    targets: list  # X_BT, (4, 4) each
    margin: float  # clearance margin (m), the scenario controller's
    kind: str  # the scenario's target kind ("centerline", "roll_in_place", ...)

    @classmethod
    def from_scenario(cls, s):
        arm = s.make_arm()
        X_BW = np.linalg.inv(arm.X_WB)
        targets = [X_BW @ X for X in np.asarray(s.make_targets(), dtype=float)]
        margin = float(s.controller.clearance_margin)
        return cls(s.name, arm, s.make_pipe(), targets, margin, s.targets.kind)


def load_pipe_scenarios(bench):
    """The built-in scenarios that have a pipe, as :class:`PipeCase` (their extra
    obstacles, which the controller sees through SceneGraph, are left out; an
    insertion on a base feed, planned by depth, is not a fixed-base tracking case).
    Having none is an error of the run, not a silent skip."""
    from drake_snake import scenario as sc

    out = []
    for name in sc.builtin_scenario_names():
        s = bench.guarded(f"load scenario {name}", sc.load_scenario, name)
        # an insertion on a base feed is planned by depth, not tracked from a fixed base
        if s is not None and s.pipe is not None and s.targets.kind != "insertion":
            case = bench.guarded(f"scenario {name}", PipeCase.from_scenario, s)
            if case is not None:
                out.append(case)
    if not out:
        bench.errors.append("pipe scenarios: no built-in scenario with a pipe could be loaded")
    return out


def measured_in_pipe(res, arm, pipe, margin):
    """An IkResult solved without the pipe, re-judged as ``solve`` judges with it: the
    exact clearance, and OBSTRUCTED when the target is met only through the wall."""
    clearance = float(pipe.clearance(arm, res.q)[1])
    status = res.status
    if status is Status.CONVERGED and clearance < margin - 1e-9:
        status = Status.OBSTRUCTED
    return replace(res, clearance=clearance, status=status)


def _tracked(arm, X_list, m, pipe, margin):
    blind = m in PIPE_BLIND
    # a method without a pipe model tracks without it (the sub-step fallback of Alg. 4
    # cannot help it), and its answers are measured against the pipe
    t0 = time.perf_counter()
    tr = track(
        arm,
        X_list,
        mode="pose",
        pipe=None if blind else pipe,
        method=m,
        clearance_margin=0.0 if blind else margin,
    )
    return tr, time.perf_counter() - t0


def section_pipe(bench, scenarios):
    """Each pipe scenario tracked by each method (Alg. 4 via track), warm-started."""
    s = bench.sizes
    for case in scenarios:
        name, arm, pipe, margin = case.name, case.arm, case.pipe, case.margin
        full = case.targets if s.pipe_waypoints is None else case.targets[: s.pipe_waypoints]
        for m in bench.methods:
            stride = s.pipe_drake_stride.get(m, 1)
            X_list = full[::stride]
            if stride > 1 and X_list[-1] is not full[-1]:
                X_list = X_list + [full[-1]]
            bench.progress.start(f"pipe {name}, {m}", len(X_list))
            out = bench.timed(f"pipe {name} {m}", _tracked, arm, X_list, m, pipe, margin)
            if out is None:
                continue
            tr, wall = out
            blind = m in PIPE_BLIND
            results = list(tr.results)
            if blind:
                results = [measured_in_pipe(r, arm, pipe, margin) for r in results]
            per = [wall / len(X_list)] * len(X_list)  # track() times the whole run
            row = summarize(results, per, section="pipe", set=name, method=m, mode="pose")
            for k in ("time_median_ms", "time_p95_ms"):
                row[k] = None
            row.update(
                warm=True,
                waypoints=len(X_list),
                stride=stride,
                clearance_margin_mm=1e3 * margin,
                max_joint_step_deg=float(np.degrees(tr.max_joint_step)),
                min_clearance_mm=1e3 * min(r.clearance for r in results),
                substeps=tr.substeps,
                total_s=wall,
                pipe_aware=not blind,
            )
            bench.add("pipe", row)
            clear = row["min_clearance_mm"]
            bench.progress.finish(f"success {100 * row['success']:.1f}%, clearance {clear:.1f} mm")


def section_table_iii(bench):
    """Table III (§5.1, Figs. 10-11): traditional FABRIK vs SCFABRIK (position + pointing)
    on the paper arm without joint limits, and the two-layer method for the full pose;
    Fig. 13 (§5.2): SCFABRIK without and with the +-45 deg limits."""
    s = bench.sizes
    free, limited = sets.free_arm(), SnakeArm.paper()
    # targets within the paper arm's +-45 deg: the same workspace as the other sections
    targets = sets.random_set(free, s.table_iii, sets.SEEDS["table_iii"], sample_arm=limited)
    cases = [
        ("scfabrik", "pointing", "free", free),
        ("fabrik", "pointing", "free", free),
        ("two_layer", "pose", "free", free),
        ("scfabrik", "pose", "free", free),
        ("scfabrik", "pointing", "+-45 deg", limited),
        ("fabrik", "pointing", "+-45 deg", limited),
        ("two_layer", "pose", "+-45 deg", limited),
        ("scfabrik", "pose", "+-45 deg", limited),
    ]
    fig = bench.plots.setdefault("table_iii", {})
    for m, mode, arm_name, arm in cases:
        if m not in bench.methods:
            continue
        bench.progress.start(f"Table III {m} {mode} ({arm_name})", len(targets))
        out = bench.timed(f"table III {m}", run_set, arm, targets, mode, m, False, bench.progress)
        if out is None:
            continue
        results = out[0]
        row = summarize(*out, section="table_iii", set="random", method=m, mode=mode)
        row["arm"] = arm_name
        row["max_joint_angle_first_deg"] = signed_max_angle(results[0].q)
        row["first_success"] = results[0].success
        bench.add("table_iii", row)
        fig[(m, mode, arm_name)] = [r.q for r in results]
        bench.progress.finish(f"success {100 * row['success']:.1f}%")


def _solve_repeated(reps, arm, X, m, pipe, margin):
    times, res = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        res = solve(arm, X, mode="pose", method=m, pipe=pipe, clearance_margin=margin)
        times.append(time.perf_counter() - t0)
    return res, times


def section_table_iv(bench, scenarios):
    """Table IV (§5.3): one pipe target, cold start; Eq. 6 variance and time per method.
    Figs. 16/18 (§5.4): the roll-in-place scenario's shape before and after the roll."""
    if not scenarios:
        bench.errors.append("table IV: no pipe scenario")
        return
    s = bench.sizes
    # the representative target: the last waypoint of the first centerline scenario,
    # the deepest the arm goes into the pipe
    case = next((c for c in scenarios if c.kind == "centerline"), scenarios[0])
    name, arm, pipe, margin = case.name, case.arm, case.pipe, case.margin
    X = case.targets[-1]
    bench.plots["table_iv"] = {"scenario": name, "q": {}}
    for m in bench.methods:
        reps = 1 if m.startswith("drake_ik") else s.table_iv_repeats
        bench.progress.start(f"Table IV {name} last waypoint, {m}", reps)
        out = bench.timed(f"table IV {m}", _solve_repeated, reps, arm, X, m, pipe, margin)
        if out is None:
            continue
        res, times = out
        row = summarize(
            [res] * len(times),
            times,
            section="table_iv",
            set=f"{name} (last waypoint)",
            method=m,
            mode="pose",
        )
        row.update(
            targets=1,
            repeats=reps,
            variance_deg2=eq6_variance(res.q),
            max_joint_angle_deg=signed_max_angle(res.q),
            clearance_mm=1e3 * res.clearance,
            status=res.status.value,
            pipe_aware=m not in PIPE_BLIND,
        )
        bench.add("table_iv", row)
        bench.plots["table_iv"]["q"][m] = res.q
        bench.progress.finish(res.status.value)
    roll = next((c for c in scenarios if c.kind == "roll_in_place"), None)
    if roll is None:
        bench.errors.append("roll shapes: no roll-in-place pipe scenario")
        return
    section_roll_shapes(bench, roll)


def roll_about_x(R_from, R_to):
    """The roll (rad) about the tool x axis that turns R_from's y axis into R_to's (both
    frames sharing their x axis, as the waypoints of a roll in place do)."""
    M = np.asarray(R_from, dtype=float).T @ np.asarray(R_to, dtype=float)
    return math.atan2(M[2, 1], M[1, 1])


def section_roll_shapes(bench, scenario):
    """Figs. 16 and 18 (§5.4): the change of the joint angles when the roll is solved.

    T0 is the 5-DOF solution (position + pointing) of the first roll-in-place
    waypoint, by SCFABRIK, shared by every method so that they start from the same
    shape; T1 is each method's 6-DOF solution (with the roll) of the waypoint whose
    roll differs most from T0's, warm-started from T0.
    """
    arm, pipe, margin, targets = scenario.arm, scenario.pipe, scenario.margin, scenario.targets
    kw = dict(pipe=pipe, clearance_margin=margin)
    r0 = bench.guarded("roll T0", solve, arm, targets[0], mode="pointing", **kw)
    if r0 is None:
        return
    R0 = arm.fk(r0.q)[:3, :3]
    need = [roll_about_x(R0, X[:3, :3]) for X in targets]
    i1 = int(np.argmax(np.abs(need)))
    shapes = {
        "scenario": scenario.name,
        "waypoint": i1,
        "roll_deg": math.degrees(need[i1]),
        "q0": r0.q,
        "t0_success": r0.success,
        "q": {},
    }
    for m in ("two_layer", "scfabrik", "dls"):
        if m not in bench.methods:
            continue
        r1 = bench.guarded(
            f"roll T1 {m}", solve, arm, targets[i1], mode="pose", method=m, q0=r0.q, **kw
        )
        if r1 is None:
            continue
        shapes["q"][m] = r1.q
        bench.add(
            "roll_shapes",
            {
                "section": "roll_shapes",
                "set": f"{scenario.name} (T0 waypoint 0, T1 waypoint {i1})",
                "method": m,
                "roll_deg": math.degrees(need[i1]),
                "status": r1.status.value,
                "success": float(r1.success),
                "max_joint_change_deg": max_joint_step_deg([r1], q_start=r0.q),
                "variance_t0_deg2": eq6_variance(r0.q),
                "variance_t1_deg2": eq6_variance(r1.q),
                "clearance_mm": 1e3 * r1.clearance,
                "pipe_aware": m not in PIPE_BLIND,
            },
        )
    bench.plots["roll_shapes"] = shapes
