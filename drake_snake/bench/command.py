"""``drake-snake bench``: the command line, and one run of every section in order."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from drake_snake.bench import sets
from drake_snake.bench.gauntlet_section import section_gauntlet
from drake_snake.bench.insertion_section import section_insertion
from drake_snake.bench.machine import load_average, machine_info
from drake_snake.bench.obstacle_section import QUICK_CASES, section_obstacles
from drake_snake.bench.paper_sections import (
    load_pipe_scenarios,
    section_pipe,
    section_table_iii,
    section_table_iv,
)
from drake_snake.bench.report import tables_text, write_outputs
from drake_snake.bench.runner import (
    ALL_METHODS,
    DRAKE_IK,
    DRAKE_IK_TWO_PHASE,
    Bench,
    section_cold,
    section_path,
    section_random,
    section_scaling,
    warm_up,
)
from drake_snake.progress import Progress

__all__ = ["DEFAULT_OUT", "build_parser", "main", "run", "run_obstacles", "run_pipes"]

DEFAULT_OUT = Path("out") / "bench"


def build_parser():
    """The argument parser of ``drake-snake bench`` (every option has its help text)."""
    p = argparse.ArgumentParser(
        prog="drake-snake bench",
        description=(
            "Every IK method on the same targets, measured in one run: the headline "
            f"figures of SCFABRIK against Drake IK + SNOPT ({DRAKE_IK!r}, the program built "
            f"once; and the two-phase {DRAKE_IK_TWO_PHASE!r}) per mode, a warm "
            "path, the module-count sweep, the pipe scenarios, tables like the paper's "
            "III and IV, and follow-the-leader insertion on a base feed. Prints the "
            "tables; writes bench.json, bench.csv, tables.md and the PNG plots to --out."
        ),
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"small sets ({sets.QUICK.cold} cold targets per mode instead of "
        f"{sets.FULL.cold}; about a minute)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        default=str(DEFAULT_OUT),
        help=f"folder for bench.json, bench.csv, tables.md and the PNGs (default {DEFAULT_OUT})",
    )
    p.add_argument(
        "--methods",
        metavar="A,B",
        default=",".join(ALL_METHODS),
        help="comma-separated methods of the all-methods tables, a subset of: "
        + ", ".join(ALL_METHODS)
        + f" (the headline always runs scfabrik, {DRAKE_IK} and {DRAKE_IK_TWO_PHASE})",
    )
    p.add_argument(
        "--pipes",
        action="store_true",
        help="the pipe gauntlet only: every certified gauntlet waypoint tracked by each "
        "method in pose and pointing mode, margin 5 mm (with --quick: the first "
        "few certified pipes, no Drake IK)",
    )
    p.add_argument(
        "--obstacles",
        action="store_true",
        help="the obstacle gauntlet only: every certified helix-with-a-wall case solved by "
        "SCFABRIK per mode at its margin and at the margin + 1e-6 m (solved clear, status "
        f"flips, time; with --quick: the first {QUICK_CASES} cases per mode)",
    )
    p.add_argument(
        "--only",
        metavar="P,Q",
        default=None,
        help="with --pipes: only these gauntlet pipes, comma-separated indices, names "
        "(017_double_bend) or families (helix)",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        default=None,
        help="with --pipes: the gauntlet of a corpus model (a file in models/corpus/ "
        "with a certified set in drake_snake/data/, e.g. alternating_snake_20.urdf) "
        "instead of the paper arm's; SCFABRIK only",
    )
    p.add_argument(
        "--count",
        metavar="N",
        type=int,
        default=None,
        help="with --pipes: only the first N certified pipes (of those --only names); "
        "with --obstacles: the first N certified cases per mode",
    )
    p.add_argument("--no-plots", action="store_true", help="write tables and data only, no PNGs")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress line on stderr (there is none anyway when stderr is not a terminal)",
    )
    return p


def run(sizes, methods, progress):
    """Every section in order; returns the :class:`Bench` with its rows."""
    # Drake's solvers log a warning per failed solve; pydrake sets its logger up on
    # import, so import it before quietening it
    import pydrake.common  # noqa: F401

    logging.getLogger("drake").setLevel(logging.ERROR)
    bench = Bench(sizes=sizes, methods=tuple(methods), progress=progress)
    scenarios = load_pipe_scenarios(bench)
    warm_up(bench, scenarios)
    section_cold(bench)
    section_path(bench)
    section_random(bench)
    section_pipe(bench, scenarios)
    section_table_iii(bench)
    section_table_iv(bench, scenarios)
    section_scaling(bench)
    section_insertion(bench)
    section_obstacles(bench, sizes is sets.QUICK)
    bench.notes.append(
        f"Drake IK runs on fewer targets in the all-methods tables (random: "
        f"{sizes.random_drake}, path: {sizes.path_drake_steps}, pipe: every k-th waypoint "
        f"{sizes.pipe_drake_stride}); the headline runs it on every target"
    )
    return bench


def run_pipes(quick, methods, progress, certified=None, only=None, count=None, model=None):
    """The gauntlet section alone (``only`` / ``count``: a subset of the pipes, see
    :func:`drake_snake.bench.gauntlet_section.chosen_pipes`; ``model``: a corpus
    model's gauntlet); returns the :class:`Bench` with its rows."""
    import pydrake.common  # noqa: F401

    logging.getLogger("drake").setLevel(logging.ERROR)
    bench = Bench(sizes=sets.QUICK if quick else sets.FULL, methods=tuple(methods),
                  progress=progress)  # fmt: skip
    section_gauntlet(bench, quick, certified=certified, only=only, count=count, model=model)
    if not bench.rows.get("gauntlet"):
        bench.errors.append("gauntlet: no method produced a row")
    return bench


def run_obstacles(quick, progress, count=None):
    """The obstacle-gauntlet section alone (``count``: the first certified cases per
    mode); returns the :class:`Bench` with its rows."""
    bench = Bench(sizes=sets.QUICK if quick else sets.FULL, methods=("scfabrik",),
                  progress=progress)  # fmt: skip
    section_obstacles(bench, quick, count=count)
    if not bench.rows.get("obstacles"):
        bench.errors.append("obstacles: no row")
    return bench


def main(argv=None):
    """Run the benchmark; print the tables, write JSON/CSV/markdown and PNGs. Returns 0."""
    args = build_parser().parse_args(argv)
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    bad = [m for m in methods if m not in ALL_METHODS]
    if bad or not methods:
        raise ValueError(f"--methods must be a subset of {', '.join(ALL_METHODS)}, got {bad}")
    sizes = sets.QUICK if args.quick else sets.FULL
    out_dir = Path(args.out)
    t0 = time.perf_counter()
    machine = machine_info()
    progress = Progress("bench", enabled=not args.no_progress)
    if args.model is not None and not args.pipes:
        raise ValueError("--model goes with --pipes (the gauntlet of a corpus model)")
    if args.obstacles and (args.pipes or args.model is not None or args.only is not None):
        raise ValueError("--obstacles goes alone (with --quick or --count)")
    if args.obstacles:
        if args.count is not None and args.count < 1:
            raise ValueError(f"--count must be a positive integer, got {args.count}")
        bench = run_obstacles(args.quick, progress, count=args.count)
    elif args.pipes:
        only = None if args.only is None else args.only.split(",")
        if args.count is not None and args.count < 1:
            raise ValueError(f"--count must be a positive integer, got {args.count}")
        bench = run_pipes(args.quick, methods, progress, only=only, count=args.count,
                          model=args.model)  # fmt: skip
    else:
        bench = run(sizes, methods, progress)
    elapsed = time.perf_counter() - t0
    machine["load_average_end"] = load_average()
    write_outputs(bench, out_dir, machine, elapsed, args.quick, pipes=args.pipes,
                  obstacles=args.obstacles)  # fmt: skip
    if not args.no_plots:
        from drake_snake.bench.plots import draw_plots

        draw_plots(bench, out_dir)
    print(
        f"drake-snake bench{' --pipes' if args.pipes else ''}"
        f"{' --obstacles' if args.obstacles else ''}"
        f"{' --quick' if args.quick else ''}: {elapsed:.0f} s on "
        f"{machine['cpu']} ({machine['cores']} cores, load {machine['load_average']} at the "
        f"start, {machine['load_average_end']} at the end), Python {machine['python']}, "
        f"drake {machine['drake']}, numpy {machine['numpy']}, numba {machine['numba']}; "
        f"hot loop: {bench.hot_loop}"
    )
    print()
    print(tables_text(bench))
    for n in bench.notes:
        print(f"note: {n}")
    for c in bench.compiled_while_timing:
        print(f"warning: kernels compiled while timing {c['section']}: {', '.join(c['kernels'])}")
    for e in bench.errors:
        print(f"error: {e}")
    print(
        f"wrote {out_dir}/bench.json, bench.csv, tables.md" + ("" if args.no_plots else ", *.png")
    )
    return 0
