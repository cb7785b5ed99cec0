"""The bench's obstacle gauntlet (§4.2 with an obstacle half-space, on the cases of
:mod:`drake_snake.obstacle_gauntlet`): every certified case solved by SCFABRIK per
mode at its margin and at the margin + 1e-6 m, judged by
:func:`drake_snake.obstacle_gauntlet.sampled_clearance` and the arm's FK, not by the
solver's own measure.

Per mode: the cases certified, those solved clear (CONVERGED, within the tolerances by
FK, clear of the wall by the margin), the status flips under the 1e-6 m margin change,
the solve time (median, largest) and the most iterations a solve used.
"""

from __future__ import annotations

import time

from drake_snake.obstacle_gauntlet import certified_cases, evaluate, load_certified, summarise
from drake_snake.solvers.types import MODES
from drake_snake.warmup import warm_up

__all__ = ["OBSTACLE_COLUMNS", "QUICK_CASES", "section_obstacles"]

#: how many certified cases per mode the quick variant solves (the first ones)
QUICK_CASES = 20
#: (header, key, format) of the obstacle-gauntlet table
OBSTACLE_COLUMNS = [
    ("mode", "mode", "s"),
    ("certified", "cases", "d"),
    ("solved clear", "solved_clear", "d"),
    ("solved clear %", "solved_frac", "pct"),
    ("flips +1e-6 m", "flips", "d"),
    ("t med ms", "t_med_ms", ".3g"),
    ("t max ms", "t_max_ms", ".3g"),
    ("max iters", "iterations_max", "d"),
]


def section_obstacles(bench, quick, certified=None, count=None):
    """The obstacle-gauntlet table (``bench.rows["obstacles"]``): per mode the first
    ``count`` certified cases (all; quick: :data:`QUICK_CASES`)."""
    cert = load_certified() if certified is None else certified
    if quick:
        count = QUICK_CASES if count is None else min(count, QUICK_CASES)
    # load every kernel the solves reach (the retries' too) before anything is timed
    warm_up()
    for mode in MODES:
        idx = certified_cases(cert, mode)
        if len(idx):
            bench.guarded(f"obstacles warm-up {mode}", evaluate, cert, mode, 1)
    for mode in MODES:
        n = len(certified_cases(cert, mode, count))
        bench.progress.start(f"obstacle gauntlet {mode}", n)
        t0 = time.perf_counter()
        rows = bench.timed(f"obstacles {mode}", evaluate, cert, mode, count)
        bench.progress.finish("")
        if not rows:
            continue
        s = summarise(rows)
        s.update(section="obstacles", mode=mode, total_s=time.perf_counter() - t0)
        bench.add("obstacles", s)
    return bench.rows.get("obstacles", [])
