"""MakeSnakeStation: the one place that wires the Drake systems together.

Target source -> ScfabrikController -> the plant's built-in joint PD (desired state
[q; v], rate-limited) -> MultibodyPlant/SceneGraph -> (geometry_query) back to the
controller, and MeshcatVisualizer when a Meshcat is passed. An arm on a base feed:
InsertionSource (tip depths) -> InsertionController -> the PD of the feed and the
joints ([feed, q]), the rest alike.

Two SceneGraphs: the plant's own carries the arm, the obstacles and the pipe wall as
a coarse contact ring (the physics); a second one, posed from the plant's state by
``MultibodyPositionToGeometryPose``, carries the arm, the obstacles and the fine wall
pieces that the controller and the measurements query (:mod:`drake_snake.scene`), so
the plant's contact step never sees the hundreds of fine pieces.

Gravity is switched off. The station is a kinematic-tracking testbed for the IK (the
paper's arm is a kinematic model and gives no masses); without gravity the PD holds
every commanded q with zero steady-state error, so the plant's tool pose measures
the IK and the loop, not a gravity sag that a feed-forward term would have to cancel.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
import numbers
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraph,
)
from pydrake.lcm import DrakeLcm
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial, PiecewisePose
from pydrake.visualization import ApplyVisualizationConfig

from drake_snake.command import ScfabrikCommand
from drake_snake.controller import InsertionController, ScfabrikController, half_spaces
from drake_snake.resources import add_package
from drake_snake.scenario import Scenario
from drake_snake.scene import add_scene, arm_link_of_geometry, environment_pairs
from drake_snake.visualization import TargetTriadPublisher, draw_path, set_camera

__all__ = [
    "DWELL_FRACTION",
    "FEED_STOP_MARGIN",
    "InsertionSource",
    "KinematicLoop",
    "PD_BANDWIDTH",
    "PD_DAMPING",
    "PD_PRELOAD_ULPS",
    "MakeSnakeStation",
    "SnakeStation",
    "TargetSource",
    "add_kinematic_loop",
    "pd_gains",
    "pd_preload",
]

#: Bandwidth (rad/s) and damping ratio of every joint's PD; the gains are scaled per
#: joint by the row sums of ``|M|`` (see :func:`pd_gains`). The tracking that this buys is
#: measured by ``drake-snake demo``; what keeps SAP converging at rest whatever the
#: gains is :data:`PD_PRELOAD_ULPS`.
PD_BANDWIDTH = 90.0
PD_DAMPING = 0.6
#: The joint preload, in units of each joint's PD stiffness times the spacing of the
#: floats at its largest ``|q|`` (so a preload of kp * PD_PRELOAD_ULPS * ulp(q_max)).
#:
#: Why there is one: SAP stops its Newton iteration when the momentum residual is
#: within ``abs_tolerance + rel_tolerance * scale`` (1e-14 and 1e-6 in Drake, not
#: settable from Python), where the scale is the larger of the step's momentum and
#: its constraint impulses. With gravity off and the arm at rest both are zero, so
#: only the absolute 1e-14 is left, and the implicit PD's own round-off, about
#: dt * kp * ulp(q) / sqrt(M_jj) (2e-14 on the proximal joints of the paper arm at
#: 4 ms and 90 rad/s, kp up to 1.9e5 N m/rad), cannot meet it: the iteration runs out
#: at rest (stiffer gains, longer steps and larger ``|q|`` all raise that floor). A
#: constant external torque on every joint (the plant's applied generalized force:
#: a feed-forward on the actuation input would not do, SAP counts it in the PD's own
#: impulse, which is zero at rest), held by the PD whose set point is moved by
#: preload / kp, leaves the equilibrium on the command and gives every step a PD
#: impulse of dt * preload, whose relative tolerance is PD_PRELOAD_ULPS * 1e-6 = 100
#: times that floor. The set point moves by 1e8 ulps, about 2e-8 rad (where SAP
#: softens a PD that the step cannot resolve, its "near-rigid" gains, the arm rests
#: that much times kp / kp_effective off the command: below 1e-7 rad on the paper arm).
PD_PRELOAD_ULPS = 1.0e8
#: How far (rad) the plant's joint stops sit outside the IK's joint limits.
JOINT_STOP_MARGIN = 0.01
#: How far (m) the plant's feed stops sit outside the arm's feed range (for the same
#: reason: a plan at the end of the range commands the PD to exactly the stop).
FEED_STOP_MARGIN = 0.01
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

    def __init__(self, waypoints, settle_time, segment_duration, dwell_fraction=DWELL_FRACTION):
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
    def waypoints(self):
        return self._waypoints

    @property
    def end_time(self):
        """When the last waypoint's hold ends (s)."""
        return self.waypoint_time(self._waypoints.shape[0] - 1)

    def waypoint_time(self, i):
        """The end of waypoint i's hold (s)."""
        return self._settle + self._segment * i

    def pose(self, t):
        """The target X_WT (RigidTransform) at time t (clamped to the trajectory's span);
        during a hold the waypoint itself."""
        return RigidTransform(self._pose(t))

    def _pose(self, t):
        i = bisect.bisect_right(self._hold_start, t) - 1
        if i >= 0 and t <= self._hold_end[i]:
            return self._held[i]
        return self._trajectory.GetPose(t)

    def _calc(self, context, output):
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
        depths,
        pipe,
        X_WB,
        settle_time,
        segment_duration,
        dwell_fraction=DWELL_FRACTION,
        roll=0.0,
    ):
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
    def depths(self):
        return self._depths.copy()

    @property
    def waypoints(self):
        """The tip targets X_WT at the depths, (N, 4, 4)."""
        return self._waypoints

    @property
    def end_time(self):
        """When the last depth's hold ends (s)."""
        return self.waypoint_time(self._depths.size - 1)

    def waypoint_time(self, i):
        """The end of depth i's hold (s)."""
        return self._settle + self._segment * i

    def depth(self, t):
        """The depth (m) at time t (held after the last one)."""
        t = min(max(float(t), self._trajectory.start_time()), self._trajectory.end_time())
        return float(self._trajectory.value(t)[0, 0])

    def pose(self, t):
        """The tip target X_WT (RigidTransform) at time t."""
        return RigidTransform(self._X_WB @ self._path.frame(self.depth(t), self._roll))

    def _calc_depth(self, context, output):
        output.SetAtIndex(0, self.depth(context.get_time()))

    def _calc_pose(self, context, output):
        output.set_value(self.pose(context.get_time()))


class KinematicLoop(NamedTuple):
    """What :func:`add_kinematic_loop` added to a builder."""

    controller: ScfabrikController
    plant: MultibodyPlant  # continuous, never stepped: it only poses the arm's geometry
    scene_graph: SceneGraph


def add_kinematic_loop(builder, arm, pipe, time_step, params=None, q_initial=None):
    """Add a ScfabrikController that closes its loop through SceneGraph on its own
    command: the arm, its pipe wall pieces (:func:`drake_snake.scene.add_scene`) in a
    plant that is never stepped, posed from ``q_commanded`` by
    ``MultibodyPositionToGeometryPose``, and SceneGraph's query port on the controller's
    ``geometry_query``. So every update queries the geometry where it was commanded,
    with no dynamics in between. ``X_WT_desired`` (and ``state``) are left for the
    caller to connect. Returns a :class:`KinematicLoop`."""
    scene_graph = builder.AddSystem(SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    record = add_scene(plant, arm, pipe)
    plant.Finalize()
    to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
    controller = builder.AddSystem(
        ScfabrikController(
            arm,
            time_step,
            params,
            plant=plant,
            model_instance=record.arm_instance,
            pipe=pipe,
            pipe_geometry_ids=record.pipe_geometry_ids,
            q_initial=q_initial,
        )
    )
    builder.Connect(controller.get_q_commanded_output_port(), to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )
    builder.Connect(scene_graph.get_query_output_port(), controller.get_geometry_query_input_port())
    return KinematicLoop(controller, plant, scene_graph)


def _check_gains(**values):
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value) or value <= 0.0:
            raise ValueError(f"{name} must be positive and finite, got {value!r}")


def pd_gains(plant, plant_context, model_instance, bandwidth=PD_BANDWIDTH, damping=PD_DAMPING):
    """(kp, kd) per joint of ``model_instance``: m_j w^2 and 2 zeta m_j w.

    m_j is row j's sum of ``|M|`` at the context's q (a Gershgorin bound of the inertia
    the joint can see), not the diagonal entry: on a chain the proximal joints
    drag the whole distal arm along, and diagonal scaling leaves slow coupled modes.
    ``bandwidth`` (rad/s) and ``damping`` must be positive and finite (a zero bandwidth
    is no spring: the joints would not follow).
    """
    _check_gains(bandwidth=bandwidth, damping=damping)
    M = np.abs(plant.CalcMassMatrix(plant_context))
    idx = [
        plant.get_joint_actuator(a).joint().velocity_start()
        for a in plant.GetJointActuatorIndices(model_instance)
    ]
    m = np.array([M[i].sum() for i in idx])
    return m * bandwidth**2, 2.0 * damping * m * bandwidth


def pd_preload(plant, model_instance, kp, ulps=PD_PRELOAD_ULPS):
    """The constant joint torques (N m, or N on a prismatic feed) that the station's PD
    holds at rest, ``kp * ulps * ulp(q_max)`` per actuated joint, q_max the largest
    ``|q|`` within the joint's position limits (see :data:`PD_PRELOAD_ULPS`)."""
    out = []
    for a, k in zip(plant.GetJointActuatorIndices(model_instance), kp, strict=True):
        joint = plant.get_joint_actuator(a).joint()
        lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        q_max = max(abs(lo), abs(hi))
        if not math.isfinite(q_max):
            q_max = 2.0 * math.pi
        out.append(float(k) * ulps * float(np.spacing(max(q_max, 1.0))))
    return np.array(out)


class _PreloadedSetPoint(LeafSystem):
    """[q_d - preload / kp; v_d]: the PD set point that puts the equilibrium under the
    constant preload torque on the commanded q_d."""

    def __init__(self, shift):
        super().__init__()
        n = shift.shape[0]
        self._shift = np.concatenate([np.asarray(shift, dtype=float), np.zeros(n)])
        self._buffer = np.empty(2 * n)
        self._in = self.DeclareVectorInputPort("desired_state", 2 * n)
        self.DeclareVectorOutputPort("preloaded_state", 2 * n, self._calc)

    def _calc(self, context, output):
        out = self._buffer
        np.subtract(self._in.Eval(context), self._shift, out=out)
        output.SetFromVector(out)


class SnakeStation(Diagram):
    """The station Diagram, with handles to its parts (built by :func:`MakeSnakeStation`).

    Exported ports: outputs ``X_WT_target`` (abstract RigidTransform; absent when built
    with ``target_source=False``, which exports the input ``X_WT_desired`` instead),
    ``q_commanded`` (nq), ``desired_state`` (2 nq), ``controller_status`` (see
    :data:`drake_snake.controller.STATUS_FIELDS`), ``arm_state`` (the plant's [q; v],
    2 nq) and ``query_object`` (the QueryObject of the queried SceneGraph: arm,
    obstacles and the fine wall pieces, posed from the plant's state).

    An arm on a base feed (an "insertion" scenario) is driven by
    :class:`drake_snake.controller.InsertionController` from an :class:`InsertionSource`:
    ``q_commanded`` is then [feed, q] (nq + 1), ``desired_state`` and ``arm_state``
    2 (nq + 1), ``X_WT_target`` the tip target on the centerline, and
    ``depth_commanded`` (1) is exported too; ``target_source=False`` exports the
    input ``depth_desired`` instead.
    """

    def __init__(self):
        Diagram.__init__(self)

    def plant(self):
        return self._plant

    def scene_graph(self):
        return self._scene_graph

    def controller(self):
        return self._controller

    def target_source(self):
        return self._target_source

    @property
    def scene(self):
        """The :class:`drake_snake.scene.SceneRecord` of the queried scene (arm instance,
        geometry ids in ``query_object``'s SceneGraph: the fine wall pieces)."""
        return self._scene

    @property
    def contact_scene(self):
        """The :class:`drake_snake.scene.SceneRecord` of the plant's own scene (the
        coarse contact ring in ``pipe_geometry_ids``)."""
        return self._contact_scene

    def query_scene_graph(self):
        """The SceneGraph that the controller and the measurements query."""
        return self._query_graph

    def query_plant(self):
        """The kinematic copy of the arm that poses ``query_scene_graph`` (never stepped)."""
        return self._query_plant

    @property
    def arm(self):
        return self._arm

    @property
    def pipe(self):
        return self._pipe

    @property
    def scenario(self):
        return self._scenario

    @property
    def q_initial(self):
        """The q that the plant and the controller start from (IK of the first waypoint;
        for an arm on a base feed, [feed, q] of the first depth's insertion plan)."""
        return self._q_initial.copy()

    @property
    def geometry_query_connected(self):
        """Whether the controller reads SceneGraph's distances (its status then reports
        them at every update)."""
        return self._geometry_query_connected

    @property
    def visualizer(self):
        """The MeshcatVisualizer, or None."""
        return self._visualizer

    def tool_pose(self, root_context):
        """The plant's tool pose X_WT (4x4) in ``root_context``."""
        plant = self._plant
        ctx = plant.GetMyContextFromRoot(root_context)
        X_WT = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._tool_frame)
        return X_WT.GetAsMatrix4()


def _widen_joint_stops(plant, instance, margin=JOINT_STOP_MARGIN):
    """Move the plant's joint stops ``margin`` rad outside the arm's limits.

    The solver returns q clipped into the limits, so a joint the IK drives to its
    limit commands the PD to exactly the stop; SAP then holds a PD constraint and a
    limit constraint at the same point and stops converging once the arm is at rest.
    """
    from drake_snake.model import FEED_JOINT

    for j in plant.GetJointIndices(instance):
        joint = plant.get_mutable_joint(j)
        if joint.num_positions() != 1:
            continue
        # the prismatic feed (m) by its own margin
        m = FEED_STOP_MARGIN if joint.name() == FEED_JOINT else margin
        joint.set_position_limits(
            joint.position_lower_limits() - m, joint.position_upper_limits() + m
        )


def _arm_model(scenario):
    """``add_scene``'s arm_model for a scenario whose arm is a robot model file, else None."""
    cfg = scenario.arm
    if cfg.model is None:
        return None
    return (cfg.model, cfg.root, cfg.base_pose())


def _add_directives(plant, scenario):
    """Add the scenario's ``directives`` (Drake's ModelDirectives) to ``plant``; returns
    the collision GeometryIds of the models they added (obstacles to the controller).

    The parser knows package ``drake_snake`` (``package://drake_snake/...``)."""
    if not scenario.directives:
        return ()
    parser = Parser(plant)
    add_package(parser.package_map())
    added = ProcessModelDirectives(ModelDirectives(directives=scenario.directives), parser)
    ids = []
    for info in added:
        for body_index in plant.GetBodyIndices(info.model_instance):
            ids.extend(plant.GetCollisionGeometriesForBody(plant.get_body(body_index)))
    return tuple(ids)


#: Rounds of (SceneGraph query, solve) that settle the starting q among obstacles.
INITIAL_ROUNDS = 8


def _initial_q(scenario, arm, pipe, params, X_WT0, use_scene_graph=True):
    """Where plant and controller start: the IK of the first waypoint from the straight
    arm, re-solved against SceneGraph's obstacle half-spaces at the current q until
    they are clear by the margin (:meth:`drake_snake.command.ScfabrikCommand.settle`,
    with the controller's own parameters and solver), before t = 0 so that the arm does
    not start inside an obstacle."""
    command = ScfabrikCommand(arm, params, pipe, scenario.controller_period)
    X_BT = command.X_BW @ X_WT0
    q = command.solver.solve(X_BT, q0=np.zeros(arm.nq)).q
    if not (scenario.obstacles or scenario.directives) or not use_scene_graph:
        return q
    return command.settle(X_BT, q, _obstacle_probe(scenario, arm, params), INITIAL_ROUNDS)


def _obstacle_probe(scenario, arm, params):
    """q -> (SceneGraph's half-spaces at q in the base frame, their smallest distance):
    the scenario's obstacles and directives in a plant of their own (the station's is
    not built yet)."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    scene = add_scene(plant, arm, None, scenario.obstacles, arm_model=_arm_model(scenario))
    _add_directives(plant, scenario)
    plant.Finalize()
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    plant_ctx = plant.GetMyMutableContextFromRoot(ctx)
    sg_ctx = scene_graph.GetMyContextFromRoot(ctx)
    link_of = arm_link_of_geometry(plant, scene.arm_instance, arm)
    X_BW = np.linalg.inv(arm.X_WB)

    def probe(q):
        plant.SetPositions(plant_ctx, scene.arm_instance, q)
        query = scene_graph.get_query_output_port().Eval(sg_ctx)
        pairs = environment_pairs(query, scene.arm_geometry_ids, params.influence_distance)
        distance = min((e.distance for e in pairs), default=np.inf)
        return half_spaces(pairs, X_BW, link_of), distance

    return probe


def MakeSnakeStation(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    target_source: bool = True,
    pd_bandwidth: float = PD_BANDWIDTH,
    pd_damping: float = PD_DAMPING,
    dwell_fraction: float = DWELL_FRACTION,
    connect_geometry_query: bool = True,
) -> SnakeStation:
    """Build the closed-loop station Diagram of a :class:`drake_snake.scenario.Scenario`.

    A discrete plant (``scenario.plant_config``, gravity off, see the module
    docstring) of the arm, the pipe wall, the obstacles and the models of
    ``scenario.directives`` (whose collision geometry counts as obstacles); each joint
    PD-controlled by the plant's built-in PD on ``controller.desired_state``; the controller every
    ``scenario.controller_period`` s with SceneGraph's query port connected; a
    :class:`TargetSource` playing ``scenario.make_targets()``; the visualizers of
    ``scenario.visualization`` (Drake's ``ApplyVisualizationConfig``: illustration,
    proximity, ...), the target path and the target triad only when ``meshcat`` is
    given. The plant and
    the controller start at the IK solution of the first waypoint. Returns a
    :class:`SnakeStation`.

    Options: ``target_source=False`` exports the controller's ``X_WT_desired`` input
    instead of playing the waypoints; ``pd_bandwidth`` / ``pd_damping`` shape the joint
    gains (:func:`pd_gains`); ``dwell_fraction`` is the target source's hold;
    ``connect_geometry_query=False`` leaves the controller (and the choice of the
    starting q) blind to SceneGraph (the analytic pipe still constrains it), to show
    what the obstacle distances buy.
    """
    arm = scenario.make_arm()
    pipe = scenario.make_pipe()
    targets = np.asarray(scenario.make_targets(), dtype=float)
    params = scenario.controller
    # an arm on a base feed is driven by depths (targets.kind "insertion")
    insertion = scenario.targets.kind == "insertion"
    if arm.has_feed and not insertion:
        raise ValueError("an arm with arm.feed_range needs targets.kind 'insertion'")
    _check_gains(pd_bandwidth=pd_bandwidth, pd_damping=pd_damping)

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    # the plant's contact with the wall: the coarse ring (drake_snake.scene)
    arm_model = _arm_model(scenario)
    contact_scene = add_scene(
        plant, arm, pipe, scenario.obstacles, pipe_wall="contact", arm_model=arm_model
    )
    _add_directives(plant, scenario)
    _widen_joint_stops(plant, contact_scene.arm_instance)
    plant.Finalize()
    # what the controller and the measurements query: the fine wall, posed from the
    # plant's state (the arm is the plant's only moving model)
    query_graph = builder.AddNamedSystem("query_scene_graph", SceneGraph())
    query_plant = MultibodyPlant(0.0)
    query_plant.set_name("query_plant")
    query_plant.RegisterAsSourceForSceneGraph(query_graph)
    scene = add_scene(
        query_plant, arm, pipe, scenario.obstacles, pipe_wall="fine", arm_model=arm_model
    )
    # the directives' models in the same order as in the plant (the same state layout);
    # what they add is an obstacle to the controller
    directive_ids = _add_directives(query_plant, scenario)
    if directive_ids:
        scene = dataclasses.replace(
            scene, obstacle_geometry_ids=scene.obstacle_geometry_ids + directive_ids
        )
    query_plant.Finalize()
    to_pose = builder.AddNamedSystem(
        "query_poses", MultibodyPositionToGeometryPose(query_plant, input_multibody_state=True)
    )
    builder.Connect(plant.get_state_output_port(), to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), query_graph.get_source_pose_port(query_plant.get_source_id())
    )

    if insertion:
        depths = scenario.make_depths()
        tool_mode, tool_roll = scenario.insertion_mode()
        controller_system = InsertionController(
            arm,
            pipe,
            scenario.controller_period,
            params,
            plant=query_plant,
            model_instance=scene.arm_instance,
            pipe_geometry_ids=scene.pipe_geometry_ids,
            depth_initial=depths[0],
            mode=tool_mode,
            roll=tool_roll,
        )
        # the plant's positions [feed, q]: the plan of the first depth
        q_initial = controller_system.x_initial
    else:
        q_initial = _initial_q(scenario, arm, pipe, params, targets[0], connect_geometry_query)
    instance = contact_scene.arm_instance
    plant.SetDefaultPositions(instance, q_initial)
    gain_context = plant.CreateDefaultContext()
    kp, kd = pd_gains(plant, gain_context, instance, pd_bandwidth, pd_damping)
    for a, p, d in zip(plant.GetJointActuatorIndices(instance), kp, kd, strict=True):
        plant.get_joint_actuator(a).set_controller_gains(PdControllerGains(p=p, d=d))
    preload = pd_preload(plant, instance, kp)
    actuators = plant.GetJointActuatorIndices(instance)

    if not insertion:
        controller_system = ScfabrikController(
            arm,
            scenario.controller_period,
            params,
            plant=query_plant,
            model_instance=scene.arm_instance,
            pipe=pipe,
            pipe_geometry_ids=scene.pipe_geometry_ids,
            q_initial=q_initial,
        )
    controller = builder.AddNamedSystem("controller", controller_system)
    if connect_geometry_query:
        builder.Connect(
            query_graph.get_query_output_port(), controller.get_geometry_query_input_port()
        )
    # the PD holds a constant preload (PD_PRELOAD_ULPS): an external torque, the set
    # point moved by preload / kp so the equilibrium stays the command
    set_point = builder.AddNamedSystem("pd_set_point", _PreloadedSetPoint(preload / kp))
    builder.Connect(controller.get_desired_state_output_port(), set_point.get_input_port())
    builder.Connect(set_point.get_output_port(), plant.get_desired_state_input_port(instance))
    # (an external generalized force: the actuation input would be part of the PD
    # constraint's own impulse, which is zero at rest)
    tau_W = np.zeros(plant.num_velocities())
    tau_W[[plant.get_joint_actuator(a).joint().velocity_start() for a in actuators]] = preload
    preload_source = builder.AddNamedSystem("pd_preload", ConstantVectorSource(tau_W))
    builder.Connect(
        preload_source.get_output_port(), plant.get_applied_generalized_force_input_port()
    )

    source = None
    if insertion and target_source:
        source = builder.AddNamedSystem(
            "target_source",
            InsertionSource(
                depths,
                pipe,
                arm.X_WB,
                scenario.settle_time,
                scenario.segment_duration,
                dwell_fraction,
                roll=tool_roll,
            ),
        )
        builder.Connect(source.GetOutputPort("depth"), controller.get_depth_desired_input_port())
        builder.ExportOutput(source.GetOutputPort("X_WT"), "X_WT_target")
    elif insertion:
        builder.ExportInput(controller.get_depth_desired_input_port(), "depth_desired")
    elif target_source:
        source = builder.AddNamedSystem(
            "target_source",
            TargetSource(targets, scenario.settle_time, scenario.segment_duration, dwell_fraction),
        )
        builder.Connect(source.get_output_port(), controller.get_X_WT_desired_input_port())
        builder.ExportOutput(source.get_output_port(), "X_WT_target")
    else:
        builder.ExportInput(controller.get_X_WT_desired_input_port(), "X_WT_desired")

    visualizer = None
    lcm = None
    if meshcat is not None:
        # Meshcat only: the LCM visualizers publish to a null bus
        lcm = DrakeLcm("memq://null")
        ApplyVisualizationConfig(
            scenario.visualization, builder, plant=plant, scene_graph=scene_graph,
            meshcat=meshcat, lcm=lcm,
        )  # fmt: skip
        if scenario.visualization.publish_proximity:
            # the geometry the clearances are measured on (the query graph's fine wall
            # and the arm's capsules), hidden until toggled, under /drake/clearance
            MeshcatVisualizer.AddToBuilder(
                builder,
                query_graph,
                meshcat,
                MeshcatVisualizerParams(
                    role=Role.kProximity,
                    prefix="clearance",
                    visible_by_default=False,
                    publish_period=scenario.visualization.publish_period,
                ),
            )
        visualizer = next(
            (
                system
                for system in builder.GetSystems()
                if isinstance(system, MeshcatVisualizer) and "illustration" in system.get_name()
            ),
            None,
        )
        draw_path(meshcat, targets[:, :3, 3])
        seen = [arm.X_WB[:3, 3][None, :], targets[:, :3, 3]]
        if pipe is not None:
            seen.append(pipe.vertices @ arm.X_WB[:3, :3].T + arm.X_WB[:3, 3])
        set_camera(meshcat, np.vstack(seen))
        triad = builder.AddNamedSystem(
            "target_triad",
            TargetTriadPublisher(meshcat, period=scenario.visualization.publish_period),
        )
        if source is not None:
            builder.Connect(source.GetOutputPort("X_WT"), triad.get_input_port())
        elif not insertion:
            builder.ConnectInput("X_WT_desired", triad.get_input_port())

    builder.ExportOutput(controller.get_q_commanded_output_port(), "q_commanded")
    builder.ExportOutput(controller.get_desired_state_output_port(), "desired_state")
    builder.ExportOutput(controller.get_status_output_port(), "controller_status")
    builder.ExportOutput(plant.get_state_output_port(instance), "arm_state")
    if insertion:
        builder.ExportOutput(controller.get_depth_commanded_output_port(), "depth_commanded")
    builder.ExportOutput(query_graph.get_query_output_port(), "query_object")

    station = SnakeStation()
    builder.BuildInto(station)
    station.set_name("snake_station")
    station._plant = plant
    station._scene_graph = scene_graph
    station._controller = controller
    station._target_source = source
    station._scene = scene
    station._contact_scene = contact_scene
    station._query_plant = query_plant
    station._query_graph = query_graph
    station._arm = arm
    station._pipe = pipe
    station._scenario = scenario
    station._q_initial = q_initial
    station._visualizer = visualizer
    station._lcm = lcm  # kept alive as long as the station that publishes to it
    station._tool_frame = plant.GetFrameByName("tool", instance)
    station._geometry_query_connected = bool(connect_geometry_query)
    return station
