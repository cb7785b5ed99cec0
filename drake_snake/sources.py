"""The target sources of a station: waypoints and tip depths played over time (§5.3-5.4).

:class:`TargetSource` plays a scenario's waypoints X_WT for
:class:`drake_snake.controller.ScfabrikController`, :class:`InsertionSource` the tip
depths along a pipe for :class:`drake_snake.controller.InsertionController`; both hold
each target for the last ``dwell_fraction`` of its segment, so that the station's
tracking is measured at the end of each hold.
"""

from __future__ import annotations

import bisect
import math
from typing import Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem
from pydrake.trajectories import PiecewisePolynomial, PiecewisePose

__all__ = ["DWELL_FRACTION", "InsertionSource", "TargetSource"]

#: Fraction of each segment that the target source holds the waypoint it reached:
#: the PD gets that long to settle before the tracking is measured.
DWELL_FRACTION = 0.7


class TargetSource(LeafSystem):
    """Plays the waypoints X_WT (N, 4, 4) over time (linear in position, slerp in rotation).

    Holds the first waypoint until ``settle_time``; then each segment of
    ``segment_duration`` s moves to the next waypoint during its first ``1 -
    dwell_fraction`` and holds it for the rest, so waypoint i is held until
    :meth:`waypoint_time` ``(i) = settle_time + i * segment_duration`` (when the
    station measures the tracking); after the last one the target stays there. During
    a hold the output is the waypoint itself (not the trajectory's round-off of it).

    .. pydrake_system::

        name: TargetSource
        output_ports:
        - X_WT
    """

    def __init__(
        self,
        waypoints: Any,
        settle_time: float,
        segment_duration: float,
        dwell_fraction: float = DWELL_FRACTION,
    ) -> None:
        super().__init__()
        W = np.asarray(waypoints, dtype=float)
        if W.ndim != 3 or W.shape[1:] != (4, 4) or W.shape[0] < 1:
            raise ValueError(f"waypoints must have shape (N, 4, 4), N >= 1, got {W.shape}")
        for name, value in (("settle_time", settle_time), ("segment_duration", segment_duration)):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if W.shape[0] > 1 and segment_duration <= 0.0:
            raise ValueError("segment_duration must be positive when there are several waypoints")
        if not (0.0 <= dwell_fraction < 1.0):
            raise ValueError(f"dwell_fraction must be in [0, 1), got {dwell_fraction!r}")
        self._waypoints = W
        self._settle = float(settle_time)
        self._segment = float(segment_duration)
        poses = [RigidTransform(W[0])]
        times = [self._settle]
        move = (1.0 - dwell_fraction) * self._segment
        for i in range(1, W.shape[0]):
            t0 = self._settle + (i - 1) * self._segment
            times.append(t0 + move)
            poses.append(RigidTransform(W[i]))
            if dwell_fraction > 0.0:
                times.append(t0 + self._segment)
                poses.append(RigidTransform(W[i]))
        if len(poses) == 1:
            times.append(self._settle + 1.0)
            poses.append(poses[0])
        self._trajectory = PiecewisePose.MakeLinear(times, poses)
        # the holds [start, end], where the target is the waypoint itself (the
        # trajectory there is the waypoint up to round-off)
        n = W.shape[0]
        self._held = [RigidTransform(W[i]) for i in range(n)]
        self._hold_start = [-math.inf] + [
            self._settle + (i - 1) * self._segment + move for i in range(1, n)
        ]
        self._hold_end = [self._settle + i * self._segment for i in range(n - 1)] + [math.inf]
        self.DeclareAbstractOutputPort(
            "X_WT",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc,
            prerequisites_of_calc={self.time_ticket()},
        )

    @property
    def waypoints(self) -> np.ndarray:
        return self._waypoints

    @property
    def end_time(self) -> float:
        """When the last waypoint's hold ends (s)."""
        return self.waypoint_time(self._waypoints.shape[0] - 1)

    def waypoint_time(self, i: int) -> float:
        """The end of waypoint i's hold (s)."""
        return self._settle + self._segment * i

    def pose(self, t: float) -> Any:
        """The target X_WT (RigidTransform) at time t (clamped to the trajectory's span);
        during a hold the waypoint itself."""
        return RigidTransform(self._pose(t))

    def _pose(self, t: float) -> Any:
        i = bisect.bisect_right(self._hold_start, t) - 1
        if i >= 0 and t <= self._hold_end[i]:
            return self._held[i]
        return self._trajectory.GetPose(t)

    def _calc(self, context: Any, output: Any) -> None:
        output.set_value(self._pose(context.get_time()))


class InsertionSource(LeafSystem):
    """Plays the tip depths (m, along the pipe's centerline from its mouth) over time,
    with the timing of :class:`TargetSource`: the first depth until ``settle_time``,
    then each segment moves to the next depth (linearly) during its first ``1 -
    dwell_fraction`` and holds it for the rest.

    Outputs ``depth`` (1) for :class:`drake_snake.controller.InsertionController` and
    ``X_WT`` (abstract RigidTransform), the tip target at that depth: on the centerline,
    x along its tangent (:meth:`drake_snake.insertion.SweptPath.frame`, rolled by
    ``roll`` rad) in the world. ``pipe`` is in the arm's base frame B, which ``X_WB``
    places in the world.

    .. pydrake_system::

        name: InsertionSource
        output_ports:
        - depth
        - X_WT
    """

    def __init__(
        self,
        depths: Any,
        pipe: Any,
        X_WB: Any,
        settle_time: float,
        segment_duration: float,
        dwell_fraction: float = DWELL_FRACTION,
        roll: float = 0.0,
    ) -> None:
        super().__init__()
        from drake_snake.insertion import SweptPath

        d = np.asarray(depths, dtype=float).reshape(-1)
        if d.size < 1 or not np.all(np.isfinite(d)):
            raise ValueError(f"depths must be a non-empty list of finite depths, got {depths!r}")
        if np.any(d < 0.0) or np.any(d > pipe.length):
            raise ValueError(f"depths must lie in [0, {pipe.length:.6g}] m")
        for name, value in (("settle_time", settle_time), ("segment_duration", segment_duration)):
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if d.size > 1 and segment_duration <= 0.0:
            raise ValueError("segment_duration must be positive when there are several depths")
        if not (0.0 <= dwell_fraction < 1.0):
            raise ValueError(f"dwell_fraction must be in [0, 1), got {dwell_fraction!r}")
        self._depths = d
        self._path = SweptPath(pipe)
        self._X_WB = np.asarray(X_WB, dtype=float)
        self._settle = float(settle_time)
        self._segment = float(segment_duration)
        times, values = [0.0, self._settle], [d[0], d[0]]
        move = (1.0 - dwell_fraction) * self._segment
        for i in range(1, d.size):
            t0 = self._settle + (i - 1) * self._segment
            times += [t0 + move, t0 + self._segment]
            values += [d[i], d[i]]
        if self._settle == 0.0:
            times, values = times[1:], values[1:]
        if len(times) == 1:
            times, values = [0.0, 1.0], [d[0], d[0]]
        self._trajectory = PiecewisePolynomial.FirstOrderHold(
            np.array(times), np.array(values)[None, :]
        )
        if not math.isfinite(roll):
            raise ValueError(f"roll must be finite, got {roll!r}")
        self._roll = float(roll)
        self._waypoints = np.array(
            [self._X_WB @ self._path.frame(float(di), self._roll) for di in d]
        )
        self.DeclareVectorOutputPort(
            "depth", 1, self._calc_depth, prerequisites_of_calc={self.time_ticket()}
        )
        self.DeclareAbstractOutputPort(
            "X_WT",
            lambda: AbstractValue.Make(RigidTransform()),
            self._calc_pose,
            prerequisites_of_calc={self.time_ticket()},
        )

    @property
    def depths(self) -> np.ndarray:
        return self._depths.copy()

    @property
    def waypoints(self) -> np.ndarray:
        """The tip targets X_WT at the depths, (N, 4, 4)."""
        return self._waypoints

    @property
    def end_time(self) -> float:
        """When the last depth's hold ends (s)."""
        return self.waypoint_time(self._depths.size - 1)

    def waypoint_time(self, i: int) -> float:
        """The end of depth i's hold (s)."""
        return self._settle + self._segment * i

    def depth(self, t: float) -> float:
        """The depth (m) at time t (held after the last one)."""
        t = min(max(float(t), self._trajectory.start_time()), self._trajectory.end_time())
        return float(self._trajectory.value(t)[0, 0])

    def pose(self, t: float) -> Any:
        """The tip target X_WT (RigidTransform) at time t."""
        return RigidTransform(self._X_WB @ self._path.frame(self.depth(t), self._roll))

    def _calc_depth(self, context: Any, output: Any) -> None:
        output.SetAtIndex(0, self.depth(context.get_time()))

    def _calc_pose(self, context: Any, output: Any) -> None:
        output.set_value(self.pose(context.get_time()))
