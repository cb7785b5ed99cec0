"""Generated mutants: mutmut 3 over one module of the package at a time (a shard),
each against its own test subset, incrementally; prints the score per module and the
survivors.

Every shard runs in its own work folder ``out/mutmut/<module>/`` (a copy of the
package, the tests, the models and the scenario files, with a ``setup.cfg`` naming
the one module to mutate and its tests), so shards never share mutmut's state and a
module's results stay until its source or its tests change: the copy is keyed by a
hash of them, and a shard whose key is unchanged resumes where it stopped (mutmut
skips the mutants it already checked). The numba kernels are not mutated (mutmut
leaves decorated functions alone); the copy starts with the tree's compiled kernels
(a shard of a module that holds kernels recompiles them once). Mutants of the kernels
are the curated list's (``tools/mutants.py``).

``tools/equivalent_mutants.txt`` lists the survivors argued equivalent (one
``<mutant name>  <reason>`` a line); they are reported but not counted.

    python tools/generated_mutants.py reachability scenario   # shards to run
    python tools/generated_mutants.py --report                 # scores of the shards run
    python tools/generated_mutants.py --list                   # the modules and their tests
    python tools/generated_mutants.py reachability --only 'x__sweep__*'  # some functions

Slow: minutes per module on a shared machine (each mutant reruns the tests that reach
the mutated function, in a forked process). Runs under ``nice -n 15``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / "out" / "mutmut"
EQUIVALENT = ROOT / "tools" / "equivalent_mutants.txt"

# module -> the tests that exercise it (pytest arguments: files and -k expressions);
# the kernel modules (arm, scene, insertion, pipe_clearance, solvers) hold kernels
# that mutmut leaves alone, their Python functions are mutated as any other
SHARDS = {
    "reachability": [
        "tests/test_reachability.py",
        "tests/test_reach_command.py",
        "tests/test_unlisted_bugs.py",
    ],
    "scenario": [
        "tests/test_scenario.py",
        "tests/test_scenario_keys.py",
        "tests/test_boundaries.py",
    ],
    "tracking": [
        "tests/test_tracking.py",
        "tests/test_tracking_events.py",
        "tests/test_tracking_bends.py",
        "tests/test_unlisted_bugs.py",
    ],
    "pipe": ["tests/test_pipe.py", "tests/test_unlisted_bugs.py"],
    "controller": [
        "tests/test_controller.py",
        "tests/test_controller_faults.py",
        "tests/test_rate_limit.py",
        "tests/test_status_boundaries.py",
        "tests/test_insertion_station.py",
        "tests/test_unlisted_bugs.py",
        "tests/test_boundaries.py",
    ],
    "station": [
        "tests/test_station.py",
        "tests/test_hardware_station.py",
        "tests/test_boundaries.py",
    ],
    "scene": ["tests/test_scene.py", "tests/test_unlisted_bugs.py"],
    "insertion": [
        "tests/test_insertion.py",
        "tests/test_insertion_station.py",
        "tests/test_unlisted_bugs.py",
    ],
    "demo": ["tests/test_demo.py"],
    "cli": ["tests/test_demo.py", "tests/test_reachability.py", "tests/test_reach_command.py"],
    "model": ["tests/test_model.py", "tests/test_insertion_station.py"],
    "arm": ["tests/test_arm.py"],
}

# mutmut's exit codes (mutmut.stats.status_by_exit_code)
KILLED = {1, 3, 36, 24, -24, 152, 255, -9, -11, 37}
SURVIVED = {0}
NO_TESTS = {5, 33}


def _module_path(module):
    return f"drake_snake/{module}.py"


def _key(module, base=ROOT):
    """A hash of what the shard's results depend on, in the tree at ``base``: the
    package, the shard's test files, the tests' helpers (conftest and the modules not
    named test_*), the configuration this file writes."""
    h = hashlib.sha256()
    tests = [base / t for t in SHARDS[module] if t.endswith(".py")]
    helpers = [p for p in (base / "tests").glob("*.py") if not p.name.startswith("test_")]
    files = sorted((base / "drake_snake").rglob("*.py")) + sorted(set(tests + helpers))
    for p in files:
        if "__pycache__" in p.parts or not p.exists():
            continue
        h.update(str(p.relative_to(base)).encode())
        h.update(p.read_bytes())
    h.update(json.dumps(SHARDS[module]).encode())
    return h.hexdigest()[:16]


def _setup_cfg(module):
    tests = "\n    ".join(SHARDS[module])
    return (
        "[mutmut]\n"
        "source_paths = drake_snake\n"
        f"only_mutate = {_module_path(module)}\n"
        "also_copy =\n    models\n    diagrams\n"
        f"pytest_add_cli_args_test_selection =\n    {tests}\n"
        "pytest_add_cli_args =\n    -p\n    no:cacheprovider\n    -x\n"
        "use_git_change_detection = false\n"
    )


def _prepare(module):
    """The shard's work folder, fresh when its key changed; returns it."""
    work = WORK / module
    key = _key(module)
    stamp = work / "KEY"
    if stamp.exists() and stamp.read_text() == key:
        return work
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("drake_snake", "tests", "models", "diagrams"):
        shutil.copytree(ROOT / name, work / name, ignore=ignore)
    # the compiled kernels (their cache is keyed by the kernel sources, not the path:
    # reused as long as the mutated module holds no kernel)
    for kernels in (ROOT / "drake_snake" / "__pycache__").glob("kernels-*"):
        shutil.copytree(kernels, work / "drake_snake" / "__pycache__" / kernels.name)
    shutil.copy2(ROOT / "pyproject.toml", work / "pyproject.toml")
    (work / "setup.cfg").write_text(_setup_cfg(module))
    stamp.write_text(_key(module, work))
    return work


def _mutmut():
    exe = Path(sys.executable).with_name("mutmut")
    if not exe.exists():
        raise SystemExit("mutmut is not installed: pip install -e '.[dev]'")
    return str(exe)


def run_shard(module, max_children, only=()):
    work = _prepare(module)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(work)
    t0 = time.perf_counter()
    cmd = ["nice", "-n", "15", _mutmut(), "run", "--max-children", str(max_children)]
    # mutmut takes mutant names or fnmatch patterns of them (and then reruns those)
    cmd += [f"drake_snake.{module}.{pattern}" for pattern in only]
    print(f"[{module}] {' '.join(cmd[3:])} in {work.relative_to(ROOT)}", flush=True)
    rc = subprocess.call(cmd, cwd=work, env=env)
    seconds = time.perf_counter() - t0
    with open(work / "SECONDS", "a") as fh:
        fh.write(f"{seconds:.0f}\n")
    print(f"[{module}] mutmut exited {rc} after {seconds:.0f} s", flush=True)
    return rc


def _equivalent():
    out = {}
    if EQUIVALENT.exists():
        for line in EQUIVALENT.read_text().splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                name, _, reason = line.partition(" ")
                out[name] = reason.strip()
    return out


def shard_results(module):
    """{mutant name: exit code} of a shard run (None when never run)."""
    meta = WORK / module / "mutants" / (_module_path(module) + ".meta")
    if not meta.exists():
        return None
    data = json.loads(meta.read_text())
    return data.get("exit_code_by_key", {})


def report(modules):
    equivalent = _equivalent()
    rows = []
    for module in modules:
        res = shard_results(module)
        if res is None:
            continue
        killed = [k for k, v in res.items() if v in KILLED]
        survived = [k for k, v in res.items() if v in SURVIVED]
        untested = [k for k, v in res.items() if v in NO_TESTS]
        unchecked = [k for k, v in res.items() if v is None]
        counted = [k for k in survived if k not in equivalent]
        scored = len(killed) + len(counted) + len(untested)
        score = len(killed) / scored if scored else 1.0
        runs = WORK / module / "SECONDS"
        seconds = sum(int(t) for t in runs.read_text().split()) if runs.exists() else "?"
        stale = (WORK / module / "KEY").read_text() != _key(module)
        rows.append((module, score, len(killed), scored, untested, counted, survived, unchecked))
        flag = " (stale: the source or the tests changed since)" if stale else ""
        print(
            f"{module:14s} {100 * score:5.1f} % killed: {len(killed)} of {scored} "
            f"({len(survived) - len(counted)} equivalent, {len(untested)} reached by no "
            f"test, {len(unchecked)} not run; {seconds} s of runs){flag}"
        )
        for k in counted + untested:
            print(f"    {'survived' if k in counted else 'no tests'}: {k}")
    if not rows:
        print("no shard has run yet: python tools/generated_mutants.py MODULE ...")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help=f"shards to run, of {sorted(SHARDS)}")
    ap.add_argument("--report", action="store_true", help="only print the shards' scores")
    ap.add_argument("--list", action="store_true", help="the modules and their tests")
    ap.add_argument("--max-children", type=int, default=1, help="parallel mutants (default 1)")
    ap.add_argument(
        "--only",
        nargs="+",
        default=(),
        metavar="PATTERN",
        help="only the mutants of these functions (fnmatch of mutmut's names after the "
        "module, e.g. 'x_reach_map__*' or 'x__sweep__*'); each shard runs them",
    )
    args = ap.parse_args(argv)
    if args.list:
        for module, tests in SHARDS.items():
            print(f"{module:14s} {' '.join(tests)}")
        return 0
    unknown = [m for m in args.modules if m not in SHARDS]
    if unknown:
        ap.error(f"unknown modules {unknown}; the shards are {sorted(SHARDS)}")
    if not args.report:
        for module in args.modules:
            run_shard(module, args.max_children, args.only)
    report(args.modules or list(SHARDS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
