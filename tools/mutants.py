"""A small mutation-testing harness: curated semantic mutations, each run against its tests.

Every entry of :data:`MUTANTS` names a file, an exact snippet that must occur exactly
once in it, and the replacement (the "bug"). For each mutant the harness copies the
project into a temporary directory, applies the one edit, points ``NUMBA_CACHE_DIR``
at a fresh directory of its own and runs the mutant's test subset there with
``pytest -x``. A failing (or timed-out) run kills the mutant; a green one lets it
survive. The kill ratio and the survivors are printed at the end.

The numba cache: numba alone keys a cached kernel on its own file, so a kernel that
inlined a mutated callee would be loaded stale. The package keys its kernel cache
(``drake_snake/__pycache__/kernels-<hash>``, see drake_snake/_jit.py) on a digest of
every kernel source, so a mutant of any kernel source recompiles every kernel, while
a mutant of plain Python reuses the unmutated run's kernels, which it cannot affect.
Each mutant also gets a fresh, empty ``NUMBA_CACHE_DIR``. ``--cold`` starts every
mutant without the unmutated run's kernels (slower: every kernel recompiles).

    python tools/mutants.py            # every mutant (``make mutants``)
    python tools/mutants.py --check    # only verify that every snippet is found once
    python tools/mutants.py --only fk-yaw-sign,finish-tol-x10
    python tools/mutants.py --ref HEAD~3   # mutate a committed tree instead

Not part of ``make test``: each mutant recompiles the numba kernels it touches.
A mutant known to be equivalent (no test can tell it apart) carries the reason in
``equivalent``; it is reported but not counted against the suite.
"""

from __future__ import annotations

import argparse
import os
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
        _NO_IMPORT_TEST,
    ],
    "env": [
        "tests/test_status_boundaries.py",
        "tests/test_oracles.py",
        "tests/test_tracking.py",
        "tests/test_tracking_bends.py",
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
    "tracking": ["tests/test_tracking_bends.py", "tests/test_tracking.py"],
    "shape": ["tests/test_level.py"],
    "controller": ["tests/test_status_boundaries.py", "tests/test_controller.py"],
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
    Mutant("within-limits-or", "drake_snake/arm.py",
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
           "unreachable = float(np.linalg.norm(target)) > arm.length",
           "unreachable = float(np.linalg.norm(target)) > 2.0 * arm.length", "solve"),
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
           '"pose": (POINT_FRAME, POINT_NONE, POINT_ROTATE, WINDING, RESTART_1, RESTART_2),',
           '"pose": (POINT_FRAME, POINT_NONE, POINT_ROTATE, RESTART_1, RESTART_2),',
           "scfabrik"),
    Mutant("attempt-stops-when-not-clear", S + "scfabrik.py",
           "if score <= 1.0 and clear and not (continuity or best_shape):",
           "if score <= 1.0 and not (continuity or best_shape):", "env"),
    Mutant("scfabrik-ignores-margin", S + "scfabrik.py",
           "clear = c >= margin - CLEARANCE_SLACK", "clear = c >= -CLEARANCE_SLACK", "env"),
    Mutant("no-straightening", S + "scfabrik.py", "SHAPE_STEPS = 6", "SHAPE_STEPS = 0",
           "scfabrik"),
    Mutant("continuity-ignored", S + "scfabrik.py",
           "score = 1e-3 * (1.0 + dev)", "score = 1e-3", "tracking"),
    Mutant("best-shape-ignored", S + "scfabrik.py",
           "score = 1e-3 * (1.0 + qq)", "score = 1e-3", "env"),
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
    Mutant("refine-pose-error-sign", S + "refine.py",
           "w0 = 0.5 * (M[2, 1] - M[1, 2])", "w0 = 0.5 * (M[1, 2] - M[2, 1])", "scfabrik"),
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
    # ------------------------------------------------------------------ controller
    Mutant("controller-always-converged", "drake_snake/controller.py",
           'status[STATUS_INDEX["converged"]] = 1.0 if (on_target and res.success) else 0.0',
           'status[STATUS_INDEX["converged"]] = 1.0', "controller"),
    Mutant("controller-status-code-zero", "drake_snake/controller.py",
           'status[STATUS_INDEX["status_code"]] = STATUS_CODES.index(res.status)',
           'status[STATUS_INDEX["status_code"]] = 0', "controller"),
    Mutant("controller-min-clearance-wall-only", "drake_snake/controller.py",
           'status[STATUS_INDEX["min_clearance"]] = min(wall, other)',
           'status[STATUS_INDEX["min_clearance"]] = wall', "controller"),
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


def run_tests(tree, args, timeout, cache):
    """(outcome, seconds, tail of output): outcome 'pass', 'fail' or 'timeout'."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(tree))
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only verify the snippets")
    ap.add_argument("--only", default="", help="comma-separated mutant names")
    ap.add_argument("--ref", default=None, help="mutate this commit's tree (default: work tree)")
    ap.add_argument("--timeout", type=float, default=1200.0, help="seconds per mutant")
    ap.add_argument("--cold", action="store_true", help="every mutant from an empty cache")
    ap.add_argument(
        "--no-baseline",
        action="store_true",
        help="skip the unmutated run (no check that it is green; implies --cold)",
    )
    ap.add_argument("-v", "--verbose", action="store_true", help="print each failing test")
    args = ap.parse_args(argv)

    mutants = MUTANTS
    if args.only:
        wanted = set(args.only.split(","))
        unknown = wanted - {m.name for m in MUTANTS}
        if unknown:
            raise SystemExit(f"unknown mutants: {sorted(unknown)}")
        by_name = {m.name: m for m in MUTANTS}
        mutants = [by_name[n] for n in dict.fromkeys(args.only.split(","))]  # in that order

    work = Path(tempfile.mkdtemp(prefix="drake-snake-mutants-"))
    results = []
    try:
        pristine = work / "pristine"
        pristine.mkdir()
        copy_tree(pristine, args.ref)
        check(mutants, pristine)
        print(f"{len(mutants)} mutants, every snippet found exactly once", flush=True)
        if args.check:
            return 0
        # every run happens at the same path, so that the cached kernels of unchanged
        # files (same path, same mtime: copytree keeps it) stay valid for numba
        tree = work / "tree"
        warm = work / "warm-kernels"
        warm.mkdir()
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
        for d in kernel_caches(tree):
            shutil.copytree(d, warm / d.name)
        for i, m in enumerate(mutants, 1):
            shutil.rmtree(tree)
            shutil.copytree(pristine, tree)
            f = tree / m.path
            f.write_text(f.read_text().replace(m.snippet, m.replacement, 1))
            cache = Path(tempfile.mkdtemp(prefix="numba-cache-", dir=work))
            if not args.cold:
                for d in warm.iterdir():
                    shutil.copytree(d, tree / "drake_snake" / "__pycache__" / d.name)
            kernel = is_kernel_source(tree, m.path)
            a = pytest_args(tree, m.tests)
            if a is None:
                outcome, secs, tail = "no tests", 0.0, ""
            else:
                outcome, secs, tail = run_tests(tree, a, args.timeout, cache)
            shutil.rmtree(cache, ignore_errors=True)
            killed = outcome in ("fail", "timeout")
            verdict = "KILLED" if killed else "SURVIVED"
            if outcome.startswith("error") or outcome == "no tests":
                verdict = "ERROR"
            results.append((m, verdict, outcome))
            kernels = "recompiled" if (args.cold or kernel) else "reused"
            print(
                f"[{i:2d}/{len(mutants)}] {verdict:<8} {m.name:<36} {secs:5.0f} s "
                f"(kernels {kernels})",
                flush=True,
            )
            if args.verbose and killed:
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
    print(f"; {len(equivalent)} equivalent not counted" if equivalent else "")
    for m in survived:
        note = f" (equivalent: {m.equivalent})" if m.equivalent else ""
        print(f"  survived: {m.name} [{m.path}]{note}")
    for m in errors:
        print(f"  error: {m.name} [{m.path}]")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
