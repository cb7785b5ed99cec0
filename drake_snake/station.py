"""The station of a scenario, on manipulation's ``MakeHardwareStation`` pattern (§5.3-5.4).

:func:`MakeSnakePlantStation` wires the plant side into a plain Diagram whose ports
are exported by name (``snake_arm.desired_state``, ``snake_arm.state_estimated``,
``query_object`` and the plant's own outputs); :func:`AddSnakeController` adds the
scenario's controller beside it; :func:`MakeSnakeStation` closes the loop: target
source -> ScfabrikController -> the plant's built-in joint PD (desired state [q; v],
rate-limited) -> MultibodyPlant/SceneGraph -> (geometry_query) back to the controller,
and MeshcatVisualizer when a Meshcat is passed. An arm on a base feed: InsertionSource
(tip depths) -> InsertionController -> the PD of the feed and the joints ([feed, q]),
the rest alike.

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

import dataclasses
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, cast

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraph,
)
from pydrake.lcm import DrakeLcm
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, PdControllerGains
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, ConstantVectorSource, SharedPointerSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.visualization import ApplyVisualizationConfig

from drake_snake.command import ScfabrikCommand
from drake_snake.controller import InsertionController, ScfabrikController, half_spaces
from drake_snake.environment import environment_pairs
from drake_snake.resources import add_package
from drake_snake.scenario import Scenario
from drake_snake.scene import SceneRecord, add_scene, arm_link_of_geometry
from drake_snake.solvers import Obstacles
from drake_snake.sources import DWELL_FRACTION, InsertionSource, TargetSource
from drake_snake.visualization import TargetTriadPublisher, draw_path, set_camera

__all__ = [
    "ARM_NAME",
    "DWELL_FRACTION",
    "FEED_STOP_MARGIN",
    "InsertionSource",
    "KinematicLoop",
    "PD_BANDWIDTH",
    "PD_DAMPING",
    "PD_PRELOAD_ULPS",
    "AddSnakeController",
    "MakeSnakePlantStation",
    "MakeSnakeStation",
    "SnakeStation",
    "StationScene",
    "TargetSource",
    "add_kinematic_loop",
    "initial_positions",
    "pd_gains",
    "pd_preload",
    "station_scene",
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
#: The name of the station's arm in its exported ports (``snake_arm.desired_state``...).
ARM_NAME = "snake_arm"
#: The station's system that holds its :class:`StationScene` (see :func:`station_scene`).
SCENE_SYSTEM = "snake_scene"


@dataclass(frozen=True)
class StationScene:
    """What a station built by :func:`MakeSnakePlantStation` holds besides its systems:
    the scenario, its arm and pipe (in B), the stepped plant and the records of its
    scene (:class:`drake_snake.scene.SceneRecord`: ``contact_scene``, the coarse contact
    ring), the kinematic copy of the arm that poses the queried SceneGraph and its
    record (``scene``: the fine wall pieces), and where the plant starts."""

    scenario: Scenario
    arm: Any
    pipe: Any
    plant: Any
    contact_scene: SceneRecord
    query_plant: Any
    scene: SceneRecord
    q_initial: np.ndarray


class _SceneHolder(LeafSystem):
    """A system without ports that keeps a station's :class:`StationScene` in it."""

    def __init__(self, held: StationScene) -> None:
        super().__init__()
        self.held = held


def station_scene(station: Diagram) -> StationScene:
    """The :class:`StationScene` of a station built by :func:`MakeSnakePlantStation`."""
    holder = station.GetSubsystemByName(SCENE_SYSTEM)
    if not isinstance(holder, _SceneHolder):
        raise ValueError(f"{station.get_name()!r} is not a station of MakeSnakePlantStation")
    return holder.held


class KinematicLoop(NamedTuple):
    """What :func:`add_kinematic_loop` added to a builder."""

    controller: ScfabrikController
    plant: MultibodyPlant  # continuous, never stepped: it only poses the arm's geometry
    scene_graph: SceneGraph


def _add_posed_scene(
    builder: Any,
    arm: Any,
    pipe: Any,
    name: str,
    scenario: Scenario | None = None,
    callback: Any = None,
) -> tuple[Any, Any, Any, SceneRecord]:
    """A SceneGraph (``name``) of the arm, the fine wall pieces and, given ``scenario``,
    its obstacles, directives' models and what ``callback`` adds (obstacles to the
    controller), posed by a
    ``MultibodyPositionToGeometryPose`` of a plant that is never stepped; returns
    (plant, scene_graph, to_pose, record). ``to_pose``'s input is left to connect."""
    scene_graph = builder.AddNamedSystem(name, SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.set_name(name.replace("scene_graph", "plant"))
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    if scenario is None:
        record = add_scene(plant, arm, pipe)
    else:
        record = add_scene(
            plant, arm, pipe, scenario.obstacles, pipe_wall="fine", arm_model=_arm_model(scenario)
        )
        # the directives' models in the plant's order (the same state layout)
        directive_ids = _add_directives(plant, scenario) + _call_parser_callback(plant, callback)
        if directive_ids:
            record = dataclasses.replace(
                record, obstacle_geometry_ids=record.obstacle_geometry_ids + directive_ids
            )
    plant.Finalize()
    to_pose = MultibodyPositionToGeometryPose(plant, input_multibody_state=scenario is not None)
    builder.AddNamedSystem(name.replace("scene_graph", "poses"), to_pose)
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )
    return plant, scene_graph, to_pose, record


def add_kinematic_loop(
    builder: Any,
    arm: Any,
    pipe: Any,
    time_step: float,
    params: Any = None,
    q_initial: Any = None,
) -> KinematicLoop:
    """Add a ScfabrikController that closes its loop through SceneGraph on its own
    command: the arm, its pipe wall pieces (:func:`drake_snake.scene.add_scene`) in a
    plant that is never stepped, posed from ``q_commanded`` by
    ``MultibodyPositionToGeometryPose``, and SceneGraph's query port on the controller's
    ``geometry_query``. So every update queries the geometry where it was commanded,
    with no dynamics in between. ``X_WT_desired`` (and ``state``) are left for the
    caller to connect. Returns a :class:`KinematicLoop`."""
    plant, scene_graph, to_pose, record = _add_posed_scene(
        builder, arm, pipe, f"kinematic_scene_graph_{len(builder.GetSystems())}"
    )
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
    builder.Connect(scene_graph.get_query_output_port(), controller.get_geometry_query_input_port())
    return KinematicLoop(controller, plant, scene_graph)


def _check_gains(**values: Any) -> None:
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value) or value <= 0.0:
            raise ValueError(f"{name} must be positive and finite, got {value!r}")


def pd_gains(
    plant: Any,
    plant_context: Any,
    model_instance: Any,
    bandwidth: float = PD_BANDWIDTH,
    damping: float = PD_DAMPING,
) -> tuple[np.ndarray, np.ndarray]:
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


def pd_preload(
    plant: Any, model_instance: Any, kp: np.ndarray, ulps: float = PD_PRELOAD_ULPS
) -> np.ndarray:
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


def _widen_joint_stops(plant: Any, instance: Any, margin: float = JOINT_STOP_MARGIN) -> None:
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


def _arm_model(scenario: Scenario) -> tuple[Any, Any, Any] | None:
    """``add_scene``'s arm_model for a scenario whose arm is a robot model file, else None."""
    cfg = scenario.arm
    if cfg.model is None:
        return None
    return (cfg.model, cfg.root, cfg.base_pose())


def _collision_ids(plant: Any) -> set[Any]:
    bodies = (plant.get_body(BodyIndex(b)) for b in range(plant.num_bodies()))
    return {g for body in bodies for g in plant.GetCollisionGeometriesForBody(body)}


def _call_parser_callback(plant: Any, callback: Any) -> tuple[Any, ...]:
    """Call ``callback`` (if any) with a Parser of ``plant`` that knows package
    ``drake_snake``; returns the collision GeometryIds it added, in id order."""
    if callback is None:
        return ()
    before = _collision_ids(plant)
    parser = Parser(plant)
    add_package(parser.package_map())
    callback(parser)
    return tuple(sorted(_collision_ids(plant) - before, key=lambda g: g.get_value()))


def _add_directives(plant: Any, scenario: Scenario) -> tuple[Any, ...]:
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


def _initial_q(
    scenario: Scenario,
    arm: Any,
    pipe: Any,
    params: Any,
    X_WT0: np.ndarray,
    use_scene_graph: bool = True,
) -> np.ndarray:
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


def _obstacle_probe(
    scenario: Scenario, arm: Any, params: Any
) -> Callable[[np.ndarray], tuple[Obstacles | None, float]]:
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

    def probe(q: np.ndarray) -> tuple[Obstacles | None, float]:
        plant.SetPositions(plant_ctx, scene.arm_instance, q)
        query = scene_graph.get_query_output_port().Eval(sg_ctx)
        pairs = environment_pairs(query, scene.arm_geometry_ids, params.influence_distance)
        distance = min((e.distance for e in pairs), default=np.inf)
        return half_spaces(pairs, X_BW, link_of), distance

    return probe


def _add_plant(
    builder: Any, scenario: Scenario, arm: Any, pipe: Any, callback: Any = None
) -> tuple[Any, Any, SceneRecord]:
    """The stepped plant (``scenario.plant_config``, gravity off) and its SceneGraph: the
    arm, the obstacles, the directives' models and the pipe wall as the coarse contact
    ring (:func:`drake_snake.scene.add_scene`), what ``callback`` adds, the joint stops
    widened; finalized."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    contact_scene = add_scene(
        plant, arm, pipe, scenario.obstacles, pipe_wall="contact", arm_model=_arm_model(scenario)
    )
    _add_directives(plant, scenario)
    _call_parser_callback(plant, callback)
    _widen_joint_stops(plant, contact_scene.arm_instance)
    plant.Finalize()
    return plant, scene_graph, contact_scene


def _add_joint_drive(
    builder: Any, plant: Any, instance: Any, q_initial: np.ndarray, bandwidth: float, damping: float
) -> Any:
    """The plant starting at ``q_initial``, every joint on the plant's built-in PD
    (:func:`pd_gains` there) with its preload (:data:`PD_PRELOAD_ULPS`): an external
    torque, the PD's set point moved by preload / kp so the equilibrium stays the
    command. Returns the set point's input, the desired state [q; v] of the arm."""
    plant.SetDefaultPositions(instance, q_initial)
    kp, kd = pd_gains(plant, plant.CreateDefaultContext(), instance, bandwidth, damping)
    actuators = plant.GetJointActuatorIndices(instance)
    for a, p, d in zip(actuators, kp, kd, strict=True):
        plant.get_joint_actuator(a).set_controller_gains(PdControllerGains(p=p, d=d))
    preload = pd_preload(plant, instance, kp)
    n = kp.shape[0]
    set_point = builder.AddNamedSystem("pd_set_point", Adder(2, 2 * n))
    shift = builder.AddNamedSystem(
        "pd_set_point_shift",
        ConstantVectorSource(np.concatenate([-(preload / kp), np.zeros(n)])),
    )
    builder.Connect(shift.get_output_port(), set_point.get_input_port(1))
    builder.Connect(set_point.get_output_port(), plant.get_desired_state_input_port(instance))
    # (an external generalized force: the actuation input would be part of the PD
    # constraint's own impulse, which is zero at rest)
    tau = np.zeros(plant.num_velocities())
    tau[[plant.get_joint_actuator(a).joint().velocity_start() for a in actuators]] = preload
    preload_source = builder.AddNamedSystem("pd_preload", ConstantVectorSource(tau))
    builder.Connect(
        preload_source.get_output_port(), plant.get_applied_generalized_force_input_port()
    )
    return set_point.get_input_port(0)


def _add_visualization(
    builder: Any, scenario: Scenario, plant: Any, scene_graph: Any, query_graph: Any, meshcat: Any
) -> None:
    """The visualizers of ``scenario.visualization`` (Drake's ``ApplyVisualizationConfig``)
    on ``meshcat``; with ``publish_proximity`` also the geometry the clearances are
    measured on (the query graph's fine wall and the arm's capsules), hidden until
    toggled, under /drake/clearance. The LCM visualizers publish to a null bus, kept
    alive with the station."""
    lcm = DrakeLcm("memq://null")
    builder.AddNamedSystem("null_lcm", SharedPointerSystem(lcm))
    ApplyVisualizationConfig(
        scenario.visualization, builder, plant=plant, scene_graph=scene_graph,
        meshcat=meshcat, lcm=lcm,
    )  # fmt: skip
    if scenario.visualization.publish_proximity:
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


def initial_positions(scenario: Scenario, use_scene_graph: bool = True) -> np.ndarray:
    """Where a station of ``scenario`` starts: the IK of the first waypoint from the
    straight arm, settled among the obstacles (``use_scene_graph``); for an arm on a
    base feed, [feed, q] of the first depth's follow-the-leader plan (what
    :class:`drake_snake.controller.InsertionController` starts from)."""
    return _start(scenario, scenario.make_arm(), scenario.make_pipe(), use_scene_graph)


def _check_feed(scenario: Scenario, arm: Any) -> None:
    if arm.has_feed and scenario.targets.kind != "insertion":
        raise ValueError("an arm with arm.feed_range needs targets.kind 'insertion'")


def _start(scenario: Scenario, arm: Any, pipe: Any, use_scene_graph: bool) -> np.ndarray:
    _check_feed(scenario, arm)
    if scenario.targets.kind != "insertion":
        X_WT0 = np.asarray(scenario.make_targets(), dtype=float)[0]
        return _initial_q(scenario, arm, pipe, scenario.controller, X_WT0, use_scene_graph)
    from drake_snake.insertion import DepthPlanner

    mode, roll = scenario.insertion_mode()
    planner = DepthPlanner(arm, pipe, mode, scenario.controller.clearance_margin)
    step = planner.plan(float(scenario.make_depths()[0]), roll)
    return np.concatenate([[step.feed], step.q])


def MakeSnakePlantStation(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    *,
    q_initial: Any = None,
    pd_bandwidth: float = PD_BANDWIDTH,
    pd_damping: float = PD_DAMPING,
    parser_prefinalize_callback: Callable[[Any], None] | None = None,
) -> Diagram:
    """The plant side of a scenario as a plain Diagram, on manipulation's
    ``MakeHardwareStation`` pattern: the stepped plant (see the module docstring) of
    the arm, the pipe wall's contact ring, the obstacles and the models of
    ``scenario.directives``, every joint on the plant's PD (:func:`pd_gains` at the
    start ``q_initial``, by default :func:`initial_positions`; the preload of
    :data:`PD_PRELOAD_ULPS`), the queried SceneGraph posed from the plant's state (the
    fine wall), and the visualizers of ``scenario.visualization`` when ``meshcat`` is
    given. A controller is added by the caller, or by :func:`AddSnakeController`.
    ``parser_prefinalize_callback`` is called, as in ``MakeHardwareStation``, with a
    Parser of the plant before it is finalized (after the scene and the directives),
    and with one of the queried plant alike (the same models in both: the same state),
    where the collision geometry it adds counts as an obstacle.

    Exported ports, named as HardwareStation names them: input
    ``snake_arm.desired_state`` ([q; v] of the arm, [feed, q; v] on a base feed); outputs
    ``snake_arm.state_estimated`` (the plant's [q; v] of the arm), ``query_object``
    (the queried SceneGraph's QueryObject: arm, obstacles and the fine wall pieces) and
    every output port of the plant by its own name. :func:`station_scene` gives the
    scenario, the plants and the scene records.
    """
    _check_gains(pd_bandwidth=pd_bandwidth, pd_damping=pd_damping)
    arm, pipe = scenario.make_arm(), scenario.make_pipe()
    _check_feed(scenario, arm)
    q0 = _start(scenario, arm, pipe, True) if q_initial is None else np.asarray(q_initial, float)
    builder = DiagramBuilder()
    callback = parser_prefinalize_callback
    plant, scene_graph, contact_scene = _add_plant(builder, scenario, arm, pipe, callback)
    # what the controller and the measurements query: the fine wall, posed from the
    # plant's state (the arm is the plant's only moving model)
    query_plant, query_graph, to_pose, scene = _add_posed_scene(
        builder, arm, pipe, "query_scene_graph", scenario, callback
    )
    builder.Connect(plant.get_state_output_port(), to_pose.get_input_port())
    instance = contact_scene.arm_instance
    desired_state = _add_joint_drive(builder, plant, instance, q0, pd_bandwidth, pd_damping)
    if meshcat is not None:
        _add_visualization(builder, scenario, plant, scene_graph, query_graph, meshcat)
    builder.ExportInput(desired_state, f"{ARM_NAME}.desired_state")
    builder.ExportOutput(plant.get_state_output_port(instance), f"{ARM_NAME}.state_estimated")
    builder.ExportOutput(query_graph.get_query_output_port(), "query_object")
    for i in range(plant.num_output_ports()):
        port = plant.get_output_port(i)
        builder.ExportOutput(port, port.get_name())
    held = StationScene(scenario, arm, pipe, plant, contact_scene, query_plant, scene, q0.copy())
    builder.AddNamedSystem(SCENE_SYSTEM, _SceneHolder(held))
    diagram = builder.Build()
    diagram.set_name("station")
    return cast(Diagram, diagram)


def AddSnakeController(
    builder: Any, station: Diagram, params: Any = None, *, connect_geometry_query: bool = True
) -> Any:
    """Add the scenario's controller to ``builder`` for ``station`` (a
    :func:`MakeSnakePlantStation` Diagram already in ``builder``), named "controller":
    :class:`drake_snake.controller.ScfabrikController` every ``scenario.controller_period``
    s, or on a base feed :class:`drake_snake.controller.InsertionController`, with
    ``params`` (default ``scenario.controller``), starting where the station does. Its
    ``desired_state`` drives ``snake_arm.desired_state``; the station's ``query_object``
    feeds its ``geometry_query`` unless ``connect_geometry_query=False``. Its target
    input (``X_WT_desired``, or ``depth_desired``) is left to the caller. Returns it."""
    held = station_scene(station)
    sc = held.scenario
    params = sc.controller if params is None else params
    common = dict(
        plant=held.query_plant,
        model_instance=held.scene.arm_instance,
        pipe_geometry_ids=held.scene.pipe_geometry_ids,
    )
    if sc.targets.kind == "insertion":
        mode, roll = sc.insertion_mode()
        controller = InsertionController(
            held.arm, held.pipe, sc.controller_period, params,
            depth_initial=float(sc.make_depths()[0]), mode=mode, roll=roll, **common,
        )  # fmt: skip
        if not np.array_equal(controller.x_initial, held.q_initial):
            raise ValueError(
                f"the station starts at {held.q_initial}, the controller's plan of the first "
                f"depth at {controller.x_initial}"
            )
    else:
        controller = ScfabrikController(
            held.arm, sc.controller_period, params, pipe=held.pipe,
            q_initial=held.q_initial, **common,
        )  # fmt: skip
    builder.AddNamedSystem("controller", controller)
    builder.Connect(
        controller.get_desired_state_output_port(),
        station.GetInputPort(f"{ARM_NAME}.desired_state"),
    )
    if connect_geometry_query:
        builder.Connect(
            station.GetOutputPort("query_object"), controller.get_geometry_query_input_port()
        )
    return controller


class SnakeStation(Diagram):
    """The closed loop of a scenario (built by :func:`MakeSnakeStation`): the station
    (:func:`MakeSnakePlantStation`, the subsystem "station"), its controller
    (:func:`AddSnakeController`, "controller") and the target source, with handles to
    their parts.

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

    def __init__(
        self,
        builder: Any,
        station: Diagram,
        controller: Any,
        target_source: Any,
        geometry_query_connected: bool,
    ) -> None:
        Diagram.__init__(self)
        builder.BuildInto(self)
        self.set_name("snake_station")
        self._station = station
        self._held = station_scene(station)
        self._controller = controller
        self._target_source = target_source
        self._geometry_query_connected = geometry_query_connected
        self._tool_frame = self._held.plant.GetFrameByName(
            "tool", self._held.contact_scene.arm_instance
        )

    def station(self) -> Diagram:
        """The plant side (:func:`MakeSnakePlantStation`), the subsystem "station"."""
        return self._station

    def plant(self) -> Any:
        return self._held.plant

    def scene_graph(self) -> Any:
        return self._station.GetSubsystemByName("scene_graph")

    def controller(self) -> Any:
        return self._controller

    def target_source(self) -> Any:
        return self._target_source

    @property
    def scene(self) -> SceneRecord:
        """The :class:`drake_snake.scene.SceneRecord` of the queried scene (arm instance,
        geometry ids in ``query_object``'s SceneGraph: the fine wall pieces)."""
        return self._held.scene

    @property
    def contact_scene(self) -> SceneRecord:
        """The :class:`drake_snake.scene.SceneRecord` of the plant's own scene (the
        coarse contact ring in ``pipe_geometry_ids``)."""
        return self._held.contact_scene

    def query_scene_graph(self) -> Any:
        """The SceneGraph that the controller and the measurements query."""
        return self._station.GetSubsystemByName("query_scene_graph")

    def query_plant(self) -> Any:
        """The kinematic copy of the arm that poses ``query_scene_graph`` (never stepped)."""
        return self._held.query_plant

    @property
    def arm(self) -> Any:
        return self._held.arm

    @property
    def pipe(self) -> Any:
        return self._held.pipe

    @property
    def scenario(self) -> Scenario:
        return self._held.scenario

    @property
    def q_initial(self) -> np.ndarray:
        """The q that the plant and the controller start from (IK of the first waypoint;
        for an arm on a base feed, [feed, q] of the first depth's insertion plan)."""
        return self._held.q_initial.copy()

    @property
    def geometry_query_connected(self) -> bool:
        """Whether the controller reads SceneGraph's distances (its status then reports
        them at every update)."""
        return self._geometry_query_connected

    @property
    def visualizer(self) -> Any:
        """The MeshcatVisualizer of the illustration, or None."""
        return next(
            (
                s
                for s in self._station.GetSystems()
                if isinstance(s, MeshcatVisualizer) and "illustration" in s.get_name()
            ),
            None,
        )

    def tool_pose(self, root_context: Any) -> np.ndarray:
        """The plant's tool pose X_WT (4x4) in ``root_context``."""
        plant = self._held.plant
        ctx = plant.GetMyContextFromRoot(root_context)
        X_WT = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._tool_frame)
        return cast(np.ndarray, X_WT.GetAsMatrix4())


def _add_target_source(
    builder: Any, held: StationScene, controller: Any, dwell_fraction: float
) -> Any:
    """The scenario's target source (an :class:`InsertionSource` of its depths on a
    base feed, else a :class:`TargetSource` of its waypoints) on the controller's target
    input, its ``X_WT`` exported as ``X_WT_target``."""
    sc = held.scenario
    if sc.targets.kind == "insertion":
        _, roll = sc.insertion_mode()
        source = InsertionSource(
            sc.make_depths(), held.pipe, held.arm.X_WB, sc.settle_time, sc.segment_duration,
            dwell_fraction, roll=roll,
        )  # fmt: skip
        builder.AddNamedSystem("target_source", source)
        builder.Connect(source.GetOutputPort("depth"), controller.get_depth_desired_input_port())
    else:
        targets = np.asarray(sc.make_targets(), dtype=float)
        source = TargetSource(targets, sc.settle_time, sc.segment_duration, dwell_fraction)
        builder.AddNamedSystem("target_source", source)
        builder.Connect(source.get_output_port(), controller.get_X_WT_desired_input_port())
    builder.ExportOutput(source.GetOutputPort("X_WT"), "X_WT_target")
    return source


def _add_target_display(builder: Any, held: StationScene, meshcat: Any, source: Any) -> None:
    """The target path and the camera on ``meshcat``, and the target triad on the
    target source's pose (or the exported ``X_WT_desired`` without one)."""
    sc, arm, pipe = held.scenario, held.arm, held.pipe
    targets = np.asarray(sc.make_targets(), dtype=float)
    draw_path(meshcat, targets[:, :3, 3])
    seen = [arm.X_WB[:3, 3][None, :], targets[:, :3, 3]]
    if pipe is not None:
        seen.append(pipe.vertices @ arm.X_WB[:3, :3].T + arm.X_WB[:3, 3])
    set_camera(meshcat, np.vstack(seen))
    triad = builder.AddNamedSystem(
        "target_triad", TargetTriadPublisher(meshcat, period=sc.visualization.publish_period)
    )
    if source is not None:
        builder.Connect(source.GetOutputPort("X_WT"), triad.get_input_port())
    elif sc.targets.kind != "insertion":
        builder.ConnectInput("X_WT_desired", triad.get_input_port())


def MakeSnakeStation(
    scenario: Scenario,
    meshcat: Meshcat | None = None,
    target_source: bool = True,
    pd_bandwidth: float = PD_BANDWIDTH,
    pd_damping: float = PD_DAMPING,
    dwell_fraction: float = DWELL_FRACTION,
    connect_geometry_query: bool = True,
) -> SnakeStation:
    """The closed loop of a :class:`drake_snake.scenario.Scenario`: its station
    (:func:`MakeSnakePlantStation`: the plant, gravity off, see the module docstring;
    the pipe wall, the obstacles and the models of ``scenario.directives``, whose
    collision geometry counts as obstacles; each joint on the plant's built-in PD; the
    queried SceneGraph; the visualizers of ``scenario.visualization`` when ``meshcat``
    is given), its controller every ``scenario.controller_period`` s
    (:func:`AddSnakeController`, SceneGraph's query port connected), a
    :class:`TargetSource` playing ``scenario.make_targets()`` and, with ``meshcat``,
    the target path and triad. The plant and the controller start at the IK solution
    of the first waypoint. Returns a :class:`SnakeStation`.

    Options: ``target_source=False`` exports the controller's ``X_WT_desired`` input
    instead of playing the waypoints; ``pd_bandwidth`` / ``pd_damping`` shape the joint
    gains (:func:`pd_gains`); ``dwell_fraction`` is the target source's hold;
    ``connect_geometry_query=False`` leaves the controller (and the choice of the
    starting q) blind to SceneGraph (the analytic pipe still constrains it), to show
    what the obstacle distances buy.
    """
    insertion = scenario.targets.kind == "insertion"
    _check_gains(pd_bandwidth=pd_bandwidth, pd_damping=pd_damping)
    q_initial = None if connect_geometry_query else initial_positions(scenario, False)
    builder = DiagramBuilder()
    station = builder.AddNamedSystem(
        "station",
        MakeSnakePlantStation(
            scenario, meshcat, q_initial=q_initial, pd_bandwidth=pd_bandwidth,
            pd_damping=pd_damping,
        ),
    )  # fmt: skip
    held = station_scene(station)
    controller = AddSnakeController(builder, station, connect_geometry_query=connect_geometry_query)
    source = None
    if target_source:
        source = _add_target_source(builder, held, controller, dwell_fraction)
    elif insertion:
        builder.ExportInput(controller.get_depth_desired_input_port(), "depth_desired")
    else:
        builder.ExportInput(controller.get_X_WT_desired_input_port(), "X_WT_desired")
    if meshcat is not None:
        _add_target_display(builder, held, meshcat, source)
    builder.ExportOutput(controller.get_q_commanded_output_port(), "q_commanded")
    builder.ExportOutput(controller.get_desired_state_output_port(), "desired_state")
    builder.ExportOutput(controller.get_status_output_port(), "controller_status")
    builder.ExportOutput(station.GetOutputPort(f"{ARM_NAME}.state_estimated"), "arm_state")
    if insertion:
        builder.ExportOutput(controller.get_depth_commanded_output_port(), "depth_commanded")
    builder.ExportOutput(station.GetOutputPort("query_object"), "query_object")
    return SnakeStation(builder, station, controller, source, bool(connect_geometry_query))
