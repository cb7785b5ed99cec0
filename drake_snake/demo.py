"""Closed-loop runs of a scenario: simulate the station, measure, record, plot.

``run_scenario`` is what ``drake-snake demo`` and ``drake-snake run`` call. Every
figure in its summary is measured on the simulated plant and SceneGraph, not taken
from the solver: the tool pose is the plant's, the clearances are SceneGraph's signed
distances between the arm's capsules and the wall pieces / obstacles.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from pathlib import Path
from typing import IO, Any, NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_snake.controller import STATUS_INDEX
from drake_snake.environment import clearances_from_query
from drake_snake.progress import Progress
from drake_snake.solvers import orientation_error
from drake_snake.station import MakeSnakeStation
from drake_snake.visualization import (
    make_meshcat,
    plot_joint_angles,
    start_recording,
    stop_recording,
    write_html,
)

__all__ = [
    "CLEARANCE_PROBE",
    "DEFAULT_HTML",
    "DEFAULT_OUT",
    "DEFAULT_PNG",
    "format_summary",
    "summary_warnings",
    "main_demo",
    "main_run",
    "run_scenario",
]

DEFAULT_SCENARIO = "curved_pipe"
#: Where the CLI writes when given no ``--out``.
DEFAULT_OUT = Path("out")
DEFAULT_HTML = DEFAULT_OUT / "demo.html"
DEFAULT_PNG = DEFAULT_OUT / "joint_angles.png"
#: SceneGraph max_distance (m) of the clearance measurement; farther is reported as
#: "> CLEARANCE_PROBE" (a finite bound keeps the broadphase cheap).
CLEARANCE_PROBE = 0.1


def _sample_times(duration: float, period: float, extra: Any) -> np.ndarray:
    ticks = np.arange(1, int(math.floor(duration / period + 1e-9)) + 1) * period
    t = np.concatenate([ticks, [duration], [e for e in extra if 0.0 < e <= duration + 1e-12]])
    return np.unique(np.round(t, 12))


class _ClearanceProbe(LeafSystem):
    """[wall, obstacles]: SceneGraph's minimum signed distance (m) from the arm to the
    pipe wall pieces and to the obstacles of a station's queried scene, within
    :data:`CLEARANCE_PROBE` (+inf when nothing is nearer), computed when read."""

    def __init__(self, scene: Any) -> None:
        super().__init__()
        self._arm = frozenset(scene.arm_geometry_ids)
        self._groups = {
            "wall": frozenset(scene.pipe_geometry_ids),
            "obstacles": frozenset(scene.obstacle_geometry_ids),
        }
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject())
        )
        self.DeclareVectorOutputPort("clearance", 2, self._calc)

    def _calc(self, context: Any, output: Any) -> None:
        c = clearances_from_query(
            self._query.Eval(context), self._arm, self._groups, CLEARANCE_PROBE
        )
        output.SetFromVector([c["wall"], c["obstacles"]])


class _Run(NamedTuple):
    """A station in a diagram with the run's loggers, and its simulator."""

    station: Any
    simulator: Any
    loggers: dict[str, Any]


def _build_run(scenario: Any, meshcat: Any, options: dict[str, Any], probe: bool) -> _Run:
    """The station beside loggers of its ``arm_state``, ``q_commanded`` and
    ``controller_status`` (and, with ``probe``, SceneGraph's clearances), each sampled
    every controller period, and the simulator of the two (``scenario.simulator_config``)."""
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeSnakeStation(scenario, meshcat, **options))
    period = scenario.controller_period
    loggers = {
        name: LogVectorOutput(station.GetOutputPort(name), builder, publish_period=period)
        for name in ("arm_state", "q_commanded", "controller_status")
    }
    if probe:
        clearance = builder.AddSystem(_ClearanceProbe(station.scene))
        builder.Connect(station.GetOutputPort("query_object"), clearance.get_input_port())
        loggers["clearance"] = LogVectorOutput(
            clearance.get_output_port(), builder, publish_period=period
        )
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    return _Run(station, simulator, loggers)


def _advance(simulator: Any, t: float) -> None:
    """``simulator.AdvanceTo(t)``; SAP's stall named with its cure."""
    try:
        simulator.AdvanceTo(t)
    except RuntimeError as exc:
        if "SAP solver failed to converge" not in str(exc):
            raise
        # at rest the station's preload (station.PD_PRELOAD_ULPS) keeps SAP
        # converging; what is left is a stiff contact or a diverging command
        t_now = simulator.get_mutable_context().get_time()
        raise RuntimeError(
            f"the plant's SAP solver stalled at t = {t_now:.3f} s; softer joint gains may "
            "cure it, e.g. run_scenario(..., station_options={'pd_bandwidth': 60.0})"
        ) from exc


def _sample_now(run: _Run) -> dict[str, np.ndarray]:
    """What the loggers record, read at the simulator's time (an instant off their grid)."""
    context = run.simulator.get_mutable_context()
    out = {}
    for name, logger in run.loggers.items():
        port = logger.get_input_port()
        out[name] = np.array(port.Eval(logger.GetMyContextFromRoot(context)), dtype=float)
    return out


def _simulate(run: _Run, scenario: Any, duration: float, bar: Progress) -> tuple[dict, list]:
    """Run to ``duration``: the logged samples every controller period (and at the
    waypoint times and the end, when off that grid) as arrays by logger, in time order
    (key "t" the times), and at the end of each waypoint's hold the tracking: (i, the
    plant tool's position and rotation error against waypoint i, the status's
    position_error, orientation_error and motion)."""
    station, simulator = run.station, run.simulator
    source = station.target_source()
    wp_times = {round(source.waypoint_time(i), 12): i for i in range(source.waypoints.shape[0])}
    times = _sample_times(duration, scenario.controller_period, wp_times)
    period = scenario.controller_period
    ticks = np.arange(1, int(math.floor(duration / period + 1e-9)) + 1) * period
    grid = set(np.round(ticks, 12).tolist())
    # read here too (the loggers may lack an instant of the grid's that ends the run)
    read = {t for t in times if t not in grid or t in wp_times} | {times[-1]}
    # the progress bar's stops, on the grid (a simulation of a discrete system does not
    # depend on where AdvanceTo stops)
    every = max(1, len(grid) // 100)
    stops = sorted(read | {t for t in times[every - 1 :: every] if t in grid})
    context = simulator.get_mutable_context()
    status_port = station.GetOutputPort("controller_status")
    extra_t, extra, track = [], [], []
    wall_start = time.perf_counter()
    for t in stops:
        _advance(simulator, float(t))
        if t in read:
            extra_t.append(float(t))
            extra.append(_sample_now(run))
        i = wp_times.get(t)
        if i is not None:
            X = station.tool_pose(context)
            Xd = source.waypoints[i]
            status = status_port.Eval(station.GetMyContextFromRoot(context))
            track.append(
                (
                    i,
                    float(np.linalg.norm(X[:3, 3] - Xd[:3, 3])),
                    orientation_error("pose", X[:3, :3], Xd[:3, :3]),
                    float(status[STATUS_INDEX["position_error"]]),
                    float(status[STATUS_INDEX["orientation_error"]]),
                    float(status[STATUS_INDEX["motion"]]),
                )
            )
        if bar.active:
            rtf = t / max(time.perf_counter() - wall_start, 1e-9)
            bar.update(float(t), f"t = {t:6.2f} s  real-time x{rtf:4.1f}")
    return _merged_logs(run, duration, extra_t, extra), track


def _merged_logs(
    run: _Run, duration: float, extra_t: list[float], extra: list[dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """Each logger's samples in (0, duration] with the ones read off their grid, in
    time order; key "t" the times."""
    context = run.simulator.get_mutable_context()
    logs = {name: logger.FindLog(context) for name, logger in run.loggers.items()}
    t = next(iter(logs.values())).sample_times()
    keep = (t > 0.0) & (t <= duration + 1e-12)
    # the instants read off the loggers' grid (what they logged is theirs)
    logged = set(np.round(t[keep], 12).tolist())
    off = [k for k, tk in enumerate(extra_t) if float(np.round(tk, 12)) not in logged]
    times = np.concatenate([t[keep], [extra_t[k] for k in off]])
    order = np.argsort(times, kind="stable")
    out = {"t": times[order]}
    for name, log in logs.items():
        rows = log.data().T[keep]
        if off:
            rows = np.vstack([rows, [extra[k][name] for k in off]])
        out[name] = rows[order]
    return out


def _summary(
    scenario: Any,
    station: Any,
    logs: dict[str, np.ndarray],
    track: list[tuple[Any, ...]],
    measured_by_controller: bool,
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The run's figures from its logs (see :func:`format_summary`), and the series
    (the summary's ``_log``) without the wall and CPU times, the meshcat and the files."""
    arm = station.arm
    # an arm on a base feed: the plant's positions are [feed, q]
    nf = 1 if arm.has_feed else 0
    nx = logs["q_commanded"].shape[1]
    q_all, qc_all, status = (
        logs["arm_state"][:, :nx],
        logs["q_commanded"],
        logs["controller_status"],
    )
    Q, QC = q_all[:, nf:], qc_all[:, nf:]
    if measured_by_controller:
        # the controller queried SceneGraph at its last update: no second query
        wall_c = status[:, STATUS_INDEX["min_wall_clearance"]]
        obs_c = status[:, STATUS_INDEX["min_obstacle_clearance"]]
    else:
        wall_c, obs_c = logs["clearance"][:, 0], logs["clearance"][:, 1]
    tr = np.array(track) if track else np.zeros((0, 6))
    feed, feed_c = (q_all[:, 0], qc_all[:, 0]) if nf else (np.zeros(0), np.zeros(0))
    source = station.target_source()
    summary = {
        "scenario": scenario.name or "scenario",  # a Scenario built in code may have none
        "method": scenario.controller.method,
        "samples": int(logs["t"].size),
        "waypoints_measured": int(tr.shape[0]),
        "waypoints_total": int(source.waypoints.shape[0]),
        "first_waypoint_time_s": float(source.waypoint_time(0)),
        "max_tool_position_error_m": float(tr[:, 1].max()) if tr.size else math.nan,
        "max_tool_orientation_error_rad": float(tr[:, 2].max()) if tr.size else math.nan,
        "max_solver_position_error_m": float(tr[:, 3].max()) if tr.size else math.nan,
        "max_solver_orientation_error_rad": float(tr[:, 4].max()) if tr.size else math.nan,
        # waypoints whose measurement found the command still on its way (the status's
        # motion not "on_target": rate-limited at max_joint_speed, or held)
        "rate_limited_waypoints": [int(i) for i in tr[tr[:, 5] != 0.0, 0]],
        "segment_duration_s": float(scenario.segment_duration),
        "max_joint_speed_rad_s": float(scenario.controller.max_joint_speed),
        "min_wall_clearance_m": float(wall_c.min()) if wall_c.size else math.inf,
        "min_obstacle_clearance_m": float(obs_c.min()) if obs_c.size else math.inf,
        "wall_penetration": bool(np.any(wall_c < 0.0)),
        "obstacle_penetration": bool(np.any(obs_c < 0.0)),
        "max_abs_q_rad": float(np.abs(Q).max()),
        "joint_limit_rad": float(np.min(np.minimum(-arm.q_lower, arm.q_upper))),
        "max_command_tracking_rad": float(np.abs(Q - QC).max()),
        "converged_fraction": float(np.mean(status[:, STATUS_INDEX["converged"]])),
        "feed_range_m": arm.feed_range,
        "feed_min_m": float(np.min(feed)) if feed.size else math.nan,
        "feed_max_m": float(np.max(feed)) if feed.size else math.nan,
        "clearance_probe_m": (
            scenario.controller.influence_distance if measured_by_controller else CLEARANCE_PROBE
        ),
    }
    series = {
        "t": logs["t"],
        "q": Q,
        "q_commanded": QC,
        "wall_clearance": wall_c,
        "obstacle_clearance": obs_c,
        "tracking": tr,
        "feed": feed,
        "feed_commanded": feed_c,
    }
    return summary, series


def _write_files(
    meshcat: Any,
    html_path: str | Path | None,
    png_path: str | Path | None,
    arm: Any,
    summary: dict[str, Any],
    series: dict[str, np.ndarray],
) -> dict[str, str]:
    """The recorded replay (``html_path``) and the plot of the plant's joint angles
    (``png_path``) of a run, when asked for: {kind: path written}."""
    files = {}
    if html_path is not None:
        stop_recording(meshcat)
        files["html"] = str(write_html(meshcat, html_path))
    if png_path is not None:
        files["png"] = str(
            plot_joint_angles(
                series["t"], series["q"], png_path, limits=(arm.q_lower, arm.q_upper),
                title=f"{summary['scenario']}: plant joint angles",
            )
        )  # fmt: skip
    return files


def run_scenario(
    scenario: Any,
    duration: float | None = None,
    html_path: str | Path | None = None,
    png_path: str | Path | None = None,
    meshcat: Any = True,
    progress: bool = True,
    station_options: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Simulate ``scenario`` in closed loop and return a summary dict (see :func:`format_summary`).

    ``meshcat``: True makes a localhost Meshcat, a Meshcat instance is used as is,
    False/None runs without visualization (no HTML then). ``html_path`` writes the
    recorded replay, ``png_path`` the plant's joint angles over time. ``progress``
    draws a percentage on stderr when it is a terminal. The simulator follows
    ``scenario.simulator_config`` (e.g. ``target_realtime_rate`` 1.0 paces the run
    at wall-clock speed, to watch it live in Meshcat).
    ``station_options`` are passed on to :func:`MakeSnakeStation` (PD bandwidth...).
    While recording, the Meshcat shows the run live only when it is paced
    (``target_realtime_rate`` > 0); an unpaced run is recorded only, and the replay is
    published to the Meshcat (under Animations) when the run ends.

    Measurements, logged every controller period by ``LogVectorOutput`` sinks (and read
    at the waypoint times and the end when those are off that grid): the plant's q,
    the commanded q, SceneGraph's minimum signed distance from the arm to the pipe wall
    and to the obstacles. With the controller's ``geometry_query`` connected these are
    the distances it measured at its last update (within ``influence_distance``);
    otherwise the run queries SceneGraph itself (within :data:`CLEARANCE_PROBE`).
    Tracking: at the end of every waypoint's hold (see
    :class:`drake_snake.sources.TargetSource`) the plant's tool pose against that
    waypoint, position (m) and full rotation angle (rad).
    """
    if duration is None:
        duration = float(scenario.duration())
    if not math.isfinite(duration) or duration <= 0.0:
        raise ValueError(f"duration must be positive and finite, got {duration!r}")
    if meshcat is True:
        meshcat = make_meshcat()
    elif meshcat is False:
        meshcat = None
    if html_path is not None and meshcat is None:
        raise ValueError("html_path needs a Meshcat (meshcat=True or a Meshcat instance)")
    options = dict(station_options or {})
    measured_by_controller = bool(options.get("connect_geometry_query", True))
    run = _build_run(scenario, meshcat, options, probe=not measured_by_controller)
    if html_path is not None:
        # one replay frame per visualizer publish (the scenario's visualization.publish_period);
        # the open Meshcat follows the run live only when it is paced to be watched (every
        # live transform is a message to the server thread: a tenth of an unpaced run)
        start_recording(
            meshcat,
            fps=1.0 / scenario.visualization.publish_period,
            live=run.simulator.get_target_realtime_rate() > 0.0,
        )
    run.simulator.Initialize()
    bar = Progress("drake-snake", enabled=progress)
    bar.start(scenario.name or "scenario", duration, percent=True)
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    logs, track = _simulate(run, scenario, duration, bar)
    wall, cpu = time.perf_counter() - wall_start, time.process_time() - cpu_start
    bar.finish()
    summary, series = _summary(scenario, run.station, logs, track, measured_by_controller)
    files = _write_files(meshcat, html_path, png_path, run.station.arm, summary, series)
    return {
        "scenario": summary.pop("scenario"),
        "method": summary.pop("method"),
        "target_realtime_rate": float(run.simulator.get_target_realtime_rate()),
        "duration_s": float(duration),
        "wall_time_s": wall,
        "real_time_factor": float(duration / wall) if wall > 0 else math.inf,
        # CPU seconds of this process: the figure that does not depend on how busy a
        # shared machine is (the wall-clock one does)
        "cpu_time_s": cpu,
        "real_time_factor_cpu": float(duration / cpu) if cpu > 0 else math.inf,
        **summary,
        "meshcat_url": meshcat.web_url() if meshcat is not None else None,
        "files": files,
        "_log": series,
    }


def _mm(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{x * 1e3:.4g} mm"


def _clear(x: float, probe: float) -> str:
    return f"> {probe * 1e3:.0f} mm (none nearer)" if math.isinf(x) else f"{x * 1e3:.4g} mm"


def _tracking_lines(s: dict[str, Any]) -> list[str]:
    if s["waypoints_measured"] == 0:
        return [
            f"tracking: no waypoint reached in {s['duration_s']:.3g} s (the first one is "
            f"measured at t = {s['first_waypoint_time_s']:.3g} s, the end of its hold); "
            "run longer (--duration) to measure the tracking"
        ]
    return [
        f"tracking at the end of each waypoint's hold ({s['waypoints_measured']} of "
        f"{s['waypoints_total']} waypoints), plant tool pose vs target: max position error "
        f"{_mm(s['max_tool_position_error_m'])}, max orientation error "
        f"{math.degrees(s['max_tool_orientation_error_rad']):.3g} deg"
        # on a base feed the depths command the tip's position only
        + (" (not commanded: tip depths)" if s.get("feed_range_m") is not None else ""),
        f"solver's own error at those instants: {_mm(s['max_solver_position_error_m'])}, "
        f"{math.degrees(s['max_solver_orientation_error_rad']):.3g} deg; converged in "
        f"{100 * s['converged_fraction']:.0f}% of the sampled updates",
    ]


def summary_warnings(s: dict[str, Any]) -> list[str]:
    """What makes the run's figures not the tracking they seem to be, one line each
    (empty: nothing): waypoints measured while the command was still moving at the
    joint speed limit (naming ``segment_duration`` and ``max_joint_speed``), and
    penetration of the wall or an obstacle. ``drake-snake run --strict`` exits 1
    when there is any."""
    out = []
    late = s.get("rate_limited_waypoints", [])
    if late:
        shown = ", ".join(str(i) for i in late[:8]) + (", ..." if len(late) > 8 else "")
        feed = " (or max_feed_speed)" if s.get("feed_range_m") is not None else ""
        out.append(
            f"{len(late)} of {s['waypoints_measured']} waypoints measured while the command "
            f"was still moving at the speed limit (waypoints {shown}): the tracking above is "
            "not the IK's; lengthen segment_duration (now "
            f"{s['segment_duration_s']:.3g} s) or raise controller.max_joint_speed{feed} "
            f"(now {s['max_joint_speed_rad_s']:.3g} rad/s)"
        )
    if s.get("wall_penetration"):
        out.append(f"the arm cut the pipe wall (by {_mm(-s['min_wall_clearance_m'])})")
    if s.get("obstacle_penetration"):
        out.append(f"the arm cut an obstacle (by {_mm(-s['min_obstacle_clearance_m'])})")
    return out


def format_summary(s: dict[str, Any]) -> str:
    """The summary as the few lines the CLI prints."""
    probe = s["clearance_probe_m"]
    lines = [
        f"scenario {s['scenario']} (method {s['method']}): {s['duration_s']:.3g} s simulated in "
        f"{s['wall_time_s']:.3g} s "
        f"(real-time factor {s['real_time_factor']:.2f}; {s['cpu_time_s']:.3g} s of CPU, "
        f"{s['real_time_factor_cpu']:.2f} x real time per CPU second)",
        *_tracking_lines(s),
        f"SceneGraph min clearance: wall {_clear(s['min_wall_clearance_m'], probe)}"
        f"{' (PENETRATION)' if s['wall_penetration'] else ''}, obstacles "
        f"{_clear(s['min_obstacle_clearance_m'], probe)}"
        f"{' (PENETRATION)' if s['obstacle_penetration'] else ''}",
        f"max |q| {math.degrees(s['max_abs_q_rad']):.3g} deg (limit "
        f"{math.degrees(s['joint_limit_rad']):.3g} deg); max |q_plant - q_commanded| "
        f"{math.degrees(s['max_command_tracking_rad']):.3g} deg",
    ]
    if s.get("feed_range_m") is not None:
        lo, hi = s["feed_range_m"]
        lines.append(
            f"feed {s['feed_min_m']:.4g} .. {s['feed_max_m']:.4g} m (range {lo:.4g} .. {hi:.4g} m)"
        )
    lines += [f"WARNING: {w}" for w in summary_warnings(s)]
    for kind, path in s["files"].items():
        lines.append(f"wrote {kind}: {path}")
    return "\n".join(lines)


def _wait_for_ctrl_c(meshcat: Any, out: IO[str]) -> None:
    """Keep the process (and so Meshcat) alive until Ctrl-C."""
    if threading.current_thread() is threading.main_thread():
        # Ctrl-C ends the wait even where SIGINT came in ignored (a process started in
        # the background of a non-interactive shell inherits SIGINT ignored, and
        # Python then never raises KeyboardInterrupt)
        signal.signal(signal.SIGINT, signal.default_int_handler)
    print(f"Meshcat stays open at {meshcat.web_url()} (the replay is under Animations); "
          "press Ctrl-C to quit", file=out, flush=True)  # fmt: skip
    try:
        while True:
            time.sleep(0.2)
    except KeyboardInterrupt:
        print("closed", file=out, flush=True)


def _run_cli(scenario: Any, args: Any, html_name: str, png_name: str) -> int:
    method = getattr(args, "method", None)
    if method is not None and method != scenario.controller.method:
        scenario.controller.method = method
        scenario.controller.validate()
    realtime = getattr(args, "realtime", None)
    if realtime is not None:
        if not math.isfinite(realtime) or realtime < 0.0:
            raise ValueError(f"--realtime must be a rate >= 0, got {realtime!r}")
        scenario.simulator_config.target_realtime_rate = float(realtime)
    keep_open = bool(getattr(args, "keep_open", False))
    if keep_open and args.no_meshcat:
        raise ValueError("--keep-open needs Meshcat (drop --no-meshcat)")
    out = Path(getattr(args, "out", None) or DEFAULT_OUT)
    html = None if args.no_meshcat else Path(args.html or out / html_name)
    png = Path(args.png) if getattr(args, "png", None) else out / png_name
    meshcat = None
    if not args.no_meshcat:
        meshcat = make_meshcat()
        # before the run: open it to watch live (with --realtime 1)
        print(f"Meshcat: {meshcat.web_url()}", flush=True)
    summary = run_scenario(
        scenario,
        duration=args.duration,
        html_path=html,
        png_path=png,
        meshcat=meshcat if meshcat is not None else False,
        progress=not getattr(args, "no_progress", False),
    )
    print(format_summary(summary), flush=True)
    if keep_open:
        _wait_for_ctrl_c(meshcat, sys.stdout)
    if getattr(args, "strict", False) and summary_warnings(summary):
        print("--strict: the run has warnings (above); exit status 1", file=sys.stderr)
        return 1
    return 0


def main_demo(args: Any) -> int:
    """``drake-snake demo``: the curved-pipe scenario, replay and plot under ``--out``."""
    from drake_snake.scenario import load_scenario

    return _run_cli(load_scenario(DEFAULT_SCENARIO), args, DEFAULT_HTML.name, DEFAULT_PNG.name)


def main_run(args: Any) -> int:
    """``drake-snake run SCENARIO``: any scenario YAML (or built-in name)."""
    from drake_snake.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    return _run_cli(scenario, args, f"{scenario.name}.html", f"{scenario.name}_joint_angles.png")
