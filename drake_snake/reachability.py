"""A reachability map of a pipe, beyond the paper: for each depth along the centerline
and each tool roll about its tangent, whether SCFABRIK (§3-§4) finds a clear pose,
with the base fixed and with the base feed of the follow-the-leader insertion.

Each depth is one task, solved in the same order from the same starts whatever the
process that runs it, so the map does not depend on the worker count.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drake_snake import _jit, track
from drake_snake.arm import SnakeArm, finite_scalar
from drake_snake.chain import SerialChain
from drake_snake.insertion import DepthPlanner, SweptPath, _back_length
from drake_snake.pipe import Pipe
from drake_snake.solvers import solve
from drake_snake.solvers.scfabrik import scfabrik as scfabrik_kernel

__all__ = ["ReachMap", "default_feed_range", "reach_map"]

#: seeded random restarts of the fixed base's pointing solve when the straight start fails
RESTARTS = 2
#: feeds tried per depth: the follow-the-leader feed, then evenly more up to the mouth
FEED_SETTINGS = 3


@dataclass(frozen=True)
class ReachMap:
    """``fixed[i, j]`` / ``fed[i, j]``: a clear pose was found at ``depths[i]`` (m) with
    tool roll ``rolls[j]`` (rad, about the tangent, see
    :meth:`drake_snake.insertion.SweptPath.frame`), base fixed / on the feed; ``feed[i]``
    is the feed used at depth i (NaN where the follow-the-leader shape has none).
    ``fed`` is None when the map was made without a feed."""

    depths: np.ndarray
    rolls: np.ndarray
    fixed: np.ndarray
    fed: np.ndarray | None
    feed: np.ndarray | None
    feed_range: tuple | None
    clearance_margin: float
    seed: int

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (lengths in m, rolls in deg, cells as 0/1)."""
        return {
            "depths_m": self.depths.tolist(),
            "rolls_deg": np.degrees(self.rolls).tolist(),
            "fixed_base": self.fixed.astype(int).tolist(),
            "with_feed": None if self.fed is None else self.fed.astype(int).tolist(),
            "feed_m": None
            if self.feed is None
            else [None if math.isnan(f) else f for f in self.feed.tolist()],
            "feed_range_m": None if self.feed_range is None else list(self.feed_range),
            "clearance_margin_m": self.clearance_margin,
            "seed": self.seed,
            "reachable_fraction": {
                "fixed_base": float(self.fixed.mean()),
                "with_feed": None if self.fed is None else float(self.fed.mean()),
            },
        }

    def write_json(self, path: str | Path) -> str | Path:
        """Write :meth:`to_dict` as JSON to ``path``; returns ``path``."""
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, indent=1)
            fh.write("\n")
        return path

    def figure(self) -> Any:
        """A depth x roll heat map per base (matplotlib Figure, object API)."""
        from matplotlib.colors import ListedColormap
        from matplotlib.figure import Figure

        panels = [("fixed base", self.fixed)]
        if self.fed is not None:
            panels.append(("with the feed", self.fed))
        fig = Figure(figsize=(5.5 * len(panels), 4.2), layout="constrained")
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        cmap = ListedColormap(["#d9d9d9", "#2c7fb8"])
        d_mm, r_deg = self.depths * 1e3, np.degrees(self.rolls)
        step_d = d_mm[1] - d_mm[0] if d_mm.size > 1 else 1.0
        step_r = r_deg[1] - r_deg[0] if r_deg.size > 1 else 1.0
        extent = (
            d_mm[0] - step_d / 2,
            d_mm[-1] + step_d / 2,
            r_deg[0] - step_r / 2,
            r_deg[-1] + step_r / 2,
        )
        for ax, (title, grid) in zip(axes, panels, strict=True):
            ax.imshow(
                grid.T.astype(float),
                origin="lower",
                aspect="auto",
                extent=extent,
                cmap=cmap,
                vmin=0.0,
                vmax=1.0,
                interpolation="nearest",
            )
            ax.set_title(f"{title}: {100.0 * grid.mean():.0f}% reachable")
            ax.set_xlabel("tip depth along the centerline [mm]")
            ax.set_ylabel("tool roll [deg]")
        return fig

    def write_png(self, path: str | Path, dpi: int = 120) -> str | Path:
        """Write :meth:`figure` as a PNG to ``path``; returns ``path``."""
        self.figure().savefig(path, dpi=dpi)
        return path


def default_feed_range(arm: SnakeArm | SerialChain, pipe: Pipe) -> tuple[float, float]:
    """From the whole arm behind the mouth to the base at the mouth (m)."""
    mouth = float(pipe.entry_point[0])
    return (min(0.0, mouth - arm.length), mouth)


def _fixed_arm(arm: SnakeArm | SerialChain) -> SnakeArm | SerialChain:
    return arm.with_feed_range(None) if arm.has_feed else arm


def _roll_of(X: np.ndarray, X_ref: np.ndarray) -> float:
    """The roll (rad) of tool pose X about X_ref's x axis, from X_ref's y axis."""
    y = X[:3, 1]
    return math.atan2(float(y @ X_ref[:3, 2]), float(y @ X_ref[:3, 1]))


def _sweep(
    arm: SnakeArm,
    pipe: Pipe,
    path: Any,
    depth: float,
    rolls: np.ndarray,
    q_start: np.ndarray,
    X_shift: np.ndarray,
    margin: float,
) -> np.ndarray:
    """Cells reached by continuation: from the start shape's own roll, the tool turns
    each way, one roll of the grid at a time, each pose solved by SCFABRIK from the
    previous answer; a way ends at its first roll not found."""
    found = np.zeros(rolls.size, dtype=bool)
    X_ref = path.frame(depth)
    X0 = np.linalg.inv(X_shift) @ arm.fk(q_start)  # the start's tool pose in B
    r0 = _roll_of(X0, X_ref)
    # signed turn from r0 to each grid roll, in (-pi, pi]
    turn = np.array([math.remainder(r - r0, 2.0 * math.pi) for r in rolls])
    for sign in (1.0, -1.0):
        order = [j for j in np.argsort(sign * turn, kind="stable") if sign * turn[j] >= 0.0]
        q, X_prev = q_start, X_shift @ X0
        pipe_F = pipe_at(pipe, X_shift)
        for j in order:
            X = X_shift @ path.frame(depth, rolls[j])
            # Alg. 4's step (track) from the last pose: local, then sub-steps, then global
            res = track(
                arm, [X_prev, X], mode="pose", pipe=pipe_F, q0=q, clearance_margin=margin
            ).results[1]
            if not res.success:
                break
            found[j], q, X_prev = True, res.q, X
    return found


_PIPES = {}


def pipe_at(pipe: Pipe, X_shift: Any) -> Pipe:
    """The pipe in the frame of the base at a feed (X_shift maps B to it), cached.

    An entry holds the pipe it was made from: keyed by ``id(pipe)`` alone, a new pipe
    that reused a freed one's id would get the freed one's copy; held, the id cannot
    be reused while the entry lives, and the identity check says so."""
    key = (id(pipe), X_shift.tobytes())
    hit = _PIPES.get(key)
    if hit is not None and hit[0] is pipe:
        return hit[1]
    if len(_PIPES) > 4:
        _PIPES.clear()
    p = pipe if not np.any(X_shift != np.eye(4)) else pipe.transformed(X_shift)
    _PIPES[key] = (pipe, p)
    return p


def _depth_task(args: tuple[Any, ...]) -> tuple[np.ndarray, np.ndarray | None, float]:
    """One row of the map: (fixed row, fed row, feed) at one depth."""
    arm, pipe, fed_arm, path, depth, rolls, margin, seed, index = args
    rng = np.random.default_rng([seed, index])
    eye = np.eye(4)
    # fixed base: the pointing pose solved from the straight arm, then seeded restarts
    fixed = np.zeros(rolls.size, dtype=bool)
    X_t = path.frame(depth)
    starts = [np.zeros(arm.nq)] + [rng.uniform(arm.q_lower, arm.q_upper) for _ in range(RESTARTS)]
    for q0 in starts:
        res = solve(arm, X_t, mode="pointing", q0=q0, pipe=pipe, clearance_margin=margin)
        if res.success:
            fixed = _sweep(arm, pipe, path, depth, rolls, res.q, eye, margin)
            break
        if res.status.value == "unreachable":
            break
    if fed_arm is None:
        return fixed, None, math.nan
    planner = DepthPlanner(fed_arm, pipe, "pointing", margin, path)
    lo, hi = planner.feed_lo, planner.feed_hi
    step = planner.plan(depth)
    f, q_aim, status = step.feed, step.q, step.status
    # the base fixed at zero feed is one setting of the feed
    fed = fixed.copy() if lo <= 0.0 <= hi else np.zeros(rolls.size, dtype=bool)
    # the follow-the-leader feed leaves no slack to wind the roll with; more feed does
    for k in range(FEED_SETTINGS):
        if fed.all():
            break
        f_k = f + (hi - f) * k / FEED_SETTINGS
        X_F = np.eye(4)
        X_F[0, 3] = -f_k
        q0 = q_aim
        if k > 0 or status.value != "converged":
            res = solve(
                fed_arm,
                X_F @ X_t,
                mode="pointing",
                q0=q_aim,
                pipe=pipe_at(pipe, X_F),
                clearance_margin=margin,
            )
            if not res.success:
                continue
            q0 = res.q
        fed |= _sweep(fed_arm, pipe, path, depth, rolls, q0, X_F, margin)
    return fixed, fed, f


def _warm_free_space(arm: SnakeArm) -> None:
    """Compile (or load) the free-space solver kernels here: the distal modules of a
    pointing plan are re-aimed without the pipe first, which the first depth may not
    need but a later one, in a worker, would."""
    X = arm.fk(np.full(arm.nq, 0.1))
    for mode in ("pointing", "pose"):
        solve(arm, X, mode=mode)


def _warm_position_plan(
    fed_arm: SnakeArm | None, pipe: Pipe, path: Any, depth: float, margin: float
) -> None:
    """Compile (or load) the position-mode plan's kernels here: a pointing plan whose
    exact shape does not fit falls back on the position-mode follow-the-leader step,
    which the first depth may not need but a later one, in every worker, would."""
    if fed_arm is not None:
        DepthPlanner(fed_arm, pipe, "position", margin, path).plan(depth)


class _Progress:
    """A one-line progress bar on stderr, drawn only when stderr is a terminal."""

    def __init__(self, total: int, enabled: bool | None = None, stream: Any = None) -> None:
        self.stream = sys.stderr if stream is None else stream
        tty = getattr(self.stream, "isatty", lambda: False)()
        self.enabled = tty if enabled is None else bool(enabled) and tty
        self.total, self.done, self.t0 = total, 0, time.perf_counter()

    def step(self) -> None:
        self.done += 1
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        elapsed = time.perf_counter() - self.t0
        self.stream.write(
            f"\rreach [{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"depths, {elapsed:.1f} s"
        )
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def _count(name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _grid(pipe: Pipe, depths: Any, rolls: Any) -> tuple[np.ndarray, np.ndarray]:
    """The map's depths (m) and rolls (rad) from counts or values (see :func:`reach_map`)."""
    if isinstance(depths, (int, np.integer)) and not isinstance(depths, bool):
        d = np.linspace(0.0, pipe.length, _count("depths", depths, 2))
    else:
        d = np.asarray(depths, dtype=float)
        if d.ndim != 1 or d.size == 0 or not np.all(np.isfinite(d)):
            raise ValueError("depths must be a count or a non-empty 1-D array of finite depths")
        if np.any(d < 0.0) or np.any(d > pipe.length):
            raise ValueError(f"depths must lie in [0, {pipe.length:.6g}] m")
    if isinstance(rolls, (int, np.integer)) and not isinstance(rolls, bool):
        r = np.arange(_count("rolls", rolls)) * (2.0 * math.pi / int(rolls))
    else:
        r = np.asarray(rolls, dtype=float)
        if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r)):
            raise ValueError("rolls must be a count or a non-empty 1-D array of finite angles")
    return d, r


def _rows(tasks: list[Any], workers: int, bar: Any) -> list[Any]:
    """The rows of the map (:func:`_depth_task` of each task, in task order), in this
    process or over ``workers`` processes."""
    rows = []
    if workers == 1:
        for t in tasks:
            rows.append(_depth_task(t))
            bar.step()
    else:
        # the first row here, before the workers start: it compiles the kernels into
        # the on-disk cache once, which every worker then loads (else each would
        # compile its own)
        if not _jit.in_disk_cache(scfabrik_kernel):
            print(
                f"drake-snake reach: compiling the kernels in this process before starting "
                f"{workers} workers (they load them from the cache)",
                file=sys.stderr,
                flush=True,
            )
        fixed_arm, pipe, fed_arm, path, depth, _, margin, _, _ = tasks[0]
        _warm_free_space(fixed_arm)
        _warm_position_plan(fed_arm, pipe, path, depth, margin)
        rows.append(_depth_task(tasks[0]))
        bar.step()
        if len(tasks) > 1:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                # map() yields in task order, so the map is the same for any worker count
                for row in pool.map(_depth_task, tasks[1:], chunksize=1):
                    rows.append(row)
                    bar.step()
    return rows


def reach_map(
    arm: SnakeArm | SerialChain,
    pipe: Pipe,
    depths: Any = 100,
    rolls: Any = 72,
    clearance_margin: float = 0.0,
    feed_range: Any = "auto",
    workers: int | None = None,
    seed: int = 0,
    progress: bool | None = None,
) -> ReachMap:
    """The :class:`ReachMap` of ``pipe`` (in B) for ``arm``.

    ``depths``: a count (evenly from the mouth to the pipe's end) or the depths (m);
    ``rolls``: a count (evenly over a turn) or the rolls (rad). Each cell is a pose
    target on the centerline, the tool along the tangent and rolled, solved by SCFABRIK
    with the pipe, warm-started from the previous roll's answer, then from the straight
    arm (fixed base) or the follow-the-leader pointing shape (feed), then ``RESTARTS``
    seeded random starts. ``feed_range``: "auto" (the arm's, else
    :func:`default_feed_range`), a (lo, hi) pair, or None (fixed base only).
    ``workers``: processes (default: the machine's cores; 1 runs in this process).
    ``progress``: None draws a bar on stderr when it is a terminal, False never.
    """
    if not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")
    if not isinstance(pipe, Pipe):
        raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
    margin = finite_scalar("clearance_margin", clearance_margin)
    if margin < 0.0:
        raise ValueError(f"clearance_margin must be >= 0, got {clearance_margin!r}")
    pipe.check_arm(arm, margin)
    d, r = _grid(pipe, depths, rolls)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if isinstance(feed_range, str):
        if feed_range != "auto":
            raise ValueError(
                f"feed_range must be 'auto', a (lo, hi) pair or None, got {feed_range!r}"
            )
        feed_range = arm.feed_range if arm.has_feed else default_feed_range(arm, pipe)
    fed_arm = None if feed_range is None else arm.with_feed_range(feed_range)
    # the swept path once for all depths (a ValueError if the mouth is off the feed axis)
    path = SweptPath(pipe, _back_length(arm if fed_arm is None else fed_arm, pipe))
    if fed_arm is not None:
        path.check_feed_axis()
    workers = (os.cpu_count() or 1) if workers is None else _count("workers", workers)
    fixed_arm = _fixed_arm(arm)
    tasks = [
        (fixed_arm, pipe, fed_arm, path, float(depth), r, margin, int(seed), i)
        for i, depth in enumerate(d)
    ]
    rows = _rows(tasks, workers, _Progress(len(tasks), enabled=progress))
    fixed = np.array([row[0] for row in rows])
    fed = None if fed_arm is None else np.array([row[1] for row in rows])
    feed = None if fed_arm is None else np.array([row[2] for row in rows])
    return ReachMap(
        depths=d,
        rolls=r,
        fixed=fixed,
        fed=fed,
        feed=feed,
        feed_range=None if feed_range is None else tuple(float(v) for v in feed_range),
        clearance_margin=margin,
        seed=int(seed),
    )


def main_reach(args: argparse.Namespace) -> int:
    """``drake-snake reach SCENARIO``: the map of a scenario's pipe, as JSON and PNG."""
    from drake_snake.scenario import load_scenario

    sc = load_scenario(args.scenario)
    from drake_snake.scenario import _snake_arm

    arm, pipe = _snake_arm(sc, "the reach map"), sc.make_pipe()
    if pipe is None:
        raise ValueError(f"scenario {sc.name!r} has no pipe to map")
    margin = sc.controller.clearance_margin if args.margin is None else args.margin
    feed_range = None if args.no_feed else ("auto" if args.feed is None else tuple(args.feed))
    if feed_range == "auto":
        try:
            SweptPath(pipe).check_feed_axis()
        except ValueError as exc:
            print(f"drake-snake reach: the base fixed only ({exc})", file=sys.stderr)
            feed_range = None
    t0 = time.perf_counter()
    rmap = reach_map(
        arm,
        pipe,
        depths=args.depths,
        rolls=args.rolls,
        clearance_margin=margin,
        feed_range=feed_range,
        workers=args.workers,
        seed=args.seed,
        progress=False if args.no_progress else None,
    )
    elapsed = time.perf_counter() - t0
    out = Path(args.out or "out")
    json_path = Path(args.json) if args.json else out / f"{sc.name}_reach.json"
    png_path = Path(args.png) if args.png else out / f"{sc.name}_reach.png"
    for path in (json_path, png_path):
        path.parent.mkdir(parents=True, exist_ok=True)
    rmap.write_json(json_path)
    rmap.write_png(png_path)
    frac = rmap.to_dict()["reachable_fraction"]
    fed = "" if frac["with_feed"] is None else f", with the feed {100 * frac['with_feed']:.1f}%"
    print(
        f"{sc.name}: {rmap.depths.size} depths x {rmap.rolls.size} rolls in {elapsed:.1f} s; "
        f"reachable with the base fixed {100 * frac['fixed_base']:.1f}%{fed}"
    )
    print(f"wrote {json_path} and {png_path}")
    return 0


def add_reach_arguments(p: argparse.ArgumentParser) -> None:
    """The ``reach`` subcommand's options (for drake_snake.cli)."""
    p.add_argument("scenario", help="a scenario YAML file or a built-in scenario name")
    p.add_argument("--depths", type=int, default=100, help="depths along the centerline")
    p.add_argument("--rolls", type=int, default=72, help="tool rolls over a turn")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random restarts")
    p.add_argument(
        "--margin",
        type=float,
        default=None,
        help="clearance margin [m] (default: the scenario's controller.clearance_margin)",
    )
    p.add_argument(
        "--feed",
        type=float,
        nargs=2,
        default=None,
        metavar=("LO", "HI"),
        help="feed range [m] (default: the scenario arm's feed_range, else one chosen from the "
        "pipe's mouth when its entry allows a feed)",
    )
    p.add_argument("--no-feed", action="store_true", help="map the fixed base only")
    p.add_argument(
        "--out", default=None, metavar="DIR", help="folder for the JSON and PNG (default: ./out)"
    )
    p.add_argument("--json", default=None, metavar="PATH", help="the map (default: in --out)")
    p.add_argument("--png", default=None, metavar="PATH", help="the heat map (default: in --out)")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar on stderr (none is drawn off a terminal anyway)",
    )
