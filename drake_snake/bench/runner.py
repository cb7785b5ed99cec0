"""The bench's runner: the state of one run, the warm-up, the timed loops, and the
sections on the paper arm (cold targets per mode, the warm path, the all-methods set,
the module-count sweep).

Only the public API is used: :func:`drake_snake.solve` (or ``drake_snake.Solver`` for
the SCFABRIK hot loop, where the package has one), :class:`drake_snake.SnakeArm`,
:class:`drake_snake.Pipe`, :func:`drake_snake.track`.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import drake_snake
from drake_snake.arm import SnakeArm
from drake_snake.bench import sets
from drake_snake.bench.stats import (
    eq6_variance,
    max_abs_q_deg,
    max_joint_step_deg,
    median,
    summarize,
)
from drake_snake.progress import Progress
from drake_snake.solvers import MODES, solve

__all__ = [
    "ALL_METHODS",
    "DRAKE_IK",
    "DRAKE_IK_PEERS",
    "DRAKE_IK_TWO_PHASE",
    "Bench",
    "compiled_kernels",
    "run_set",
    "section_cold",
    "section_path",
    "section_random",
    "section_scaling",
    "solver_for",
    "warm_up",
]

#: every method of the all-methods tables, in table order
ALL_METHODS = (
    "scfabrik", "fabrik", "two_layer", "dls", "drake_ik_lean", "drake_ik_snopt", "drake_ik_ipopt",
)  # fmt: skip
#: the peer of the headline ratios: Drake's InverseKinematics + SNOPT as a Drake user
#: writes it (one feasibility solve on a program built once per arm and mode)
DRAKE_IK = "drake_ik_lean"
#: the second headline peer: the two-phase "cost+points" Drake IK + SNOPT (two solves,
#: a program built per solve; it succeeds more often, at a higher cost)
DRAKE_IK_TWO_PHASE = "drake_ik_snopt"
#: both Drake IK peers of the headline, the ratio's first
DRAKE_IK_PEERS = (DRAKE_IK, DRAKE_IK_TWO_PHASE)
#: the methods of the module-count sweep
SCALING_METHODS = ("scfabrik", "fabrik", "dls")


def compiled_kernels():
    """{kernel: compiled signatures} of every numba kernel the loaded drake_snake modules
    hold. A count that grows between two calls means a kernel was compiled (or loaded
    from numba's cache) in between."""
    from numba.core.dispatcher import Dispatcher

    out = {}
    for name, module in list(sys.modules.items()):
        if module is None or not (name == "drake_snake" or name.startswith("drake_snake.")):
            continue
        for obj in list(vars(module).values()):
            if isinstance(obj, Dispatcher):
                key = f"{obj.py_func.__module__}.{obj.py_func.__qualname__}"
                out[key] = len(obj.signatures)
    return out


@dataclass
class Bench:
    """The state of one run: sizes, methods, progress, rows and data for the plots."""

    sizes: sets.Sizes
    methods: tuple
    progress: Progress
    rows: dict = field(default_factory=dict)
    plots: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    #: kernels compiled while a timed loop ran: [{"section": ..., "kernels": [...]}]
    compiled_while_timing: list = field(default_factory=list)
    #: how the SCFABRIK hot loop calls the solver ("drake_snake.Solver" or "drake_snake.solve")
    #: how the timed loops solve (reported with the figures)
    hot_loop: str = "drake_snake.Solver, built once per arm, mode and method"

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

    def timed(self, what, fn, *args, **kwargs):
        """:meth:`guarded`, and a record of any kernel compiled while ``fn`` ran."""
        before = compiled_kernels()
        out = self.guarded(what, fn, *args, **kwargs)
        after = compiled_kernels()
        new = sorted(k for k, n in after.items() if n > before.get(k, 0))
        if new:
            self.compiled_while_timing.append({"section": what, "kernels": new})
            print(f"drake-snake bench: compiled while timing {what}: {new}", file=sys.stderr)
        return out


def solver_for(arm, mode, method):
    """A callable ``(X_BT, q0) -> IkResult`` for timed loops: a ``drake_snake.Solver``
    built (and validated) once for the arm, mode and method, as a user's hot loop would."""
    solver = drake_snake.Solver(arm, mode=mode, method=method)
    return lambda X, q0=None: solver.solve(X, q0=q0)


def run_set(arm, targets, mode, method, warm=False, progress=None):
    """Solve each target (warm: from the previous solution); (results, wall seconds per
    solve, process CPU seconds per solve)."""
    fn = solver_for(arm, mode, method)
    results, times, cpu = [], [], []
    q_prev = None
    for X in targets:
        c0 = time.process_time()
        t0 = time.perf_counter()
        res = fn(X, q0=q_prev if warm else None)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        results.append(res)
        if warm:
            q_prev = res.q
        if progress is not None:
            progress.step()
    return results, times, cpu


def timed_methods(bench):
    """Every method a section times: the chosen ones and the headline peer."""
    return tuple(dict.fromkeys(("scfabrik", *DRAKE_IK_PEERS, *bench.methods)))


def warm_up(bench, scenarios):
    """Compile every kernel the timed methods use (or load it from numba's cache) and
    build Drake's plant before anything is timed: per method and mode, cold solves of
    reachable and of hard targets (out of the joint range, within reach: every attempt
    runs), a warm solve, and in every pipe scenario a cold solve and a short track.
    Each method's first-call seconds are noted; they are kept out of the tables."""
    arm = SnakeArm.paper()
    easy = sets.random_set(arm, 2, sets.SEEDS["warm_up"])
    hard = sets.random_set(arm, 2, sets.SEEDS["warm_up"] + 1, sample_arm=sets.wide_arm())
    free = sets.free_arm()
    methods = timed_methods(bench)
    first = {}
    bench.progress.start("warm-up (compile / cache load)", len(methods))
    for m in methods:
        t0 = time.perf_counter()
        for mode in MODES:
            fn = solver_for(arm, mode, m)
            for X in easy + hard:
                r = bench.guarded(f"warm-up {m} {mode}", fn, X)
                if r is not None:
                    bench.guarded(f"warm-up {m} {mode} warm", fn, X, q0=0.5 * r.q)
            bench.guarded(f"warm-up {m} {mode} free arm", solve, free, easy[0], mode=mode, method=m)
        for case in scenarios:
            kw = dict(mode="pose", method=m, pipe=case.pipe, clearance_margin=case.margin)
            bench.guarded(f"warm-up {m} {case.name}", solve, case.arm, case.targets[-1], **kw)
            bench.guarded(
                f"warm-up {m} {case.name} track",
                drake_snake.track,
                case.arm,
                case.targets[:3],
                **kw,
            )
        first[m] = time.perf_counter() - t0
        bench.progress.step()
    bench.progress.finish()
    bench.notes.append(
        "warm-up seconds per method (compile or cache load, every mode and pipe): "
        + ", ".join(f"{m} {t:.2f}" for m, t in first.items())
    )
    return first


def section_cold(bench):
    """The headline set: per mode, FK-random targets on the paper arm solved cold by
    SCFABRIK and by both Drake IK + SNOPT peers, the same targets for all; per target
    the Eq. 6 variance ratio (ours / the peer's) where both succeed, on our row:
    ``variance_ratio_median`` against the headline peer, ``variance_ratio_<peer>_median``
    against each."""
    arm = SnakeArm.paper()
    n = bench.sizes.cold
    for k, mode in enumerate(MODES):
        targets = sets.random_set(arm, n, sets.SEEDS["cold"] + k)
        out = {}
        for m in ("scfabrik", *DRAKE_IK_PEERS):
            bench.progress.start(f"cold {mode}, {m}", n)
            res = bench.timed(
                f"cold {mode} {m}", run_set, arm, targets, mode, m, False, bench.progress
            )
            if res is None:
                continue
            out[m] = res
            row = summarize(*res, section="cold", set=f"random {mode}", method=m, mode=mode)
            row["max_abs_q_median_all_deg"] = median(max_abs_q_deg(r.q) for r in res[0])
            bench.add("cold", row)
            bench.progress.finish(f"success {100 * row['success']:.1f}%")
        if "scfabrik" not in out:
            continue
        ours = out["scfabrik"][0]
        row = next(r for r in bench.rows["cold"] if r["method"] == "scfabrik" and r["mode"] == mode)
        for peer in DRAKE_IK_PEERS:
            if peer not in out:
                continue
            per = [
                eq6_variance(a.q) / eq6_variance(b.q)
                for a, b in zip(ours, out[peer][0], strict=True)
                if a.success and b.success and eq6_variance(b.q) > 0.0
            ]
            row[f"variance_ratio_{peer}_median"] = median(per)
            row[f"variance_ratio_{peer}_targets"] = len(per)
            if peer == DRAKE_IK:
                row.update(variance_ratio_median=median(per), variance_ratio_targets=len(per))


def section_random(bench):
    """Cold-start pose targets on the paper arm, every method (Drake IK on fewer)."""
    arm = SnakeArm.paper()
    s = bench.sizes
    targets = sets.random_set(arm, s.random, sets.SEEDS["random"])
    for m in bench.methods:
        n = s.random_drake.get(m, s.random)
        bench.progress.start(f"random pose, {m}", n)
        out = bench.timed(
            f"random {m}", run_set, arm, targets[:n], "pose", m, False, bench.progress
        )
        if out is None:
            continue
        row = summarize(*out, section="random", set="random", method=m, mode="pose")
        bench.add("random", row)
        bench.progress.finish(f"success {100 * row['success']:.1f}%")
        # the first target is the representative one of the joint-angle plot
        bench.plots.setdefault("random_first", {})[m] = (out[0][0].q, out[0][0].success)
    bench.plots["random_first_target"] = targets[0]


def section_path(bench):
    """A smooth pose path, warm-started from the previous step (as a controller would)."""
    arm = SnakeArm.paper()
    s = bench.sizes
    path = sets.smooth_path(arm, sets.PATH_POINTS)[: s.path_steps]
    for m in dict.fromkeys(("scfabrik", *bench.methods)):
        n = s.path_drake_steps.get(m, s.path_steps)
        bench.progress.start(f"path (warm), {m}", n)
        out = bench.timed(f"path {m}", run_set, arm, path[:n], "pose", m, True, bench.progress)
        if out is None:
            continue
        row = summarize(*out, section="path", set="path", method=m, mode="pose", warm=True)
        # the first step is cold (from the straight arm); the warm figures exclude it
        row["warm_step_median_ms"] = median(1e3 * t for t in out[1][1:])
        row["warm_step_cpu_median_ms"] = median(1e3 * t for t in out[2][1:])
        row["max_joint_step_deg"] = max_joint_step_deg(out[0])
        bench.add("path", row)
        bench.progress.finish(f"success {100 * row['success']:.1f}%")


def section_scaling(bench):
    """Pose-mode solve time against the module count (0.2 m links, +-45 deg)."""
    s = bench.sizes
    methods = [m for m in SCALING_METHODS if m == "scfabrik" or m in bench.methods]
    for n in s.module_counts:
        arm = sets.scaling_arm(n)
        targets = sets.random_set(arm, s.scaling, sets.SEEDS["scaling"] + n)
        for m in methods:
            bench.progress.start(f"scaling {n} modules, {m}", len(targets))
            # a new arm: the per-arm set-up (a Solver, caches) stays out of the times
            bench.guarded(f"scaling warm-up {m}", solve, arm, targets[0], mode="pose", method=m)
            out = bench.timed(
                f"scaling {n} {m}", run_set, arm, targets, "pose", m, False, bench.progress
            )
            if out is None:
                continue
            row = summarize(*out, section="scaling", set=f"{n} modules", method=m, mode="pose")
            row["modules"] = n
            bench.add("scaling", row)
            bench.progress.finish(f"{row['time_median_ms']:.2f} ms median")
