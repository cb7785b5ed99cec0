"""``drake-snake bench`` (issue 6): every method on the same targets, in the paper's tables.

Sections, each with fixed seeds:

- ``random``: pose targets by FK of joint vectors uniform within the paper arm's
  +-45 deg limits, solved cold (straight start);
- ``path``: a smooth path of poses (FK of a slow joint-space sinusoid), each step
  warm-started from the previous solution;
- ``pipe``: the built-in pipe scenarios, tracked with :func:`drake_snake.tracking.track`
  (methods that ignore the pipe are run with it all the same, so that their
  clearance and OBSTRUCTED status are reported as they are);
- ``scaling``: solve time against the module count;
- ``table_iii`` / ``table_iv``: the paper's Tables III and IV (§5.1, §5.3) with the
  paper's figures beside ours.

Success is ``IkResult.success`` at 0.01 mm / 0.01 deg. Shape figures (max joint
angle, Eq. 6 variance) are over the successful solves only; times over all.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import logging
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from drake_snake.arm import SnakeArm
from drake_snake.solvers import MODES, Status, solve

__all__ = [
    "ALL_METHODS",
    "FULL",
    "PAPER",
    "QUICK",
    "Sizes",
    "eq6_variance",
    "machine_info",
    "main",
    "random_set",
    "run_set",
    "smooth_path",
    "summarize",
]

#: every method of the comparison, in table order
ALL_METHODS = ("scfabrik", "fabrik", "two_layer", "dls", "drake_ik_snopt", "drake_ik_ipopt")
#: the methods of the module-count sweep
SCALING_METHODS = ("scfabrik", "fabrik", "dls")
MODULE_COUNTS = (5, 10, 20, 50, 100)
DRAKE_METHODS = ("drake_ik_snopt", "drake_ik_ipopt")
#: methods whose solver has no pipe/obstacle model (they are reported as measured)
PIPE_BLIND = ("dls", "drake_ik_snopt", "drake_ik_ipopt")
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
DEFAULT_OUT = Path("docs") / "bench"
SEED_RANDOM = 100
SEED_PATH = 11
SEED_TABLE_III = 300
SEED_SCALING = 500


@dataclass(frozen=True)
class Sizes:
    """How many targets each section uses; Drake IK (tens of ms per solve) gets fewer."""

    random: int
    random_drake: dict
    path_steps: int
    path_drake_steps: dict
    pipe_waypoints: int | None  # None: all of a scenario's waypoints
    pipe_drake_stride: dict  # Drake IK tracks every k-th waypoint (and the last)
    table_iii: int
    table_iv_repeats: int
    scaling: int
    module_counts: tuple = MODULE_COUNTS


QUICK = Sizes(
    random=12,
    random_drake={"drake_ik_snopt": 3, "drake_ik_ipopt": 2},
    path_steps=8,
    path_drake_steps={"drake_ik_snopt": 4, "drake_ik_ipopt": 2},
    pipe_waypoints=4,
    pipe_drake_stride={"drake_ik_snopt": 2, "drake_ik_ipopt": 4},
    table_iii=10,
    table_iv_repeats=1,
    scaling=1,
)
FULL = Sizes(
    random=1000,
    random_drake={"drake_ik_snopt": 200, "drake_ik_ipopt": 100},
    path_steps=200,
    path_drake_steps={"drake_ik_snopt": 200, "drake_ik_ipopt": 30},
    pipe_waypoints=None,
    pipe_drake_stride={"drake_ik_snopt": 2, "drake_ik_ipopt": 10},
    table_iii=300,
    table_iv_repeats=20,
    scaling=20,
)


# ---------------------------------------------------------------------- target sets
def random_set(arm, count, seed, sample_arm=None):
    """Tool poses X_BT of joint vectors uniform within ``sample_arm``'s limits (default
    ``arm``'s): reachable by construction."""
    src = arm if sample_arm is None else sample_arm
    rng = np.random.default_rng(seed)
    Q = rng.uniform(src.q_lower, src.q_upper, size=(count, src.nq))
    return [arm.fk(q) for q in Q]


def smooth_path(arm, steps, seed=SEED_PATH):
    """A smooth tool path: FK of a slow joint-space sinusoid within 60 % of the limits."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, arm.nq)
    freq = rng.uniform(0.5, 1.5, arm.nq)
    t = np.linspace(0.0, 2 * np.pi, steps)
    mid = 0.5 * (arm.q_upper + arm.q_lower)
    amp = 0.6 * 0.5 * (arm.q_upper - arm.q_lower)
    return [arm.fk(mid + amp * np.sin(freq * ti + phase)) for ti in t]


def free_arm(n_modules=10, link_length=0.2, link_radius=0.0275):
    """The paper's arm without joint limits (§5.1 compares the methods this way)."""
    return SnakeArm(n_modules, link_length, link_radius, -math.pi, math.pi)


def scaling_arm(n_modules):
    """An arm of ``n_modules`` 0.2 m modules with the paper's radius and +-45 deg limits."""
    lim = math.radians(45.0)
    return SnakeArm(n_modules, 0.2, 0.0275, -lim, lim)


# ---------------------------------------------------------------------- measuring
def eq6_variance(q):
    """Joint-angle sample variance of the paper's Eq. 6 (divides by n), in deg^2."""
    return float(np.var(np.degrees(np.asarray(q, dtype=float))))


def signed_max_angle(q):
    """The joint angle of largest magnitude, with its sign (deg), as Table III reports it."""
    d = np.degrees(np.asarray(q, dtype=float))
    return float(d[int(np.argmax(np.abs(d)))])


def run_set(arm, targets, mode, method, warm=False, progress=None, **options):
    """Solve each target (warm: from the previous solution); (results, seconds per solve)."""
    results, times = [], []
    q_prev = None
    for X in targets:
        t0 = time.perf_counter()
        res = solve(arm, X, mode=mode, method=method, q0=q_prev if warm else None, **options)
        times.append(time.perf_counter() - t0)
        results.append(res)
        if warm:
            q_prev = res.q
        if progress is not None:
            progress.step()
    return results, times


def _stat(values, fn):
    return float(fn(values)) if len(values) else None


def summarize(results, times, **labels):
    """One table row from a set's IkResults and per-solve times (s)."""
    ok = [r for r in results if r.success]
    pe = np.array([r.position_error for r in results]) * 1e3
    oe = np.degrees([r.orientation_error for r in results])
    t = np.asarray(times, dtype=float) * 1e3
    row = dict(labels)
    row.update(
        targets=len(results),
        success=float(np.mean([r.success for r in results])) if results else None,
        pos_err_median_mm=_stat(pe, np.median),
        pos_err_max_mm=_stat(pe, np.max),
        ori_err_median_deg=_stat(oe, np.median),
        ori_err_max_deg=_stat(oe, np.max),
        time_median_ms=_stat(t, np.median),
        time_p95_ms=_stat(t, lambda v: np.percentile(v, 95)),
        time_mean_ms=_stat(t, np.mean),
        iterations_median=_stat([r.iterations for r in results], np.median),
        max_abs_q_median_deg=_stat([np.degrees(np.max(np.abs(r.q))) for r in ok], np.median),
        max_abs_q_worst_deg=_stat([np.degrees(np.max(np.abs(r.q))) for r in ok], np.max),
        variance_median_deg2=_stat([eq6_variance(r.q) for r in ok], np.median),
    )
    return row


def max_joint_step_deg(results):
    """Largest change of any joint between consecutive results (deg)."""
    if len(results) < 2:
        return 0.0
    Q = np.array([r.q for r in results])
    return float(np.degrees(np.max(np.abs(np.diff(Q, axis=0)))))


# ---------------------------------------------------------------------- progress
class Progress:
    """A one-line progress display on stderr (a line per task when not a terminal)."""

    def __init__(self, stream=None, enabled=True):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.tty = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t_start = time.perf_counter()
        self.label, self.total, self.done, self.t_task = "", 0, 0, 0.0

    def start(self, label, total):
        self.label, self.total, self.done = label, total, 0
        self.t_task = time.perf_counter()
        self._show(final=False)

    def step(self, k=1):
        self.done += k
        if self.tty and (self.done == self.total or self.done % max(1, self.total // 50) == 0):
            self._show(final=False)

    def finish(self, summary=""):
        self.done = self.total
        self._show(final=True, summary=summary)

    def _show(self, final, summary=""):
        if not self.enabled:
            return
        el = time.perf_counter() - self.t_start
        task = time.perf_counter() - self.t_task
        text = f"[bench {el:6.1f} s] {self.label}: {self.done}/{self.total} ({task:.1f} s)"
        if summary:
            text += f"  {summary}"
        if self.tty:
            end = "\n" if final else ""
            self.stream.write("\r\x1b[2K" + text + end)
        elif final or self.done == 0:
            self.stream.write(text + "\n")
        self.stream.flush()


# ---------------------------------------------------------------------- the machine
def machine_info():
    """CPU model, cores, load, Python and library versions, git commit, date (UTC)."""
    import importlib.metadata as md

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for pkg in ("drake", "numpy", "numba", "matplotlib"):
        try:
            versions[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            versions[pkg] = None
    commit, dirty = _git("rev-parse", "--short", "HEAD"), _git("status", "--porcelain", "-uno")
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "platform": platform.platform(),
        "python": platform.python_version(),
        **versions,
        "git_commit": commit or None,
        # tracked files with uncommitted changes when the run started (others' work)
        "git_modified_files": len(dirty.splitlines()) if commit else None,
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M"),
    }


def _git(*args):
    try:
        return subprocess.run(
            ["git", *args],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


# ---------------------------------------------------------------------- sections
@dataclass
class Bench:
    """The state of one run: sizes, methods, progress, rows and data for the plots."""

    sizes: Sizes
    methods: tuple
    progress: Progress
    rows: dict = field(default_factory=dict)
    plots: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    errors: list = field(default_factory=list)

    def add(self, section, row):
        self.rows.setdefault(section, []).append(row)

    def guarded(self, what, fn, *args, **kwargs):
        """Run one measurement; an exception is reported (stderr, JSON), not fatal."""
        try:
            return fn(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - a broken method must not hide the others
            msg = f"{what}: {type(exc).__name__}: {exc}"
            print(f"drake-snake bench: error in {msg}", file=sys.stderr)
            self.errors.append(msg)
            return None


def warm_up(bench):
    """First calls compile the numba kernels (or load their cache) and build Drake's plant;
    their time is recorded but kept out of the tables."""
    arm = SnakeArm.paper()
    X = arm.fk(np.full(arm.nq, 0.1))
    first = {}
    bench.progress.start("warm-up (compile / cache load)", len(bench.methods))
    for m in bench.methods:
        t0 = time.perf_counter()
        for mode in MODES:
            bench.guarded(f"warm-up {m}", solve, arm, X, mode=mode, method=m)
        first[m] = time.perf_counter() - t0
        bench.progress.step()
    bench.progress.finish()
    bench.notes.append(
        "first-call seconds (compile or cache load, all three modes): "
        + ", ".join(f"{m} {t:.2f}" for m, t in first.items())
    )
    return first


def section_random(bench):
    """Cold-start pose targets on the paper arm (and pointing for the FABRIK family)."""
    arm = SnakeArm.paper()
    s = bench.sizes
    targets = random_set(arm, s.random, SEED_RANDOM)
    for m in bench.methods:
        n = s.random_drake.get(m, s.random)
        bench.progress.start(f"random pose, {m}", n)
        out = bench.guarded(
            f"random {m}", run_set, arm, targets[:n], "pose", m, False, bench.progress
        )
        if out is None:
            continue
        row = summarize(*out, section="random", set="random", method=m, mode="pose")
        bench.add("random", row)
        bench.progress.finish(f"success {100 * row['success']:.1f}%")
        if m in ("scfabrik", "fabrik", "two_layer", "dls", "drake_ik_snopt"):
            # the first target is the representative one of the joint-angle plot
            bench.plots.setdefault("random_first", {})[m] = (out[0][0].q, out[0][0].success)
    bench.plots["random_first_target"] = targets[0]


def section_path(bench):
    """A smooth pose path, warm-started from the previous step (as a controller would)."""
    arm = SnakeArm.paper()
    s = bench.sizes
    path = smooth_path(arm, s.path_steps)
    for m in bench.methods:
        n = s.path_drake_steps.get(m, s.path_steps)
        bench.progress.start(f"path (warm), {m}", n)
        out = bench.guarded(f"path {m}", run_set, arm, path[:n], "pose", m, True, bench.progress)
        if out is None:
            continue
        row = summarize(*out, section="path", set="path", method=m, mode="pose", warm=True)
        row["max_joint_step_deg"] = max_joint_step_deg(out[0])
        bench.add("path", row)
        bench.progress.finish(f"success {100 * row['success']:.1f}%")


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
    obstacles, which the controller sees through SceneGraph, are left out)."""
    try:
        from drake_snake import scenario as sc
    except ImportError:
        bench.notes.append("pipe scenarios skipped: drake_snake.scenario is not available")
        return []
    out = []
    for name in sc.builtin_scenario_names():
        s = bench.guarded(f"load scenario {name}", sc.load_scenario, name)
        if s is not None and s.pipe is not None:
            out.append(PipeCase.from_scenario(s))
    if not out:
        bench.notes.append("pipe scenarios skipped: no built-in scenario with a pipe")
    return out


def section_pipe(bench, scenarios):
    """Each pipe scenario tracked by each method (Alg. 4 via track), warm-started."""
    from drake_snake.tracking import track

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
            blind = m in PIPE_BLIND
            t0 = time.perf_counter()
            # a method without a pipe model tracks without it (the sub-step fallback of
            # Alg. 4 cannot help it), and its answers are measured against the pipe
            tr = bench.guarded(
                f"pipe {name} {m}",
                track,
                arm,
                X_list,
                mode="pose",
                pipe=None if blind else pipe,
                method=m,
                clearance_margin=0.0 if blind else margin,
            )
            wall = time.perf_counter() - t0
            if tr is None:
                continue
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


def measured_in_pipe(res, arm, pipe, margin):
    """An IkResult solved without the pipe, re-judged as ``solve`` judges with it: the
    exact clearance, and OBSTRUCTED when the target is met only through the wall."""
    clearance = float(pipe.clearance(arm, res.q)[1])
    status = res.status
    if status is Status.CONVERGED and clearance < margin - 1e-9:
        status = Status.OBSTRUCTED
    return replace(res, clearance=clearance, status=status)


def section_scaling(bench):
    """Pose-mode solve time against the module count (0.2 m links, +-45 deg)."""
    s = bench.sizes
    methods = [m for m in SCALING_METHODS if m in bench.methods]
    for n in s.module_counts:
        arm = scaling_arm(n)
        targets = random_set(arm, s.scaling, SEED_SCALING + n)
        for m in methods:
            bench.progress.start(f"scaling {n} modules, {m}", len(targets))
            # one solve first: a new arm size is a new kernel specialization for no one,
            # but Drake-free methods still touch caches; keep it out of the times
            bench.guarded(f"scaling warm-up {m}", solve, arm, targets[0], mode="pose", method=m)
            out = bench.guarded(
                f"scaling {n} {m}", run_set, arm, targets, "pose", m, False, bench.progress
            )
            if out is None:
                continue
            row = summarize(*out, section="scaling", set=f"{n} modules", method=m, mode="pose")
            row["modules"] = n
            bench.add("scaling", row)
            bench.progress.finish(f"{row['time_median_ms']:.2f} ms median")


def section_table_iii(bench):
    """Table III (§5.1, Figs. 10-11): traditional FABRIK vs SCFABRIK (position + pointing)
    on the paper arm without joint limits, and the two-layer method for the full pose;
    Fig. 13 (§5.2): SCFABRIK without and with the +-45 deg limits."""
    s = bench.sizes
    free, limited = free_arm(), SnakeArm.paper()
    # targets within the paper arm's +-45 deg: the same workspace as the other sections
    targets = random_set(free, s.table_iii, SEED_TABLE_III, sample_arm=limited)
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
        out = bench.guarded(f"table III {m}", run_set, arm, targets, mode, m, False, bench.progress)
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


def section_table_iv(bench, scenarios):
    """Table IV (§5.3): one pipe target, cold start; Eq. 6 variance and time per method.
    Figs. 16/18 (§5.4): the roll-in-place scenario's shape before and after the roll."""
    if not scenarios:
        return
    s = bench.sizes
    # the representative target: the last waypoint of the first centerline scenario,
    # the deepest the arm goes into the pipe
    case = next((c for c in scenarios if c.kind == "centerline"), scenarios[0])
    name, arm, pipe, margin = case.name, case.arm, case.pipe, case.margin
    X = case.targets[-1]
    bench.plots["table_iv"] = {"scenario": name, "q": {}}
    for m in bench.methods:
        reps = 1 if m in DRAKE_METHODS else s.table_iv_repeats
        bench.progress.start(f"Table IV {name} last waypoint, {m}", reps)
        times, res = [], None
        for _ in range(reps):
            t0 = time.perf_counter()
            res = bench.guarded(
                f"table IV {m}",
                solve,
                arm,
                X,
                mode="pose",
                method=m,
                pipe=pipe,
                clearance_margin=margin,
            )
            times.append(time.perf_counter() - t0)
            bench.progress.step()
            if res is None:
                break
        if res is None:
            continue
        row = summarize(
            [res], times, section="table_iv", set=f"{name} (last waypoint)", method=m, mode="pose"
        )
        row.update(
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
    if roll is not None:
        section_roll_shapes(bench, roll)


def section_roll_shapes(bench, scenario):
    """Figs. 16 and 18 (§5.4): the change of the joint angles when the roll is solved.

    T0 is the 5-DOF solution (position + pointing) of the first roll-in-place
    waypoint, by SCFABRIK, shared by every method so that they start from the same
    shape; T1 is each method's 6-DOF solution (with the roll) of the waypoint whose
    roll differs most from T0's, warm-started from T0.
    """
    from drake_snake.solvers.kinematics import as_c, signed_roll

    arm, pipe, margin, targets = scenario.arm, scenario.pipe, scenario.margin, scenario.targets
    kw = dict(pipe=pipe, clearance_margin=margin)
    r0 = bench.guarded("roll T0", solve, arm, targets[0], mode="pointing", **kw)
    if r0 is None:
        return
    R0 = as_c(arm.fk(r0.q)[:3, :3])
    # the roll each waypoint needs from T0's tool frame (all share the pointing)
    need = [signed_roll(R0, as_c(X[:3, :3])) for X in targets]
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
                "max_joint_change_deg": float(np.degrees(np.max(np.abs(r1.q - r0.q)))),
                "variance_t0_deg2": eq6_variance(r0.q),
                "variance_t1_deg2": eq6_variance(r1.q),
                "clearance_mm": 1e3 * r1.clearance,
                "pipe_aware": m not in PIPE_BLIND,
            },
        )
    bench.plots["roll_shapes"] = shapes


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
    out = []
    if R.get("random"):
        out += [
            "### Random reachable pose targets (paper arm, q uniform in +-45 deg, cold start)",
            "",
            markdown_table(R["random"], MAIN_COLUMNS),
            "",
        ]
    if R.get("path"):
        cols = MAIN_COLUMNS + [("max step deg", "max_joint_step_deg", ".2f")]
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
    for m in DRAKE_METHODS + ("dls", "two_layer"):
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


def write_outputs(bench, out_dir, machine, elapsed, quick):
    """bench.json (everything), bench.csv (one row per measurement), tables.md."""
    out_dir.mkdir(parents=True, exist_ok=True)
    doc = {
        "command": "drake-snake bench" + (" --quick" if quick else ""),
        "quick": quick,
        "machine": machine,
        "elapsed_s": elapsed,
        "methods": list(bench.methods),
        "sizes": asdict(bench.sizes),
        "seeds": {
            "random": SEED_RANDOM,
            "path": SEED_PATH,
            "table_iii": SEED_TABLE_III,
            "scaling": SEED_SCALING,
        },
        "tolerances": {"position_m": 1e-5, "orientation_deg": 0.01},
        "paper": PAPER,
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


# ---------------------------------------------------------------------- plots
#: the paper's colours: blue for the reference method, red for the proposed one
COLORS = {
    "scfabrik": "tab:red",
    "fabrik": "tab:blue",
    "two_layer": "tab:cyan",
    "dls": "tab:green",
    "drake_ik_snopt": "tab:purple",
    "drake_ik_ipopt": "tab:brown",
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _joint_axes(ax, nq, title):
    ax.axhline(0.0, color="0.8", lw=0.8)
    ax.set_xlabel("joint index (odd: yaw, even: pitch)")
    ax.set_ylabel("joint angle [deg]")
    ax.set_xticks(range(1, nq + 1, max(1, nq // 10)))
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)


def _plot_q(ax, q, label, color, style="-o"):
    q = np.degrees(np.asarray(q))
    ax.plot(np.arange(1, q.size + 1), q, style, ms=3.5, lw=1.4, color=color, label=label)


def draw_plots(bench, out_dir):
    """The PNGs: Figs. 11, 13, 16/18-like joint-angle plots, the pipe target, scaling."""
    plt = _pyplot()
    written = []
    t3 = bench.plots.get("table_iii", {})
    # Fig. 11: traditional vs improved, position + pointing, no limits, target 1
    if ("fabrik", "pointing", "free") in t3 and ("scfabrik", "pointing", "free") in t3:
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for m, label in (("fabrik", "traditional FABRIK"), ("scfabrik", "SCFABRIK")):
            q = t3[(m, "pointing", "free")][0]
            _plot_q(axes[0], q, f"{label} (max {signed_max_angle(q):.1f} deg)", COLORS[m])
        _joint_axes(axes[0], 20, "Fig. 11-like: position + pointing, no joint limits, target 1")
        axes[0].legend(fontsize=8)
        first = bench.plots.get("random_first", {})
        for m, (q, ok) in first.items():
            label = f"{m} ({'solved' if ok else 'not solved'})"
            _plot_q(axes[1], q, label, COLORS[m], "-o" if m == "scfabrik" else "-.")
        _joint_axes(axes[1], 20, "full pose, +-45 deg limits, random-set target 1")
        axes[1].legend(fontsize=8)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "fig11_joint_angles.png", plt))
    # Fig. 13: without vs with joint-limit avoidance (§4.1, in the shared passes); the
    # target where the traditional method without limits bends most
    fa, fb = ("fabrik", "pointing", "free"), ("fabrik", "pointing", "+-45 deg")
    sb = ("scfabrik", "pointing", "+-45 deg")
    if fa in t3 and fb in t3:
        i = int(np.argmax([np.max(np.abs(q)) for q in t3[fa]]))
        fig, ax = plt.subplots(figsize=(7, 4))
        _plot_q(ax, t3[fa][i], "traditional FABRIK, no joint limits", "tab:blue")
        _plot_q(ax, t3[fb][i], "traditional FABRIK, +-45 deg (limit avoidance)", "tab:red")
        if sb in t3:
            _plot_q(ax, t3[sb][i], "SCFABRIK, +-45 deg", "0.4", "--s")
        ax.axhspan(-45, 45, color="tab:red", alpha=0.06)
        _joint_axes(ax, t3[fa][i].size, f"Fig. 13-like: position + pointing, target {i + 1}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "fig13_joint_limits.png", plt))
    # Figs. 16 and 18: the roll in the pipe, before (T0, 5 DOF) and after (T1, 6 DOF)
    roll = bench.plots.get("roll_shapes")
    if roll and roll["q"]:
        ms = list(roll["q"])
        fig, axes = plt.subplots(1, len(ms), figsize=(5.2 * len(ms), 4), squeeze=False)
        rows = {r["method"]: r for r in bench.rows.get("roll_shapes", [])}
        for ax, m in zip(axes[0], ms, strict=True):
            r = rows[m]
            _plot_q(ax, roll["q0"], "T0: position + pointing (SCFABRIK)", "tab:blue")
            _plot_q(
                ax, roll["q"][m], f"T1: + roll {roll['roll_deg']:.0f} deg, {r['status']}", "tab:red"
            )
            fig_no = {"two_layer": "Fig. 16-like: ", "scfabrik": "Fig. 18-like: "}.get(m, "")
            title = (
                f"{fig_no}{m}, {roll['scenario']}\nlargest joint change "
                f"{r['max_joint_change_deg']:.1f} deg, clearance {r['clearance_mm']:.1f} mm"
            )
            _joint_axes(ax, roll["q0"].size, title)
            ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "fig16_18_roll_in_pipe.png", plt))
    # Table IV target: every method's joint angles
    t4 = bench.plots.get("table_iv")
    if t4 and t4["q"]:
        fig, ax = plt.subplots(figsize=(7, 4))
        for m, q in t4["q"].items():
            _plot_q(
                ax,
                q,
                f"{m} (var {eq6_variance(q):.1f} deg2)",
                COLORS[m],
                "-o" if m == "scfabrik" else "-.",
            )
        _joint_axes(
            ax,
            next(iter(t4["q"].values())).size,
            f"Table IV target: {t4['scenario']}, last waypoint, cold start",
        )
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "table_iv_pipe_target.png", plt))
    # scaling curve
    rows = bench.rows.get("scaling", [])
    if rows:
        fig, ax = plt.subplots(figsize=(6.5, 4))
        for m in SCALING_METHODS:
            rs = [r for r in rows if r["method"] == m]
            if not rs:
                continue
            n = [r["modules"] for r in rs]
            t = [r["time_median_ms"] for r in rs]
            ax.loglog(n, t, "-o", color=COLORS[m], label=m)
            for x, y, r in zip(n, t, rs, strict=True):
                ax.annotate(
                    f"{100 * r['success']:.0f}%",
                    (x, y),
                    textcoords="offset points",
                    xytext=(4, 4),
                    fontsize=7,
                    color=COLORS[m],
                )
        from matplotlib.ticker import NullFormatter, ScalarFormatter

        every = [r["time_median_ms"] for r in rows if r["time_median_ms"]]
        ticks = [
            t
            for t in (0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500)
            if min(every) / 1.5 <= t <= max(every) * 1.5
        ]
        ax.set_yticks(ticks)
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.set_xticks(list(bench.sizes.module_counts))
        ax.set_xlabel("modules (2 joints each)")
        ax.set_ylabel("median time per pose solve [ms]")
        ax.set_title("Scaling, pose mode (labels: success rate)", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.tight_layout()
        written.append(_save(fig, out_dir / "scaling.png", plt))
    return written


def _save(fig, path, plt):
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------- main
def build_parser():
    p = argparse.ArgumentParser(
        prog="drake-snake bench",
        description="Every IK method on the same targets: tables like the paper's III/IV, plots.",
    )
    p.add_argument("--quick", action="store_true", help="small sets (well under a minute)")
    p.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default docs/bench)")
    p.add_argument(
        "--methods",
        default=",".join(ALL_METHODS),
        help="comma-separated subset of: " + ", ".join(ALL_METHODS),
    )
    p.add_argument("--no-plots", action="store_true", help="tables and data only")
    p.add_argument("--no-progress", action="store_true", help="no progress display on stderr")
    return p


def main(argv=None):
    """Run the benchmark; print the tables, write JSON/CSV/markdown and PNGs. Returns 0."""
    args = build_parser().parse_args(argv)
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    bad = [m for m in methods if m not in ALL_METHODS]
    if bad or not methods:
        raise ValueError(f"--methods must be a subset of {', '.join(ALL_METHODS)}, got {bad}")
    # Drake's solvers log a warning per failed solve; pydrake sets its logger up on
    # import, so import it before quietening it
    if any(m in DRAKE_METHODS for m in methods):
        import pydrake.common  # noqa: F401

        logging.getLogger("drake").setLevel(logging.ERROR)
    sizes = QUICK if args.quick else FULL
    bench = Bench(sizes=sizes, methods=methods, progress=Progress(enabled=not args.no_progress))
    out_dir = Path(args.out)
    t0 = time.perf_counter()
    machine = machine_info()
    warm_up(bench)
    section_random(bench)
    section_path(bench)
    scenarios = load_pipe_scenarios(bench)
    section_pipe(bench, scenarios)
    section_table_iii(bench)
    section_table_iv(bench, scenarios)
    section_scaling(bench)
    elapsed = time.perf_counter() - t0
    machine["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    sizes_note = (
        f"Drake IK runs on fewer targets (random: {sizes.random_drake}, path: "
        f"{sizes.path_drake_steps}, pipe: every k-th waypoint {sizes.pipe_drake_stride}) to fit "
        "the time budget"
    )
    bench.notes.append(sizes_note)
    write_outputs(bench, out_dir, machine, elapsed, args.quick)
    if not args.no_plots:
        draw_plots(bench, out_dir)
    print(
        f"drake-snake bench{' --quick' if args.quick else ''}: {elapsed:.0f} s on "
        f"{machine['cpu']} ({machine['cores']} cores, load {machine['load_average']}), "
        f"Python {machine['python']}, drake {machine['drake']}, numpy {machine['numpy']}, "
        f"numba {machine['numba']}"
    )
    print()
    print(tables_text(bench))
    for n in bench.notes:
        print(f"note: {n}")
    for e in bench.errors:
        print(f"error: {e}")
    print(
        f"wrote {out_dir}/bench.json, bench.csv, tables.md" + ("" if args.no_plots else ", *.png")
    )
    return 0
