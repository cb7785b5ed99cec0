"""A small mutation-testing harness: curated semantic mutations, each run against its tests.

Every entry of :data:`MUTANTS` names a file, an exact snippet that must occur exactly
once in it, and the replacement (the "bug"). The harness copies the project into a
temporary directory, runs every test subset the mutants use on the unmutated copy (it
must be green; this also compiles the kernels they call), then for each mutant makes a
fresh copy, applies the one edit and runs the mutant's subset there with ``pytest -x``.
A failing (or timed-out) run kills the mutant; a green one lets it survive. The kill
ratio and the survivors are printed at the end.

The numba kernels: recompiling all of them costs minutes per mutant, so each mutant
starts from the unmutated run's compiled kernels minus those the mutation can reach
(see "kernel cache reuse" below: the mutated top-level definition and every definition
that names it, transitively and across files, since numba tracks neither a callee it
inlined nor a global it froze), and what recompiles is compiled at ``NUMBA_OPT=1``
(``--opt``; no fast-math either way, so the arithmetic is the same). Each line says
how many kernels were compiled and reused, and warns if a mutated kernel was not
compiled in its run. A survivor that ran on reused kernels is rerun from an empty cache
with numba's defaults before it is reported; ``--compare-cold`` does that for every
mutant, to check that both ways agree. ``--cold`` runs every mutant from an empty cache.

    python tools/mutants.py                  # every mutant (``make mutants``)
    python tools/mutants.py --check          # apply every snippet, compile nothing (seconds)
    python tools/mutants.py --only fk-yaw-sign finish-unreachable-2x
    python tools/mutants.py --ref HEAD~3     # mutate a committed tree instead

Not part of ``make test`` (minutes per kernel mutant). A mutant known to be equivalent
(no test can tell it apart) carries the reason in ``equivalent``; it is reported but not
counted against the suite.
"""

from __future__ import annotations

import argparse
import ast
import importlib.util
import os
import pickle
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutant:
    name: str
    path: str
    snippet: str
    replacement: str
    tests: str  # a key of SUBSETS
    equivalent: str = ""  # why no test can kill it, if it is equivalent


# test subsets: pytest arguments; files that do not exist are skipped (so that the
# same list can be run on an older tree to measure the suite before new tests)
_NO_IMPORT_TEST = "--deselect=tests/test_solvers.py::test_solver_core_imports_no_drake"
SUBSETS = {
    "arm": ["tests/test_arm.py", "tests/test_oracles.py"],
    "solve": [
        "tests/test_status_boundaries.py",
        "tests/test_oracles.py",
        "tests/test_solvers.py",
        _NO_IMPORT_TEST,
    ],
    "limits": [
        "tests/test_oracles.py",
        "tests/test_limited_arms.py",
        "tests/test_solvers.py",
        "tests/test_baselines.py",
        "tests/test_two_layer.py",
        _NO_IMPORT_TEST,
        "-k",
        "not drake_ik",
    ],
    "scfabrik": [
        "tests/test_status_boundaries.py",
        "tests/test_limited_arms.py",
        "tests/test_solvers.py",
        "tests/test_oracles.py",
        "tests/test_attempt_search.py",
        "tests/test_beyond_reach.py",
        _NO_IMPORT_TEST,
    ],
    "env": [
        "tests/test_status_boundaries.py",
        "tests/test_oracles.py",
        "tests/test_tracking.py",
        "tests/test_tracking_bends.py",
        "tests/test_attempt_search.py",
        "tests/test_straighten.py",
    ],
    "baselines": [
        "tests/test_limited_arms.py",
        "tests/test_oracles.py",
        "tests/test_baselines.py",
        "tests/test_two_layer.py",
        "-k",
        "not drake_ik",
    ],
    "pipe": ["tests/test_pipe.py", "tests/test_oracles.py"],
    "pipe_fast": ["tests/test_pipe_clearance_fast.py"],
    "tracking": [
        "tests/test_tracking_bends.py",
        "tests/test_tracking.py",
        "tests/test_tracking_events.py",
    ],
    "shape": ["tests/test_level.py", "tests/test_best_shape.py"],
    "controller": [
        "tests/test_status_boundaries.py",
        "tests/test_controller.py",
        "tests/test_controller_faults.py",
        "tests/test_rate_limit.py",
    ],
    # the behaviour tests of bugs no curated list had, and the parameters' boundaries
    "unlisted": ["tests/test_unlisted_bugs.py"],
    "boundaries": ["tests/test_boundaries.py"],
    # the bench's arithmetic, not the quick run (minutes of solving)
    "bench": ["tests/test_bench.py", "-k", "not quick_run"],
}

S = "drake_snake/solvers/"
B = S + "baselines/"
MUTANTS = [
    # ------------------------------------------------------------------ arm
    Mutant("fk-yaw-sign", "drake_snake/arm.py",
           "m00, m01, m02 = cy * cp, -sy, cy * sp", "m00, m01, m02 = cy * cp, sy, cy * sp", "arm"),
    Mutant("fk-link-axis", "drake_snake/arm.py",
           "px += a[k] * r00", "px += a[k] * r01", "arm"),
    Mutant("limits-pair-repeat", "drake_snake/arm.py",
           "return np.tile(arr, self._n)", "return np.repeat(arr, self._n)", "arm"),
    Mutant("angles-pitch-sign", "drake_snake/arm.py",
           "pitch = np.arctan2(-v[2], horiz)", "pitch = np.arctan2(v[2], horiz)", "arm"),
    Mutant("within-limits-or", "drake_snake/validation.py",
           "np.all(q >= self._lo - tol) and np.all(q <= self._hi + tol)",
           "np.all(q >= self._lo - tol) or np.all(q <= self._hi + tol)", "arm"),
    # ------------------------------------------------------------------ status logic
    Mutant("status-tol-x10", S + "scfabrik.py",
           "met = e_p <= tol_p and e_o <= tol_o", "met = e_p <= 10 * tol_p and e_o <= 10 * tol_o",
           "solve"),
    Mutant("status-ignores-margin", S + "scfabrik.py",
           "clear = clearance >= margin - CLEARANCE_SLACK", "clear = clearance >= -CLEARANCE_SLACK",
           "solve"),
    Mutant("status-obstructed-as-maxit", S + "scfabrik.py",
           "    if met:\n        return OBSTRUCTED", "    if met:\n        return MAX_ITERATIONS",
           "solve"),
    Mutant("finish-unreachable-2x", S + "solver.py",
           "unreachable = math.hypot(*target.tolist()) > arm.length",
           "unreachable = math.hypot(*target.tolist()) > 2.0 * arm.length", "solve"),
    Mutant("pointing-error-wrong-axis", S + "kinematics.py",
           "R_actual[:, 0].tolist(), R_target[:, 0].tolist()",
           "R_actual[:, 1].tolist(), R_target[:, 1].tolist()", "solve"),
    Mutant("pose-error-trace", S + "kinematics.py",
           "c = 0.5 * (r00 + r11 + r22 - 1.0)", "c = 0.5 * (r00 + r11 + r22 - 1.0) + 1e-4",
           "solve"),
    Mutant("obstacle-distance-no-radius", S + "types.py",
           "return np.min(seg, axis=1) - radii", "return np.min(seg, axis=1)", "env"),
    Mutant("obstacle-segment-max", S + "types.py",
           "seg = np.minimum(h[:-1], h[1:])", "seg = np.maximum(h[:-1], h[1:])", "env"),
    Mutant("max-iterations-zero-accepted", S + "solver.py",
           "or max_iterations < 1\n", "or max_iterations < 0\n", "solve"),
    Mutant("success-counts-obstructed", S + "types.py",
           "return self.status is Status.CONVERGED",
           "return self.status in (Status.CONVERGED, Status.OBSTRUCTED)", "solve"),
    # ------------------------------------------------------------------ reaching passes
    Mutant("forward-yaw-pitch-limits-swapped", S + "reaching.py",
           "lo[2 * k + 2], hi[2 * k + 2], lo[2 * k + 3], hi[2 * k + 3]",
           "lo[2 * k + 3], hi[2 * k + 3], lo[2 * k + 2], hi[2 * k + 2]", "limits"),
    Mutant("backward-yaw-pitch-limits-swapped", S + "reaching.py",
           "lo[2 * k], hi[2 * k], lo[2 * k + 1], hi[2 * k + 1]",
           "lo[2 * k + 1], hi[2 * k + 1], lo[2 * k], hi[2 * k]", "limits"),
    Mutant("reach-stops-at-10x-tol", S + "reaching.py",
           "while it < max_iter and best > 1.0:", "while it < max_iter and best > 10.0:",
           "baselines"),
    Mutant("alg2-rotation-reversed", S + "pointing.py",
           "rotation_between(u, R_t[:, 0], Rot)", "rotation_between(R_t[:, 0], u, Rot)",
           "baselines"),
    # ------------------------------------------------------------------ joint limits (§4.1)
    Mutant("clamp-no-yaw-upper", S + "limits.py",
           "horiz > 1e-15 else 0.0\n    y = min(hi_y, max(lo_y, yaw))",
           "horiz > 1e-15 else 0.0\n    y = max(lo_y, yaw)", "limits"),
    Mutant("frame-pitch-sign", S + "kinematics.py",
           "R[i, 0] = cp * a0 - sp * r2", "R[i, 0] = cp * a0 + sp * r2", "solve"),
    Mutant("reverse-yaw-sign", S + "limits.py",
           "yaw = -math.asin(w1)", "yaw = math.asin(w1)", "limits"),
    # ------------------------------------------------------------------ scfabrik (Alg. 3)
    Mutant("no-winding-attempt", S + "scfabrik.py",
           "A.SWEEPS_ROTATE, A.WINDING, A.RESTART_1, A.RESTART_2),",
           "A.SWEEPS_ROTATE, A.RESTART_1, A.RESTART_2),",
           "scfabrik"),
    Mutant("attempt-stops-when-not-clear", S + "scfabrik.py",
           "if score <= 1.0 and clear and not (continuity or best_shape):",
           "if score <= 1.0 and not (continuity or best_shape):", "env"),
    Mutant("beyond-reach-warm-keeps-its-start", S + "scfabrik.py",
           "n_att = min(n_att, first + 2)", "n_att = min(n_att, first + 1)", "scfabrik"),
    Mutant("beyond-reach-warm-stretch-from-start", S + "scfabrik.py",
           "start_stretch = bend_straight(np.zeros(start.shape[0]), lo, hi)",
           "start_stretch = start",
           "scfabrik"),
    Mutant("scfabrik-ignores-margin", S + "scfabrik.py",
           "clear = c >= margin - CLEARANCE_SLACK", "clear = c >= -CLEARANCE_SLACK", "env"),
    Mutant("no-straightening", S + "scfabrik.py", "SHAPE_STEPS = 6", "SHAPE_STEPS = 0",
           "scfabrik"),
    Mutant("continuity-ignored", S + "scfabrik.py",
           "score = 1e-3 * (1.0 + dev)", "score = 1e-3", "tracking"),
    # the cold start's Eq. 6 descent levels whichever attempt is kept, so
    # tests/test_best_shape.py compares the kernel's choice (levelling off) with each
    # attempt run alone
    Mutant("best-shape-ignored", S + "scfabrik.py",
           "score = 1e-3 * (1.0 + qq)", "score = 1e-3", "shape"),
    # ------------------------------------------------------------------ winding (§3.2)
    Mutant("winding-ends-not-tapered", S + "virtual_arm.py",
           "rho[i] = radius if 0 < i < n - 1 else 0.0", "rho[i] = radius", "scfabrik"),
    Mutant("winding-eq4-no-shortening", S + "virtual_arm.py",
           "a_virtual[k] = math.sqrt(max(a[k] * a[k] - c2, 1e-6 * a[k] * a[k]))",
           "a_virtual[k] = a[k]", "scfabrik"),
    Mutant("roll-sign", S + "kinematics.py",
           "return math.atan2(yz, yy)", "return math.atan2(-yz, yy)", "scfabrik",
           equivalent="both users are blind to the roll error's sign: the winding search "
           "brackets a sign change and keeps the smallest |error| (the roots of -f are "
           "those of f), and the two-layer outer loop re-measures its gain by secant, "
           "so a negated roll flips the gain too and the turn phi = roll / gain is the same"),
    # ------------------------------------------------------------------ refinement
    Mutant("refine-damping-grows", S + "refine.py",
           "lam2 = max(1e-12, lam2 * 0.1)", "lam2 = max(1e-12, lam2 * 10.0)", "scfabrik"),
    Mutant("refine-pose-error-sign", S + "kinematics.py",
           "w0 = 0.5 * (M[2, 1] - M[1, 2])", "w0 = 0.5 * (M[1, 2] - M[2, 1])", "scfabrik"),
    # the solve's later passes hide a kept step's micrometre cut into an obstacle plane,
    # so tests/test_straighten.py calls the straightening kernel itself
    Mutant("straighten-ignores-violation", S + "refine.py",
           "            or violation(P, cons) > viol0 + 1e-12\n", "", "env"),
    Mutant("no-cold-levelling", S + "scfabrik.py", "LEVEL_STEPS_COLD = 60",
           "LEVEL_STEPS_COLD = 0", "shape"),
    Mutant("level-ignores-box", S + "refine.py",
           "hi2[j] = min(hi[j], q0[j] + box)", "hi2[j] = hi[j]", "shape"),
    # ------------------------------------------------------------------ constraints (§4.2)
    Mutant("kernels-ignore-margin", S + "constraints.py",
           "free_r = as_c(pipe.radius - r_pt - margin)", "free_r = as_c(pipe.radius - r_pt)",
           "env"),
    Mutant("joint-point-smaller-radius", S + "constraints.py",
           "r_pt[1:-1] = np.maximum(r[:-1], r[1:])", "r_pt[1:-1] = np.minimum(r[:-1], r[1:])",
           "env"),
    Mutant("row-binds-one-end", S + "constraints.py",
           "return link < 0 or link == k or link == k - 1", "return link < 0 or link == k",
           "env"),
    # ------------------------------------------------------------------ baselines
    Mutant("dls-leaves-limits", B + "dls.py",
           "q_new = np.clip(q + dq, lo, hi)", "q_new = q + dq", "baselines"),
    Mutant("dls-damping-up-on-success", B + "dls.py",
           "lam = max(lam * LAMBDA_DOWN, LAMBDA_MIN)", "lam = max(lam * LAMBDA_UP, LAMBDA_MIN)",
           "baselines"),
    Mutant("dls-jacobian-cross-order", B + "dls.py",
           "J[:3] = np.cross(axes, X_BT[:3, 3] - points).T",
           "J[:3] = np.cross(X_BT[:3, 3] - points, axes).T", "baselines"),
    Mutant("two-layer-gain-sign", B + "two_layer.py",
           "gained = (roll - new_roll + math.pi)", "gained = (new_roll - roll + math.pi)",
           "baselines"),
    Mutant("improved-pointing-none", B + "improved.py",
           '"pointing": POINT_ROTATE, "pose": POINT_FRAME}',
           '"pointing": POINT_NONE, "pose": POINT_FRAME}', "baselines"),
    # ------------------------------------------------------------------ pipe
    Mutant("pipe-check-arm-no-margin", "drake_snake/pipe.py",
           "if self._radius <= r_max + margin:", "if self._radius <= r_max:", "pipe"),
    Mutant("pipe-clearance-no-link-radius", "drake_snake/pipe.py",
           "per_link = self._radius - r - self._segment_distances(P[:-1], P[1:])",
           "per_link = self._radius - self._segment_distances(P[:-1], P[1:])", "pipe"),
    Mutant("pipe-projection-before-entry", "drake_snake/pipe.py",
           "move = (self.entry_distance(P) >= 0.0) & (d > r)", "move = d > r", "pipe"),
    Mutant("pipe-candidate-pruning", "drake_snake/pipe_clearance.py",
           "math.sqrt(dx * dx + dy * dy + dz * dz) - half - h <= ub",
           "math.sqrt(dx * dx + dy * dy + dz * dz) - half <= ub", "pipe"),
    Mutant("pipe-entry-not-clipped", "drake_snake/pipe_clearance.py",
           "tlo = min(1.0, ha / (ha - hb))", "tlo = 0.0", "pipe"),
    Mutant("pipe-clearance-floor-above", "drake_snake/pipe_clearance.py",
           "_FLOOR_SLACK = 1e-9", "_FLOOR_SLACK = -1e-4", "pipe_fast"),
    Mutant("pipe-group-radius-short", "drake_snake/pipe_clearance.py",
           "gr[g] = math.sqrt(r2) * (1.0 + 1e-9) + 1e-12", "gr[g] = 0.7 * math.sqrt(r2)",
           "pipe_fast"),
    Mutant("pipe-link-skip-by-lower-bound", "drake_snake/pipe_clearance.py",
           "if tight[i] <= floor:", "if lb[i] + bore[i] <= r:", "pipe_fast"),
    # ------------------------------------------------------------------ tracking (Alg. 4)
    Mutant("track-never-substeps", "drake_snake/tracking.py",
           "MAX_SUBDIVISIONS = 3", "MAX_SUBDIVISIONS = 0", "tracking"),
    Mutant("track-max-joint-step-zero", "drake_snake/tracking.py",
           "step = float(np.max(np.abs(np.diff(q_all, axis=0)))) if len(q_all) > 1 else 0.0",
           "step = 0.0", "tracking"),
    Mutant("track-step-ignores-q0", "drake_snake/tracking.py",
           "[q0 if q0 is not None else results[0].q]", "[results[0].q]", "tracking"),
    Mutant("track-min-clearance-max", "drake_snake/tracking.py",
           "min_clearance=float(min(r.clearance for r in results))",
           "min_clearance=float(max(r.clearance for r in results))", "tracking"),
    Mutant("substep-jumps-to-end", "drake_snake/tracking.py",
           "X[:3, 3] = (1.0 - s) * X_a[:3, 3] + s * X_b[:3, 3]", "X[:3, 3] = X_b[:3, 3]",
           "tracking"),
    Mutant("score-prefers-failure", "drake_snake/tracking.py",
           "return (not res.success, ", "return (res.success, ", "tracking"),
    Mutant("track-step-unbounded", "drake_snake/tracking.py",
           "if first.success and _joint_step(q_a, first.q) <= MAX_JOINT_STEP:",
           "if first.success:", "tracking"),
    Mutant("track-joint-move-skips-clearance", "drake_snake/tracking.py",
           "        if clearance(q) < margin:\n            return None",
           "        if False:\n            return None", "tracking"),
    # (not "a held waypoint that meets its target reported CONVERGED": equivalent through
    # track(), whose last q is always clear, so one that meets the next target is a
    # bounded step, never held)
    Mutant("track-held-reports-solver-q", "drake_snake/tracking.py",
           "held = _held(solver, X_b, q_far, clearance(q_far))",
           "held = _held(solver, X_b, best.q, clearance(best.q))", "tracking"),
    # ------------------------------------------------------------------ controller
    Mutant("controller-always-converged", "drake_snake/controller.py",
           "status.converged = 1.0 if (u.motion == ON_TARGET and res.success) else 0.0",
           "status.converged = 1.0", "controller"),
    Mutant("controller-status-code-zero", "drake_snake/controller.py",
           "status.status_code = STATUS_CODES.index(res.status)",
           "status.status_code = 0", "controller"),
    Mutant("controller-min-clearance-wall-only", "drake_snake/controller.py",
           "status.min_clearance = min(wall, other)",
           "status.min_clearance = wall",
           "controller"),
    Mutant("rate-limit-doubled", "drake_snake/command.py",
           "    if m <= max_step:\n        return q_to.copy(), True",
           "    if m <= 2.0 * max_step:\n        return q_to.copy(), True", "controller"),
    Mutant("rate-step-ignores-clearance", "drake_snake/command.py",
           "if configuration_clearance(arm, q, pipe, obstacles) >= need - 1e-12:",
           "if True:", "controller"),
    # ------------------------------------------------------------------ found from outside
    Mutant("insertion-plan-skips-clearance", "drake_snake/insertion.py",
           "    if math.sqrt(e) > TOL_POSITION or c < margin - 1e-9:\n        return 1",
           "    if math.sqrt(e) > TOL_POSITION:\n        return 1", "unlisted"),
    Mutant("insertion-status-step-counts-feed", "drake_snake/controller.py",
           "float(np.max(np.abs(u.x[1:] - x_cmd[1:])))",
           "float(np.max(np.abs(u.x - x_cmd)))", "unlisted"),
    Mutant("inspect-keeps-worst", "drake_snake/insertion.py",
           "        if best is None or (res.success, -res.position_error) > (",
           "        if best is None or (res.success, -res.position_error) < (", "unlisted"),
    Mutant("reach-feed-range-unclamped", "drake_snake/reachability.py",
           "return (min(0.0, mouth - arm.length), mouth)", "return (mouth - arm.length, mouth)",
           "unlisted"),
    Mutant("reach-sweep-past-a-gap", "drake_snake/reachability.py",
           "            if not res.success:\n                break\n            found[j]",
           "            if not res.success:\n                continue\n            found[j]",
           "unlisted"),
    Mutant("clearance-among-obeys-filters", "drake_snake/environment.py",
           "query = EnvironmentQuery(arm_ids, () if among is None else among)",
           "query = EnvironmentQuery(arm_ids, ())", "unlisted"),
    Mutant("clearances-groups-obey-filters", "drake_snake/environment.py",
           "for e in EnvironmentQuery(arm_ids, every).pairs(",
           "for e in EnvironmentQuery(arm_ids, ()).pairs(", "unlisted"),
    Mutant("contact-ring-from-world-origin", "drake_snake/scene.py",
           "    a_W = X_WB[:3, 3] + lo * X_WB[:3, 0]\n    b_W = X_WB[:3, 3] + hi * X_WB[:3, 0]\n",
           "    a_W = lo * X_WB[:3, 0]\n    b_W = hi * X_WB[:3, 0]\n", "unlisted"),
    Mutant("transformed-pipe-default-chord", "drake_snake/pipe.py",
           "return Pipe(pts, self._radius, self._blend_radius, self._chord_tolerance)",
           "return Pipe(pts, self._radius, self._blend_radius)", "unlisted"),
    Mutant("rate-limit-needs-full-margin", "drake_snake/command.py",
           "need = min(margin, configuration_clearance(arm, q_from, pipe, obstacles))",
           "need = margin", "unlisted"),
    Mutant("track-next-from-missed-target", "drake_snake/tracking.py",
           "X_prev = X if res.success else arm.fk(q_prev)", "X_prev = X", "unlisted"),
    Mutant("reach-sweep-one-way", "drake_snake/reachability.py",
           "    for sign in (1.0, -1.0):", "    for sign in (1.0, +1.0):", "unlisted"),
    Mutant("pipe-chord-doubled", "drake_snake/pipe.py",
           "2.0 * math.acos(max(-1.0, 1.0 - tol / R))",
           "2.0 * math.acos(max(-1.0, 1.0 - 2.0 * tol / R))", "boundaries"),
    Mutant("feed-speed-unchecked", "drake_snake/command.py",
           '                "max_joint_speed",\n                "max_feed_speed",\n            ),',
           '                "max_joint_speed",\n            ),', "boundaries"),
    Mutant("pd-gain-zero-accepted", "drake_snake/station.py",
           "if not math.isfinite(value) or value <= 0.0:",
           "if not math.isfinite(value) or value < 0.0:",
           "boundaries"),
    # ------------------------------------------------------------------ bench
    Mutant("bench-median-is-mean", "drake_snake/bench/stats.py",
           "return float(np.median(v)) if v.size else None",
           "return float(np.mean(v)) if v.size else None", "bench"),
    Mutant("bench-p95-is-median", "drake_snake/bench/stats.py",
           "np.percentile(v, 95.0)", "np.percentile(v, 50.0)", "bench"),
    Mutant("bench-step-no-abs", "drake_snake/bench/stats.py",
           "np.max(np.abs(np.diff(np.array(Q), axis=0)))", "np.max(np.diff(np.array(Q), axis=0))",
           "bench"),
    Mutant("bench-variance-ddof1", "drake_snake/bench/stats.py",
           "np.var(np.degrees(np.asarray(q, dtype=float)))",
           "np.var(np.degrees(np.asarray(q, dtype=float)), ddof=1)", "bench"),
    Mutant("bench-success-over-successes", "drake_snake/bench/stats.py",
           "success=fraction(r.success for r in results),",
           "success=fraction(r.success for r in ok),", "bench"),
    Mutant("bench-shape-over-all", "drake_snake/bench/stats.py",
           "ok = [r for r in results if r.success]", "ok = list(results)", "bench"),
    Mutant("bench-signed-max-no-abs", "drake_snake/bench/stats.py",
           "d[int(np.argmax(np.abs(d)))]", "d[int(np.argmax(d))]", "bench"),
]  # fmt: skip


def check(mutants, root):
    """Every snippet found exactly once in its file (else a loud SystemExit)."""
    names = [m.name for m in mutants]
    dup = {n for n in names if names.count(n) > 1}
    problems = [f"duplicate mutant name {n!r}" for n in sorted(dup)]
    for m in mutants:
        if m.tests not in SUBSETS:
            problems.append(f"{m.name}: unknown test subset {m.tests!r}")
        f = root / m.path
        if not f.is_file():
            problems.append(f"{m.name}: {m.path} does not exist")
            continue
        count = f.read_text().count(m.snippet)
        if count != 1:
            problems.append(f"{m.name}: snippet found {count} times in {m.path}: {m.snippet!r}")
        if m.snippet == m.replacement:
            problems.append(f"{m.name}: replacement equals the snippet")
        if count == 1:
            try:
                compile(f.read_text().replace(m.snippet, m.replacement, 1), m.path, "exec")
            except SyntaxError as e:
                problems.append(f"{m.name}: the mutated {m.path} does not compile: {e}")
    if problems:
        raise SystemExit("mutation list does not match the tree:\n  " + "\n  ".join(problems))


def copy_tree(dest, ref=None):
    """The project's files (tracked and untracked-but-not-ignored, or a commit's) in dest."""
    if ref is None:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT, check=True, capture_output=True,
        ).stdout  # fmt: skip
        for rel in filter(None, out.decode().split("\0")):
            src = ROOT / rel
            if src.is_file():
                (dest / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dest / rel)
    else:
        archive = subprocess.run(
            ["git", "archive", "--format=tar", ref], cwd=ROOT, check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)


def pytest_args(tree, subset):
    """The subset's arguments, without the files that do not exist in tree."""
    args, files = [], 0
    for a in SUBSETS[subset]:
        if a.startswith("tests/"):
            if not (tree / a.split("::")[0]).exists():
                continue
            files += 1
        args.append(a)
    return args if files else None


#: a module whose functions are numba kernels imports this (drake_snake/_jit.py)
KERNEL_MARKER = "from drake_snake._jit import"


def is_kernel_source(tree, rel):
    return rel.endswith("_jit.py") or KERNEL_MARKER in (tree / rel).read_text()


def kernel_caches(tree):
    """The package's on-disk kernel caches (drake_snake/__pycache__/kernels-<hash>)."""
    return sorted((tree / "drake_snake" / "__pycache__").glob("kernels-*"))


# ---------------------------------------------------------------- kernel cache reuse
# Every kernel of the package is cached in drake_snake/__pycache__/kernels-<hash>, one
# index file (.nbi) per kernel, named "<module>.<function>-<module path>.<line>.pyXY",
# and stamped with <hash>, a digest of every kernel source (drake_snake/_jit.py). A
# mutant of a kernel source changes <hash>, so numba would recompile every kernel the
# tests call, about three minutes per mutant. Instead, the harness works out which
# top-level definitions can see the mutation: the mutated definition and, transitively,
# every definition whose code names one of them (through the module's imports, so a
# kernel in another file that calls or inlines a mutated kernel, or reads a mutated
# constant, counts; numba itself tracks neither). The baseline's cached kernels that
# none of these reach are copied to the mutant's cache directory with their index
# restamped to the mutant's <hash>; the others are left out and recompile. A survivor
# that ran on reused kernels is rerun from an empty cache before it is reported
# (--no-confirm skips that), so a dependency the analysis missed can only cost time.


def _module_name(tree, path):
    """'solvers.reaching' for drake_snake/solvers/reaching.py ('' for the package)."""
    rel = path.relative_to(tree / "drake_snake").with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _span(node):
    first = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])])
    return first, node.end_lineno


def _top_names(node):
    """The names a top-level statement defines."""
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return [node.name]
    targets = []
    if isinstance(node, ast.Assign):
        targets = node.targets
    elif isinstance(node, (ast.AnnAssign, ast.AugAssign)):
        targets = [node.target]
    return [n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)]


class DependencyGraph:
    """Top-level definitions of the package's modules and which names each one's code
    uses, resolved through the imports to the defining (module, name)."""

    def __init__(self, tree):
        self.modules = {}  # module -> (source lines, ast)
        for p in sorted((tree / "drake_snake").rglob("*.py")):
            if "__pycache__" not in p.parts:
                src = p.read_text()
                self.modules[_module_name(tree, p)] = ast.parse(src)
        self.aliases = {m: self._aliases(m, t) for m, t in self.modules.items()}
        self.defs = {}  # (module, name) -> (first line, last line)
        self.kernels = set()  # the (module, name) of every @jit function
        self.uses = {}  # (module, name) -> set of (module, name)
        for m, t in self.modules.items():
            for node in t.body:
                for name in _top_names(node):
                    self.defs[(m, name)] = _span(node)
                decorators = getattr(node, "decorator_list", [])
                if any(ast.unparse(d).split(".")[-1] in ("jit", "njit") for d in decorators):
                    self.kernels.add((m, node.name))
        for m, t in self.modules.items():
            for node in t.body:
                used = self._used(m, node)
                for name in _top_names(node):
                    self.uses.setdefault((m, name), set()).update(used)

    def _aliases(self, module, t):
        """local name -> ('mod', module) or ('name', module, name), from every import."""
        out = {}
        for node in ast.walk(t):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module.split(".")[0] != "drake_snake":
                    continue
                src = node.module[len("drake_snake") :].lstrip(".")
                for a in node.names:
                    sub = f"{src}.{a.name}".lstrip(".")
                    if sub in self.modules:
                        out[a.asname or a.name] = ("mod", sub)
                    else:
                        out[a.asname or a.name] = ("name", src, a.name)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] == "drake_snake":
                        mod = a.name[len("drake_snake") :].lstrip(".")
                        out[a.asname or "drake_snake"] = ("mod", mod if a.asname else "")
        return out

    def resolve(self, module, name, depth=0):
        """The (module, name) that defines name as seen from module, or (module, '*')
        (the whole module) when it cannot be told."""
        if (module, name) in self.defs or depth > 20:
            return (module, name)
        alias = self.aliases.get(module, {}).get(name)
        if alias is None:
            return None  # a builtin, a local or an outside name
        if alias[0] == "mod":
            return (alias[1], "*")
        return self.resolve(alias[1], alias[2], depth + 1) or (alias[1], "*")

    def _used(self, module, node):
        used = set()
        for n in ast.walk(node):
            if isinstance(n, ast.Name):
                r = self.resolve(module, n.id)
                if r is not None:
                    used.add(r)
            elif isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name):
                alias = self.aliases.get(module, {}).get(n.value.id)
                if alias is not None and alias[0] == "mod":
                    used.add(self.resolve(alias[1], n.attr) or (alias[1], "*"))
        return used

    def enclosing(self, module, first, last):
        """The top-level definitions of module overlapping lines first..last (the whole
        module, '*', when the lines lie outside any definition)."""
        hit = {k for k, (a, b) in self.defs.items() if k[0] == module and a <= last and first <= b}
        return hit or {(module, "*")}

    def affected(self, seeds):
        """Every definition that can see a change of the seed definitions."""
        whole = {m for m, n in seeds if n == "*"}
        out = set(seeds) | {k for k in self.defs if k[0] in whole}
        changed = True
        while changed:
            changed = False
            for k, used in self.uses.items():
                if k in out:
                    continue
                if used & out or any(m in whole or (m, "*") in out for m, _ in used):
                    out.add(k)
                    changed = True
        return out

    def definition_at(self, module, line):
        for (m, name), (a, b) in self.defs.items():
            if m == module and a <= line <= b:
                return (m, name)
        return (module, "*")


_CACHE_ENTRY = re.compile(r"-(?P<module>[\w.]+?)\.(?P<line>\d+)\.py\d+")


def cache_entry_key(graph, filename):
    """The (module, definition) a cache file belongs to (None: not a package kernel)."""
    hit = _CACHE_ENTRY.search(filename)
    if hit is None or hit["module"] not in graph.modules:
        return None
    return graph.definition_at(hit["module"], int(hit["line"]))


def mutated_definitions(graph, pristine, m, mutated=False):
    """The top-level definitions the mutant's edit lies in: by the lines of the pristine
    file, or (mutated True, graph of the mutated tree) by those of the mutated one."""
    src = (pristine / m.path).read_text()
    i = src.index(m.snippet)  # the text before it is the same in both files
    first = src[:i].count("\n") + 1
    last = first + (m.replacement if mutated else m.snippet).count("\n")
    return graph.enclosing(_module_name(pristine, pristine / m.path), first, last)


def kernel_hash(tree):
    """The kernel cache's <hash> for tree's sources (by tree's own drake_snake/_jit.py;
    loading it also makes tree's empty kernels-<hash> directory)."""
    spec = importlib.util.spec_from_file_location(
        f"_mutant_jit_{time.monotonic_ns()}", tree / "drake_snake" / "_jit.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.KERNEL_HASH


def restamp(src, dest, stamp):
    """Copy a numba cache index with its source stamp replaced."""
    with open(src, "rb") as f:
        version = pickle.load(f)
        _, overloads = pickle.loads(f.read())
    with open(dest, "wb") as f:
        pickle.dump(version, f, protocol=-1)
        f.write(pickle.dumps((stamp, overloads), protocol=-1))


def seed_cache(warm, tree, graph, stale):
    """Copy the baseline's kernels (warm, compiled from the pristine tree whose
    DependencyGraph is graph) into tree's cache, restamped, except those whose
    definition is in stale. Returns (the cache directory, the index files copied)."""
    new = kernel_hash(tree)
    dest = tree / "drake_snake" / "__pycache__" / f"kernels-{new}"
    dest.mkdir(parents=True, exist_ok=True)
    copied = {}
    for f in sorted(warm.iterdir()):
        key = cache_entry_key(graph, f.name)
        if key is None or key in stale:
            continue
        if f.suffix == ".nbi":
            restamp(f, dest / f.name, new)
            copied[f.name] = (dest / f.name).stat().st_mtime_ns
        else:
            shutil.copy2(f, dest / f.name)
    return dest, copied


def compiled_in_run(cache_dir, copied):
    """The kernels (index files) compiled during a run: new or rewritten ones."""
    if cache_dir is None or not cache_dir.is_dir():
        return []
    return sorted(
        f.name for f in cache_dir.glob("*.nbi") if copied.get(f.name) != f.stat().st_mtime_ns
    )


def run_tests(tree, args, timeout, cache, opt=None):
    """(outcome, seconds, tail of output): outcome 'pass', 'fail' or 'timeout'. opt:
    numba's LLVM optimisation level for what compiles (None: numba's default)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(tree))
    env.pop("NUMBA_OPT", None)
    if opt is not None:
        env["NUMBA_OPT"] = str(opt)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.pop("PYTEST_ADDOPTS", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *args]
    t0 = time.monotonic()
    proc = subprocess.Popen(
        cmd, cwd=tree, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        start_new_session=True, text=True,
    )  # fmt: skip
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, _ = proc.communicate()
        return "timeout", time.monotonic() - t0, out[-2000:]
    outcome = "pass" if proc.returncode == 0 else "fail"
    if proc.returncode not in (0, 1):
        outcome = f"error (pytest exit {proc.returncode})"
    return outcome, time.monotonic() - t0, out[-2000:]


def apply(tree, m):
    f = tree / m.path
    f.write_text(f.read_text().replace(m.snippet, m.replacement, 1))


def run_mutant(m, pristine, tree, warm, graph, timeout, cold, opt=None):
    """Run one mutant in a fresh copy of pristine at tree. Returns (outcome, seconds,
    tail of output, kernels compiled, kernels reused, whether the mutated kernel, if
    the mutation lies in one, was among those compiled)."""
    shutil.rmtree(tree, ignore_errors=True)
    shutil.copytree(pristine, tree)
    apply(tree, m)
    cache = Path(tempfile.mkdtemp(prefix="numba-cache-", dir=tree.parent))
    cache_dir, copied = None, {}
    if not cold:
        stale = graph.affected(mutated_definitions(graph, pristine, m))
        cache_dir, copied = seed_cache(warm, tree, graph, stale)
    a = pytest_args(tree, m.tests)
    if a is None:
        return "no tests", 0.0, "", [], 0, None
    outcome, secs, tail = run_tests(tree, a, timeout, cache, None if cold else opt)
    shutil.rmtree(cache, ignore_errors=True)
    if cache_dir is None:
        dirs = kernel_caches(tree)
        cache_dir = dirs[0] if dirs else None
    compiled = compiled_in_run(cache_dir, copied)
    mutated_graph = DependencyGraph(tree)
    in_kernel = (
        mutated_definitions(mutated_graph, pristine, m, mutated=True) & mutated_graph.kernels
    )
    seen = None
    if in_kernel:
        keys = {cache_entry_key(mutated_graph, name) for name in compiled}
        seen = bool(in_kernel & keys)
    return outcome, secs, tail, compiled, len(copied), seen


def verdict_of(outcome):
    if outcome.startswith("error") or outcome == "no tests":
        return "ERROR"
    return "KILLED" if outcome in ("fail", "timeout") else "SURVIVED"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only apply every snippet (seconds)")
    ap.add_argument("--only", nargs="+", default=[], metavar="NAME", help="these mutants")
    ap.add_argument("--ref", default=None, help="mutate this commit's tree (default: work tree)")
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per mutant")
    ap.add_argument("--cold", action="store_true", help="every mutant from an empty cache")
    ap.add_argument(
        "--opt",
        default="1",
        help="NUMBA_OPT for the kernels a mutant recompiles on reused ones ('default': "
        "numba's, 3); the baseline and the runs from an empty cache use numba's default",
    )
    ap.add_argument(
        "--no-confirm",
        action="store_true",
        help="report a survivor on reused kernels without rerunning it from an empty cache",
    )
    ap.add_argument(
        "--compare-cold",
        action="store_true",
        help="run every mutant both on reused kernels and from an empty cache and compare",
    )
    ap.add_argument(
        "--no-baseline",
        action="store_true",
        help="skip the unmutated run (no check that it is green; implies --cold)",
    )
    ap.add_argument("-v", "--verbose", action="store_true", help="print each failing test")
    args = ap.parse_args(argv)
    opt = None if args.opt == "default" else int(args.opt)

    mutants = MUTANTS
    if args.only:
        wanted = [n for arg in args.only for n in arg.split(",") if n]
        unknown = set(wanted) - {m.name for m in MUTANTS}
        if unknown:
            raise SystemExit(f"unknown mutants: {sorted(unknown)}")
        by_name = {m.name: m for m in MUTANTS}
        mutants = [by_name[n] for n in dict.fromkeys(wanted)]  # in that order

    work = Path(tempfile.mkdtemp(prefix="drake-snake-mutants-"))
    results = []
    t_start = time.monotonic()
    try:
        pristine = work / "pristine"
        pristine.mkdir()
        copy_tree(pristine, args.ref)
        check(mutants, pristine)
        print(f"{len(mutants)} mutants, every snippet found exactly once", flush=True)
        if args.check:
            return 0
        graph = DependencyGraph(pristine)
        # every run happens at the same path, so that the cached kernels of unchanged
        # files (same path, same mtime: copytree keeps it) stay valid for numba
        tree = work / "tree"
        warm = work / "warm-kernels"
        shutil.copytree(pristine, tree)
        args.cold = args.cold or args.no_baseline
        for subset in [] if args.no_baseline else sorted({m.tests for m in mutants}):
            a = pytest_args(tree, subset)
            if a is None:
                continue
            cache = Path(tempfile.mkdtemp(prefix="numba-cache-", dir=work))
            outcome, secs, tail = run_tests(tree, a, args.timeout, cache)
            print(f"unmutated {subset:<11} {outcome} ({secs:.0f} s)", flush=True)
            if outcome != "pass":
                raise SystemExit(f"the unmutated suite is not green ({subset}):\n{tail}")
        dirs = kernel_caches(tree)
        if dirs:
            shutil.copytree(dirs[0], warm)
        else:
            warm.mkdir()
        disagree = []
        for i, m in enumerate(mutants, 1):
            outcome, secs, tail, compiled, reused, seen = run_mutant(
                m, pristine, tree, warm, graph, args.timeout, args.cold, opt
            )
            verdict = verdict_of(outcome)
            note = f"{len(compiled)} kernels compiled, {reused} reused"
            if seen is False:
                note += "; THE MUTATED KERNEL WAS NOT COMPILED"
            confirm = verdict == "SURVIVED" and reused and not args.no_confirm
            if confirm or (args.compare_cold and not args.cold):
                c_outcome, c_secs, c_tail, c_compiled, _, c_seen = run_mutant(
                    m, pristine, tree, warm, graph, args.timeout, True
                )
                c_verdict = verdict_of(c_outcome)
                note += f"; from an empty cache: {c_verdict} in {c_secs:.0f} s"
                if c_verdict != verdict:
                    disagree.append(m.name)
                    note += " (DISAGREES: reported as from the empty cache)"
                    verdict, outcome, tail = c_verdict, c_outcome, c_tail
                secs += c_secs
            results.append((m, verdict, outcome))
            print(
                f"[{i:2d}/{len(mutants)}] {verdict:<8} {m.name:<36} {secs:5.0f} s ({note})",
                flush=True,
            )
            if args.verbose and verdict == "KILLED":
                failed = [ln for ln in tail.splitlines() if ln.startswith(("FAILED", "ERROR"))]
                for ln in failed[:3]:
                    print(f"          {ln[:150]}")
            if verdict == "ERROR":
                print(tail)
    finally:
        shutil.rmtree(work, ignore_errors=True)

    killed = [m for m, v, _ in results if v == "KILLED"]
    survived = [m for m, v, _ in results if v == "SURVIVED"]
    errors = [m for m, v, _ in results if v == "ERROR"]
    equivalent = [m for m in survived if m.equivalent]
    counted = len(results) - len(equivalent) - len(errors)
    ratio = len(killed) / counted if counted else 0.0
    print()
    print(f"killed {len(killed)} of {counted} ({100.0 * ratio:.1f} %)", end="")
    print(f"; {len(equivalent)} equivalent not counted" if equivalent else "", end="")
    print(f"; {time.monotonic() - t_start:.0f} s in all")
    for m in survived:
        note = f" (equivalent: {m.equivalent})" if m.equivalent else ""
        print(f"  survived: {m.name} [{m.path}]{note}")
    for m in errors:
        print(f"  error: {m.name} [{m.path}]")
    if disagree:
        print(f"  reused kernels and an empty cache disagree on: {', '.join(disagree)}")
    return 1 if errors or disagree else 0


if __name__ == "__main__":
    sys.exit(main())
