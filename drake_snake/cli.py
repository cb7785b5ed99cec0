"""The ``drake-snake`` command: demo | solve | run SCENARIO | reach SCENARIO | bench."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

import drake_snake
from drake_snake.arm import SnakeArm, check_finite_array
from drake_snake.rotation import pose_from_xyz_rpy
from drake_snake.solvers import METHODS, MODES, solve

__all__ = ["DefaultsHelpFormatter", "build_parser", "main", "target_from_xyz_rpy"]


def target_from_xyz_rpy(
    xyz: Sequence[float], rpy_deg: Sequence[float] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """A 4x4 pose from a position (m) and roll-pitch-yaw angles (deg), R = Rz(y) Ry(p) Rx(r)."""
    rpy = check_finite_array("rpy_deg", rpy_deg, (3,))
    return pose_from_xyz_rpy(xyz, np.radians(rpy), name="target")


def _print_result(res: Any, X_target: np.ndarray) -> None:
    """Print an IkResult: q in degrees, status and the errors measured by FK."""
    np.set_printoptions(precision=3, suppress=True, linewidth=100)
    print(f"target position [m]: {X_target[:3, 3]}")
    print(f"method: {res.method}  mode: {res.mode}  iterations: {res.iterations}")
    print(f"status: {res.status.value}  success: {res.success}")
    print(f"position error: {res.position_error * 1e3:.3g} mm")
    print(f"orientation error: {np.degrees(res.orientation_error):.3g} deg")
    q = np.degrees(res.q)
    print("q [deg] (yaw, pitch per module):")
    for k in range(q.size // 2):
        print(f"  module {k:2d}: {q[2 * k]:8.3f} {q[2 * k + 1]:8.3f}")


def cmd_solve(args: Any) -> int:
    """Solve one target pose for the paper arm (base frame = world)."""
    arm = SnakeArm.paper()
    X = target_from_xyz_rpy((args.x, args.y, args.z), args.rpy)
    res = solve(arm, X, mode=args.mode, method=args.method, max_iterations=args.max_iterations)
    _print_result(res, X)
    return 0 if res.success else 1


def cmd_demo(args: Any) -> int:
    """The curved-pipe scenario in closed loop: HTML replay, joint-angle PNG, summary."""
    from drake_snake.demo import main_demo

    return main_demo(args)


def cmd_run(args: Any) -> int:
    """Run a scenario YAML (or built-in name) in closed loop, like the demo."""
    from drake_snake.demo import main_run

    return main_run(args)


def cmd_reach(args: Any) -> int:
    """The reachability map of a scenario's pipe (depth x roll), JSON and PNG."""
    from drake_snake.reachability import main_reach

    return main_reach(args)


def _add_simulation_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--method",
        choices=sorted(METHODS),
        default=None,
        help="the controller's IK method (default: the scenario's)",
    )
    p.add_argument(
        "--duration", type=float, default=None, help="seconds to simulate (default: the scenario's)"
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="folder for the replay and the plot (default: ./out)",
    )
    p.add_argument(
        "--html",
        default=None,
        metavar="PATH",
        help="where to write the HTML replay (default: in --out)",
    )
    p.add_argument(
        "--png",
        default=None,
        metavar="PATH",
        help="where to write the joint-angle plot (default: in --out)",
    )
    p.add_argument(
        "--no-meshcat", action="store_true", help="no Meshcat: no live view, no HTML replay"
    )
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress line on stderr (none is drawn off a terminal anyway)",
    )
    p.add_argument(
        "--realtime",
        type=float,
        default=None,
        metavar="RATE",
        help="the simulator's target real-time rate (1.0: wall-clock speed, to "
        "watch live in Meshcat; default: the scenario's, 0 = as fast as it goes)",
    )
    p.add_argument(
        "--keep-open",
        action="store_true",
        help="after the run keep Meshcat up (its URL printed) until Ctrl-C",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit 1 when the summary has a warning (a waypoint measured while the command "
        "was still rate-limited, a penetration)",
    )


def cmd_bench(args: Any) -> int:
    """Hand over to drake_snake.bench.main, with the arguments after `bench`."""
    if importlib.util.find_spec("drake_snake.bench") is None:
        print("drake-snake bench: not yet available (no drake_snake.bench module)", file=sys.stderr)
        return 2
    bench = importlib.import_module("drake_snake.bench")
    return bench.main(list(args.extra))


class DefaultsHelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults shown in the help, except where there is none to show (None,
    a flag's False) or the help already says what the default is."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default is None or action.default is False or "default" in text:
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of the ``drake-snake`` command."""
    parser = argparse.ArgumentParser(
        prog="drake-snake", description="SCFABRIK inverse kinematics for snake arms, on Drake."
    )
    parser.add_argument("--version", action="version", version=drake_snake.__version__)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("demo", help="simulate the curved-pipe scenario, write the replay and plot")
    _add_simulation_arguments(p)
    p.set_defaults(handler=cmd_demo)

    p = sub.add_parser(
        "solve", help="solve one tool pose of the paper arm", formatter_class=DefaultsHelpFormatter
    )
    p.add_argument("x", type=float, help="target x in the base frame [m]")
    p.add_argument("y", type=float, help="target y [m]")
    p.add_argument("z", type=float, help="target z [m]")
    p.add_argument(
        "--rpy",
        nargs=3,
        type=float,
        default=(0.0, 0.0, 0.0),
        metavar=("ROLL", "PITCH", "YAW"),
        help="target orientation [deg], R = Rz(yaw) Ry(pitch) Rx(roll) (0 0 0: tool x "
        "along base x)",
    )
    p.add_argument("--mode", choices=MODES, default="pose", help="which part of the pose to reach")
    p.add_argument("--method", choices=sorted(METHODS), default="scfabrik", help="the IK method")
    p.add_argument(
        "--max-iterations",
        type=int,
        default=None,
        help="iteration budget (default: the mode's, position 200, pointing 300, pose 400)",
    )
    p.set_defaults(handler=cmd_solve)

    p = sub.add_parser("run", help="run a scenario YAML in the Drake simulation")
    p.add_argument("scenario", help="a scenario YAML file or a built-in scenario name")
    _add_simulation_arguments(p)
    p.set_defaults(handler=cmd_run)

    p = sub.add_parser(
        "reach",
        help="map where in a scenario's pipe the tool reaches, by roll",
        formatter_class=DefaultsHelpFormatter,
    )
    from drake_snake.reachability import add_reach_arguments

    add_reach_arguments(p)
    p.set_defaults(handler=cmd_reach)

    # everything after `bench`, --help included, goes to drake_snake.bench.main (see main())
    p = sub.add_parser(
        "bench",
        help="run the benchmarks (tables like the paper's III/IV; `bench --help` lists options)",
        add_help=False,
    )
    p.set_defaults(handler=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``drake-snake`` console script; returns the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["bench"]:
        # the benchmark parses its own options, so that `bench --help` lists them all
        args = argparse.Namespace(command="bench", handler=cmd_bench, extra=argv[1:])
    else:
        args = parser.parse_args(argv)
        args.extra = []
    try:
        return args.handler(args)
    except ValueError as exc:
        print(f"drake-snake {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
