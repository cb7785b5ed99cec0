"""ScfabrikController: SCFABRIK (paper §3, Alg. 4) as a discrete-update Drake LeafSystem.

Modelled on Drake's ``DifferentialInverseKinematicsIntegrator``: the commanded q lives
in discrete state, one periodic update at ``time_step`` reads the ports, calls the
controller's Drake-free step (:mod:`drake_snake.command`: the IK warm-started from that
state, the command moved towards the solution at a bounded joint speed) once and
writes its answer into the state, and the outputs are the state itself, so no input
feeds an output directly and a loop through the plant and SceneGraph is no algebraic
loop. The ``status`` output is a :class:`ControllerStatus` (a pydrake ``namedview``:
``ControllerStatus(port.Eval(context)).converged``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_snake.arm import SnakeArm
from drake_snake.chain import SerialChain
from drake_snake.command import (
    DEPTH_BISECTIONS,
    HELD,
    MOTION_CODES,
    MOVING,
    ON_TARGET,
    PATH_BISECTIONS,
    PLANS_KEPT,
    POSE_TOLERANCE,
    SAME_TARGET_TOLERANCE,
    ControllerParams,
    InsertionCommand,
    InsertionParams,
    ScfabrikCommand,
    ScfabrikParams,
    configuration_clearance,
    rate_limited_step,
)
from drake_snake.environment import EnvironmentPair, EnvironmentQuery
from drake_snake.pipe import Pipe
from drake_snake.scene import arm_geometry_ids, arm_link_of_geometry
from drake_snake.solvers import Obstacles, Status
from drake_snake.warmup import warm_up

__all__ = [
    "DEPTH_BISECTIONS",
    "HELD",
    "MOTION_CODES",
    "MOVING",
    "ON_TARGET",
    "PATH_BISECTIONS",
    "PLANS_KEPT",
    "POSE_TOLERANCE",
    "SAME_TARGET_TOLERANCE",
    "STATUS_CODES",
    "STATUS_FIELDS",
    "STATUS_SIZE",
    "ControllerParams",
    "ControllerStatus",
    "InsertionController",
    "InsertionParams",
    "ScfabrikController",
    "ScfabrikParams",
    "configuration_clearance",
    "half_spaces",
    "rate_limited_step",
    "status_as_dict",
]

#: Layout of the ``status`` output (discrete state group 1), one entry per index, read
#: by name through :class:`ControllerStatus`:
#:
#: - ``converged``: 1 when the commanded q is the last solution and that solution met
#:   both tolerances and the clearance (the command is on target), else 0
#: - ``iterations``: solver iterations of the last update
#: - ``position_error``: m, measured by FK of the commanded q against the target
#: - ``orientation_error``: rad, likewise (its meaning depends on the mode)
#: - ``min_clearance``: m, the minimum signed distance SceneGraph reports between the
#:   arm and any environment geometry within ``influence_distance``; +inf when none is
#:   that close or ``geometry_query`` is not connected
#: - ``min_wall_clearance``, ``min_obstacle_clearance``: the same minimum split between
#:   the pipe wall pieces (``pipe_geometry_ids``) and every other geometry
#: - ``solver_clearance``: m, the clearance the solver measured on its own model
#:   (analytic pipe and the obstacle half-spaces) for its solution; +inf when it had
#:   neither
#: - ``target_valid``: 0 when the last target was not finite (q was held), else 1
#: - ``status_code``: index of the solver's Status in :data:`STATUS_CODES` (-1 when
#:   nothing was solved: no update yet, or the target was rejected)
#: - ``num_obstacle_constraints``: half-spaces handed to the solver by the last update
#: - ``motion``: :data:`MOTION_CODES` index: 0 on target (the command is the solution),
#:   1 moving towards the solution at the joint speed limit, 2 held (no clear step
#:   towards the solution, or the target was rejected)
#: - ``max_joint_step``: rad, the largest joint change of the command in this update
#: - ``solution_position_error``, ``solution_orientation_error``: the solver's
#:   solution against the target (the command reaches them once on target)
#: - ``state_valid``: 0 when the measured state was read but not finite (ignored), else 1
STATUS_FIELDS = (
    "converged",
    "iterations",
    "position_error",
    "orientation_error",
    "min_clearance",
    "min_wall_clearance",
    "min_obstacle_clearance",
    "solver_clearance",
    "target_valid",
    "status_code",
    "num_obstacle_constraints",
    "motion",
    "max_joint_step",
    "solution_position_error",
    "solution_orientation_error",
    "state_valid",
)
STATUS_SIZE = len(STATUS_FIELDS)
#: The ``status`` vector read by name: ``ControllerStatus(values).converged`` (a pydrake
#: ``namedview``: a view, writing a field writes ``values``; fields
#: :data:`STATUS_FIELDS`).
ControllerStatus: Any = namedview("ControllerStatus", STATUS_FIELDS)
ControllerStatus.__module__ = __name__
ControllerStatus.__doc__ = (
    "The controllers' ``status`` vector viewed by field name (a pydrake ``namedview`` "
    "on the values it is given: ``ControllerStatus(port.Eval(context)).converged``; "
    "the fields are :data:`STATUS_FIELDS`)."
)
#: {field: index} of the status vector (kept for old callers: read
#: :class:`ControllerStatus` fields instead)
STATUS_INDEX = {name: i for i, name in enumerate(STATUS_FIELDS)}
#: ``status_code`` values, in order.
STATUS_CODES = (Status.CONVERGED, Status.MAX_ITERATIONS, Status.UNREACHABLE, Status.OBSTRUCTED)


def status_as_dict(status: ArrayLike) -> dict[str, float]:
    """The ``status`` vector as {field: value} (see :data:`STATUS_FIELDS`)."""
    v = np.asarray(status, dtype=float).reshape(-1)
    if v.shape != (STATUS_SIZE,):
        raise ValueError(f"status must have {STATUS_SIZE} entries, got {v.shape}")
    return {name: float(v[i]) for i, name in enumerate(STATUS_FIELDS)}


def _initial_status() -> np.ndarray:
    s = np.zeros(STATUS_SIZE)
    view = ControllerStatus(s)
    for name in (
        "position_error",
        "orientation_error",
        "min_clearance",
        "min_wall_clearance",
        "min_obstacle_clearance",
        "solver_clearance",
        "solution_position_error",
        "solution_orientation_error",
    ):
        setattr(view, name, math.inf)
    view.status_code = -1.0
    view.motion = HELD
    view.state_valid = 1.0
    return s


_INITIAL_STATUS = _initial_status()
#: The fields an update that solves nothing carries over from the last one.
_CARRIED = np.array(
    [
        STATUS_INDEX[name]
        for name in (
            "converged",
            "iterations",
            "position_error",
            "orientation_error",
            "solver_clearance",
            "target_valid",
            "status_code",
            "motion",
            "solution_position_error",
            "solution_orientation_error",
        )
    ]
)


def _measured_status(wall: float, other: float, constraints: int, valid: bool) -> Any:
    """A fresh status (a :class:`ControllerStatus`) holding what an update measured:
    the SceneGraph clearances, the half-spaces handed over, the measured state's
    validity; the rest as before any update."""
    status = ControllerStatus(_INITIAL_STATUS.copy())
    status.min_clearance = min(wall, other)
    status.min_wall_clearance = wall
    status.min_obstacle_clearance = other
    status.num_obstacle_constraints = constraints
    status.state_valid = 1.0 if valid else 0.0
    return status


def half_spaces(
    pairs: Iterable[EnvironmentPair],
    X_BW: np.ndarray,
    link_of: Mapping[GeometryId, int],
    skip: frozenset[GeometryId] = frozenset(),
) -> Obstacles | None:
    """SceneGraph pairs (:class:`drake_snake.environment.EnvironmentPair`) as base-frame
    :class:`Obstacles` rows, each binding the link it was measured for; pairs with a
    geometry in ``skip`` are left out. None when no row remains."""
    rows = [e for e in pairs if e.other_id not in skip]
    if not rows:
        return None
    R_BW, p_BW = X_BW[:3, :3], X_BW[:3, 3]
    points = np.array([R_BW @ e.p_WC + p_BW for e in rows])
    normals = np.array([R_BW @ e.nhat_W for e in rows])
    links = np.array([link_of.get(e.arm_id, -1) for e in rows], dtype=np.int64)
    return Obstacles(points, normals, links)


def _wall_and_other(
    pairs: Iterable[EnvironmentPair], wall_ids: frozenset[GeometryId]
) -> tuple[float, float]:
    """The smallest distances of ``pairs`` to the wall pieces and to everything else."""
    wall = other = math.inf
    for e in pairs:
        if e.other_id in wall_ids:
            wall = min(wall, e.distance)
        else:
            other = min(other, e.distance)
    return wall, other


def resolve_arm(
    arm: SnakeArm | SerialChain | None,
    plant: MultibodyPlant | None,
    model_instance: ModelInstanceIndex | None,
    scene_graph: SceneGraph | None,
) -> SnakeArm | SerialChain:
    """The arm given, or (for None) the one read from the plant's model instance;
    ValueError for a half-given plant or anything else."""
    if (plant is None) != (model_instance is None):
        raise ValueError("plant and model_instance must be given together")
    if plant is not None:
        from drake_snake.model import check_plant_instance

        check_plant_instance(plant, model_instance)
    if arm is None:
        if plant is None:
            raise ValueError(
                "arm must be a SnakeArm or a SerialChain (or None together with plant)"
            )
        from drake_snake.model import read_arm

        try:
            arm = read_arm(plant, model_instance, scene_graph=scene_graph)
        except ValueError as exc:
            if scene_graph is None and "link radii" in str(exc):
                raise ValueError(
                    "arm=None reads the link radii from the collision shapes: pass "
                    "scene_graph= (the plant's SceneGraph), or an arm read with its "
                    "radii: drake_snake.read_arm(plant, model_instance, link_radius=...)"
                ) from None
            raise
    if not isinstance(arm, (SnakeArm, SerialChain)):
        raise ValueError(f"arm must be a SnakeArm or a SerialChain, got {type(arm).__name__}")
    return arm


def check_against_plant(
    arm: SnakeArm | SerialChain, plant: MultibodyPlant, model_instance: ModelInstanceIndex
) -> None:
    """ValueError naming what differs between ``arm`` and the arm the plant's model
    instance holds (positions: nq, and the feed first for an arm on a base feed)."""
    from drake_snake.model import arm_differences

    n_plant = plant.num_positions(model_instance)
    n_arm = arm.nq + (1 if arm.has_feed else 0)
    if n_plant != n_arm:
        what = "the arm with its feed has nq + 1" if arm.has_feed else "the arm has nq"
        raise ValueError(f"the plant's model instance has {n_plant} positions, {what} = {n_arm}")
    if isinstance(arm, SerialChain):
        from drake_snake.model import chain_differences

        diffs = chain_differences(arm, plant, model_instance)
        if diffs:
            raise ValueError("arm differs from the plant's: " + "; ".join(diffs))
        return
    try:
        plant_arm = SnakeArm.from_plant(plant, model_instance, link_radius=arm.link_radii)
    except ValueError as exc:
        raise ValueError(f"arm: cannot read the arm from the plant: {exc}") from None
    diffs = arm_differences(arm, plant_arm)
    if diffs:
        raise ValueError("arm differs from the plant's: " + "; ".join(diffs))


class _CommandSystem(LeafSystem):
    """What both controllers share: the discrete state (the command, the status, one
    group of the controller's own, the command's velocity), the outputs computed from
    it (``q_commanded``, ``desired_state`` and ``status``), the two update events
    (``_initialize``, ``_update`` every time step) and the SceneGraph query."""

    _command: ScfabrikCommand | InsertionCommand
    _arm: SnakeArm | SerialChain
    _pipe: Pipe | None
    _arm_ids: frozenset[GeometryId]
    _pipe_ids: frozenset[GeometryId]
    _query: EnvironmentQuery
    _state_port: Any
    _query_port: Any

    # ------------------------------------------------------------------ accessors
    @property
    def arm(self) -> SnakeArm | SerialChain:
        return self._arm

    @property
    def pipe(self) -> Pipe | None:
        return self._pipe

    @property
    def params(self) -> ScfabrikParams | InsertionParams:
        """A copy of the parameters (changing it changes nothing: build a new controller)."""
        return copy.deepcopy(self._command.params)

    @property
    def time_step(self) -> float:
        return self._command.time_step

    @property
    def max_joint_step(self) -> float:
        """The largest joint change of the command per update: max_joint_speed *
        time_step (rad)."""
        return self._command.max_step

    def get_state_input_port(self) -> Any:
        return self._state_port

    def get_geometry_query_input_port(self) -> Any:
        return self._query_port

    def get_q_commanded_output_port(self) -> Any:
        return self._q_out

    def get_desired_state_output_port(self) -> Any:
        return self._x_out

    def get_status_output_port(self) -> Any:
        return self._status_out

    def GetPositions(self, context: Any) -> np.ndarray:
        """The command held in ``context``: q (ScfabrikController) or [feed, q]
        (InsertionController)."""
        return np.array(context.get_discrete_state(self._command_index).get_value())

    def GetVelocities(self, context: Any) -> np.ndarray:
        """The command's velocity held in ``context`` (the same layout as
        :meth:`GetPositions`)."""
        return np.array(context.get_discrete_state(self._velocity_index).get_value())

    def GetStatus(self, context: Any) -> dict[str, float]:
        """The status held in ``context`` as a dict (see :data:`STATUS_FIELDS`)."""
        return status_as_dict(context.get_discrete_state(self._status_index).get_value())

    def GetStatusView(self, context: Any) -> Any:
        """A copy of the status held in ``context``, read by field name (a
        :class:`ControllerStatus`)."""
        return ControllerStatus(
            np.array(context.get_discrete_state(self._status_index).get_value())
        )

    # ------------------------------------------------------------------ declarations
    def _declare_command(
        self,
        x_initial: np.ndarray,
        own: ArrayLike,
        plant: MultibodyPlant | None,
        model_instance: ModelInstanceIndex | None,
        pipe_geometry_ids: Iterable[GeometryId],
    ) -> tuple[int, int, int, int]:
        """Declare the state groups 0 (the command ``x_initial``), 1 (the status), 2
        (``own``), 3 (the velocity), the three outputs and the events, and the query
        of the arm's geometries (given ``plant``); returns the four group indices."""
        self._arm_ids = frozenset()
        if plant is not None:
            self._arm_ids = frozenset(arm_geometry_ids(plant, model_instance))
        self._pipe_ids = frozenset(pipe_geometry_ids)
        # the wall pieces are measured even where their contact with the arm is filtered
        self._query = EnvironmentQuery(self._arm_ids, query_only=self._pipe_ids)
        n = len(x_initial)
        self._command_index = self.DeclareDiscreteState(BasicVector(x_initial))
        self._status_index = self.DeclareDiscreteState(BasicVector(_initial_status()))
        own_index = self.DeclareDiscreteState(BasicVector(own))
        self._velocity_index = self.DeclareDiscreteState(BasicVector(np.zeros(n)))
        self._x_buffer = np.zeros(2 * n)
        self._q_out = self.DeclareStateOutputPort("q_commanded", self._command_index)
        # [x; v] depends on the discrete state only, declared through its tickets so it
        # is no feedthrough
        self._x_out = self.DeclareVectorOutputPort(
            "desired_state",
            2 * n,
            self._calc_desired_state,
            prerequisites_of_calc={
                self.time_ticket(),
                self.discrete_state_ticket(self._command_index),
                self.discrete_state_ticket(self._velocity_index),
            },
        )
        self._status_out = self.DeclareStateOutputPort("status", self._status_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._command.time_step, 0.0, self._update)
        # every kernel an update can reach, loaded now rather than inside an update
        # (once per process)
        warm_up()
        return self._command_index, self._status_index, own_index, self._velocity_index

    def _pairs(self, context: Any, skip: frozenset[GeometryId]) -> list[EnvironmentPair] | None:
        """SceneGraph's pairs within ``params.influence_distance`` (of the pieces in
        ``skip``, which only count for the clearance, only the nearest are asked
        about); None when ``geometry_query`` is not connected."""
        if not self._query_port.HasValue(context):
            return None
        if not self._arm_ids:
            raise ValueError(
                f"geometry_query is connected but the {type(self).__name__} was built "
                "without plant and model_instance, so it cannot tell the arm's geometries apart"
            )
        return self._query.pairs(
            self._query_port.Eval(context),
            self._command.params.influence_distance,
            distance_only=skip,
            nearest_only=True,
        )

    def _index_geometry(self, context: Any) -> None:
        """At initialization, the SceneGraph query that every update makes, once: what
        it builds on first use (the geometries' index, a thousand wall pieces took
        0.15 s; the masks of the pieces asked about) is then built before the updates."""
        if self._arm_ids and self._query_port.HasValue(context):
            self._query_environment(context)

    def _query_environment(self, context: Any) -> None:
        raise NotImplementedError

    def _measured(self, context: Any) -> tuple[np.ndarray | None, bool]:
        """(x or None, valid): the measured command-state vector, None when unconnected."""
        raise NotImplementedError

    def _initialize(self, context: Any, discrete_state: Any) -> Any:
        """Start the command at the measured configuration, and index the geometry."""
        x, _ = self._measured(context)
        if x is not None:
            discrete_state.get_mutable_vector(self._command_index).SetFromVector(x)
        self._index_geometry(context)
        return EventStatus.Succeeded()

    def _update(self, context: Any, discrete_state: Any) -> Any:
        raise NotImplementedError

    def _write(self, discrete_state: Any, x: np.ndarray, x_from: np.ndarray, status: Any) -> Any:
        """Write the command x, its velocity from x_from and the status."""
        discrete_state.get_mutable_vector(self._command_index).SetFromVector(x)
        discrete_state.get_mutable_vector(self._velocity_index).SetFromVector(
            (x - x_from) / self._command.time_step
        )
        discrete_state.get_mutable_vector(self._status_index).SetFromVector(status[:])
        return EventStatus.Succeeded()

    def _calc_desired_state(self, context: Any, output: Any) -> None:
        # evaluated at every plant step: [x - v (dt - since the last update); v]
        x = context.get_discrete_state(self._command_index).get_value()
        v = context.get_discrete_state(self._velocity_index).get_value()
        dt = self._command.time_step
        t = context.get_time()
        since = min(max(t - math.floor(t / dt + 1e-9) * dt, 0.0), dt)
        out = self._x_buffer
        n = x.shape[0]
        np.multiply(v, since - dt, out=out[:n])
        out[:n] += x
        out[n:] = v
        output.SetFromVector(out)


class ScfabrikController(_CommandSystem):
    """Solves the arm's IK for a tool target every ``time_step`` seconds (paper Alg. 4)
    and moves the commanded q towards the solution at a bounded joint speed.

    .. pydrake_system::

        name: ScfabrikController
        input_ports:
        - X_WT_desired
        - q_measured (optional)
        - state (optional)
        - geometry_query (optional)
        output_ports:
        - q_commanded
        - desired_state
        - status

    ``X_WT_desired`` is an abstract RigidTransform, the tool target in world; it is
    expressed in the arm's base frame with ``arm.X_WB`` before solving. The measured
    configuration comes either as ``q_measured`` (nq) or as the plant's ``state``
    [q; v] (2 nq, e.g. ``plant.get_state_output_port(model_instance)``); connect at
    most one. It seeds q at initialization, and warm-starts every solve when
    ``params.use_q_measured`` (off by default: measured-q feedback on a redundant arm
    can oscillate, drake#9773); a non-finite measurement is ignored and reported
    (``state_valid``). ``geometry_query`` (a QueryObject from SceneGraph) needs
    ``plant`` and ``model_instance`` to tell the arm's geometries from the rest;
    each update turns the pairs within ``params.influence_distance`` into half-space
    constraints (:class:`drake_snake.Obstacles`) and reports the minimum signed
    distance in ``status``. Pairs with ``pipe_geometry_ids`` (the pipe wall pieces of
    :mod:`drake_snake.scene`) are left out of the constraints whenever the analytic
    ``pipe`` is handed to the solver, which models the bore exactly; they still count
    for the measured clearance.

    The arm and the plant: given ``plant`` and ``model_instance``, the arm is checked
    against the arm read from the plant (:meth:`drake_snake.SnakeArm.from_plant`: base
    pose, link lengths, joint order; the arm's joint limits must lie within the
    plant's) and any difference is a ValueError naming it; with ``arm=None`` the arm
    is the plant's (link radii from ``scene_graph``'s collision shapes). So the status
    speaks of the plant's own tool.

    Each update: the IK is solved from the commanded q (a tracking step of Alg. 4 from
    the pose that q reaches, see :func:`drake_snake.tracking.tracking_step`); then
    the command moves towards the solution by at most ``params.max_joint_speed *
    time_step`` in every joint (:func:`rate_limited_step`). When that straight step
    would bring the arm nearer the pipe or the obstacles than allowed, the move is
    retried towards intermediate targets between the commanded tool pose and the
    target (up to :data:`PATH_BISECTIONS` halvings), then slid along the wall (a part of
    the straight step whose own tool pose is solved locally from it,
    :meth:`drake_snake.command.ScfabrikCommand.slide`); when no clear step is found
    the command is held. A target equal to the last one that the command already meets is
    not solved again while no obstacle constrains the arm (the same target: every entry
    within :data:`SAME_TARGET_TOLERANCE` of the last solved one).

    Discrete state: q (group 0), the status (group 1), the base-frame target of the
    last update (group 2) and the commanded joint velocity (group 3), all written by
    the one periodic update.

    Outputs (from state and time, no direct feedthrough): ``q_commanded`` (nq, the
    command of the last update), ``desired_state`` = [q(t); v] (2 nq, for a plant's PD
    desired-state port: v is the command's velocity over the last update, and q(t)
    runs at that velocity from the command before it to the last one, which it
    reaches when the next update comes, see :meth:`desired_positions`) and
    ``status`` (a :class:`ControllerStatus`, see :data:`STATUS_FIELDS`). A target that
    is not a rigid transform (non-finite, or a rotation that is not orthonormal within
    :data:`POSE_TOLERANCE`, which pydrake's RotationMatrix accepts unchecked) holds the
    last q with v = 0 and sets ``target_valid`` to 0.

    The update is :class:`drake_snake.command.ScfabrikCommand`'s. The parameters (a
    :class:`drake_snake.command.ScfabrikParams`, or the scenario's
    :class:`ControllerParams`) are validated and copied at construction (:attr:`params`
    returns a copy); to change them, build a new controller.
    """

    def __init__(
        self,
        arm: SnakeArm | SerialChain | None,
        time_step: float,
        params: ScfabrikParams | ControllerParams | None = None,
        plant: MultibodyPlant | None = None,
        model_instance: ModelInstanceIndex | None = None,
        pipe: Pipe | None = None,
        pipe_geometry_ids: Iterable[GeometryId] = (),
        q_initial: ArrayLike | None = None,
        scene_graph: SceneGraph | None = None,
    ) -> None:
        super().__init__()
        self._command: ScfabrikCommand
        arm = resolve_arm(arm, plant, model_instance, scene_graph)
        if arm.has_feed:
            raise ValueError("arm has a base feed: drive it by depths with InsertionController")
        self._arm, self._pipe = arm, pipe
        self._command = ScfabrikCommand(arm, params, pipe, time_step)
        nq = arm.nq
        self._link_of: dict[GeometryId, int] = {}
        if plant is not None:
            assert model_instance is not None
            check_against_plant(arm, plant, model_instance)
            # a witness pair binds the link it was measured for (Obstacles.links)
            self._link_of = arm_link_of_geometry(plant, model_instance, arm)
        q0 = self._checked_q("q_initial", np.zeros(nq) if q_initial is None else q_initial)
        self._X_port = self.DeclareAbstractInputPort(
            "X_WT_desired", AbstractValue.Make(RigidTransform())
        )
        self._q_measured_port = self.DeclareVectorInputPort("q_measured", nq)
        self._state_port = self.DeclareVectorInputPort("state", 2 * nq)
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        # group 2: the base-frame target of the last solved update
        self._q_index, self._status_index, self._target_index, self._v_index = (
            self._declare_command(
                q0, np.eye(4)[:3].reshape(-1), plant, model_instance, pipe_geometry_ids
            )
        )

    # ------------------------------------------------------------------ accessors
    def get_X_WT_desired_input_port(self) -> Any:
        return self._X_port

    def get_q_measured_input_port(self) -> Any:
        return self._q_measured_port

    def SetPositions(self, context: Any, q: ArrayLike) -> None:
        """Set the commanded q held in ``context`` (the warm start of the next update)."""
        context.get_mutable_discrete_state(self._q_index).SetFromVector(self._checked_q("q", q))

    def _checked_q(self, name: str, q: ArrayLike) -> np.ndarray:
        q = self._arm.check_q(q, name)
        if not self._arm.within_limits(q, tol=1e-9):
            raise ValueError(f"{name} is outside the arm's joint limits")
        return self._arm.clip(q)

    def desired_positions(self, context: Any) -> np.ndarray:
        """The ramp that ``desired_state`` follows: the last update's command at the
        next update, reached at the commanded velocity from the one before."""
        q = context.get_discrete_state(self._q_index).get_value()
        v = context.get_discrete_state(self._v_index).get_value()
        dt = self.time_step
        t = context.get_time()
        since = t - math.floor(t / dt + 1e-9) * dt  # time since the last update
        result: np.ndarray = q - v * (dt - min(max(since, 0.0), dt))
        return result

    # ------------------------------------------------------------------ ports
    def _measured(self, context: Any) -> tuple[np.ndarray | None, bool]:
        """(q or None, valid): the measured q from ``q_measured`` or ``state``."""
        has_q = self._q_measured_port.HasValue(context)
        has_x = self._state_port.HasValue(context)
        if has_q and has_x:
            raise RuntimeError(
                "ScfabrikController: connect either 'q_measured' or 'state', not both"
            )
        if not (has_q or has_x):
            return None, True
        if has_q:
            q = np.asarray(self._q_measured_port.Eval(context), dtype=float)
        else:
            q = np.asarray(self._state_port.Eval(context), dtype=float)[: self._arm.nq]
        if not np.all(np.isfinite(q)):
            return None, False
        return self._arm.clip(q), True

    def _environment(self, context: Any) -> tuple[Obstacles | None, tuple[float, float]]:
        """Obstacle half-spaces (base frame) and the measured minimum clearances
        (pipe wall, everything else)."""
        # with the analytic pipe in the solver the wall pieces only count for clearance
        skip = self._pipe_ids if self._command.pipe is not None else frozenset()
        pairs = self._pairs(context, skip)
        if pairs is None:
            return None, (math.inf, math.inf)
        obstacles = half_spaces(pairs, self._command.X_BW, self._link_of, skip)
        return obstacles, _wall_and_other(pairs, self._pipe_ids)

    # ------------------------------------------------------------------ events
    def _query_environment(self, context: Any) -> None:
        self._environment(context)

    def _update(self, context: Any, discrete_state: Any) -> Any:
        state = context.get_discrete_state
        q_cmd = state(self._q_index).get_value().copy()
        last = ControllerStatus(state(self._status_index).get_value())
        if not self._X_port.HasValue(context):
            raise RuntimeError(
                "ScfabrikController: the required input port 'X_WT_desired' is not connected"
            )
        X_WT = self._X_port.Eval(context).GetAsMatrix4()
        obstacles, (wall, other) = self._environment(context)
        q_measured, valid = self._measured(context)
        n = 0 if obstacles is None else len(obstacles)
        status = _measured_status(wall, other, n, valid)
        use_measured = self._command.params.use_q_measured and q_measured is not None
        q0 = q_measured if use_measured and q_measured is not None else q_cmd
        met = last.converged == 1.0 and last.num_obstacle_constraints == 0.0
        X_last = state(self._target_index).get_value()
        u = self._command.update(q_cmd, q0, X_WT, obstacles, X_last, met)
        if u.result is None:
            if u.target_valid:
                # the same target, met: the last solve's fields carried over
                status[_CARRIED] = last[_CARRIED]
                status.iterations = 0.0
                status.max_joint_step = 0.0
            return self._write(discrete_state, q_cmd, q_cmd, status)
        res, X_BT = u.result, u.X_BT
        assert X_BT is not None  # solved: the target was a rigid transform
        discrete_state.get_mutable_vector(self._target_index).SetFromVector(X_BT[:3].reshape(-1))
        status.converged = 1.0 if (u.motion == ON_TARGET and res.success) else 0.0
        status.iterations = res.iterations
        status.position_error = u.position_error
        status.orientation_error = u.orientation_error
        status.solver_clearance = res.clearance
        status.target_valid = 1.0
        status.status_code = STATUS_CODES.index(res.status)
        status.motion = u.motion
        status.max_joint_step = float(np.max(np.abs(u.q - q_cmd)))
        status.solution_position_error = u.solution_position_error
        status.solution_orientation_error = u.solution_orientation_error
        return self._write(discrete_state, u.q, q_cmd, status)


class InsertionController(_CommandSystem):
    """Follow-the-leader insertion (:func:`drake_snake.insert`) as a discrete-update
    Drake LeafSystem: drives an arm with a base feed to the tip depths it is given.

    .. pydrake_system::

        name: InsertionController
        input_ports:
        - depth_desired
        - state (optional)
        - geometry_query (optional)
        output_ports:
        - q_commanded
        - desired_state
        - status
        - depth_commanded

    ``depth_desired`` (1) is the tip's arc length along ``pipe``'s centerline from its
    mouth (m; e.g. :class:`drake_snake.station.InsertionSource`). ``pipe`` is in the
    arm's base frame B (at zero feed) and its mouth on B's x axis, as for
    :func:`drake_snake.insert`. The commanded positions are the plant's: ``[feed, q]``
    (nq + 1), so ``q_commanded`` has nq + 1 entries and ``desired_state`` =
    [x(t); v] 2 (nq + 1), for the plant's PD desired-state port (the feed actuator
    first, as :func:`drake_snake.model.arm_sdf` makes it).

    ``mode`` is what the tool holds at each depth, as for :func:`drake_snake.insert`:
    "position" (the tip on the centerline), "pointing" (and the tool along the
    tangent) or "pose" (and rolled by ``roll`` rad about it from the roll reference of
    :meth:`drake_snake.insertion.SweptPath.frame`). Each update moves the commanded
    depth towards ``depth_desired`` by at most ``params.max_feed_speed * time_step``
    and plans that depth as :func:`drake_snake.insert` does
    (:class:`drake_snake.insertion.DepthPlanner`): the exact follow-the-leader shape
    (every joint point on the path the tip has swept; in pointing and pose modes the
    last link along the tangent, the distal modules re-aimed for the roll) where it
    fits the joint limits, the feed range and the bore with ``params.clearance_margin``
    to spare, else SCFABRIK with the pipe, warm-started from the follow-the-leader
    shape clipped to the limits. The planned
    (feed, q) is taken when it is within ``max_feed_speed * time_step`` of the commanded
    feed and ``max_joint_speed * time_step`` of every commanded joint and the plan is
    clear; otherwise the depth step is shrunk by the ratio the plan exceeds the limits
    by (halved when the plan is not clear), up to :data:`DEPTH_BISECTIONS` times.
    So the arm moves along the follow-the-leader family, never faster than the rate
    limits. When even the smallest step does not fit (the command is off the family,
    e.g. from a measured state elsewhere), the command moves straight towards the plan
    at the current depth at the rate limits, if that keeps the pipe clearance; else it
    is held.

    ``geometry_query`` (with ``plant`` and ``model_instance``) is only measured: the
    minimum signed distances from the arm to the pipe wall pieces
    (``pipe_geometry_ids``) and to everything else are reported in ``status``; the
    plan knows the pipe, not other obstacles. ``state`` (the plant's [x; v]) seeds the
    command at initialization. ``status`` has :data:`STATUS_FIELDS`' layout, its
    errors measured by FK of the commanded (feed, q) against the tool target at
    ``depth_desired`` (:meth:`target`: the centerline point; in pointing and pose modes
    the tangent frame rolled by ``roll``; ``orientation_error`` is 0 in position mode);
    ``max_joint_step`` is over the joints, the feed step is the change of
    ``q_commanded[0]``. ``depth_commanded`` is the depth the command is planned for.
    The arm is checked against ``plant`` as by :class:`ScfabrikController`, the feed
    range included. The update is :class:`drake_snake.command.InsertionCommand`'s; the
    parameters are a :class:`drake_snake.command.InsertionParams` (or the scenario's
    :class:`ControllerParams` with no field of the solve set).
    """

    def __init__(
        self,
        arm: SnakeArm | SerialChain | None,
        pipe: Pipe,
        time_step: float,
        params: InsertionParams | ControllerParams | None = None,
        plant: MultibodyPlant | None = None,
        model_instance: ModelInstanceIndex | None = None,
        pipe_geometry_ids: Iterable[GeometryId] = (),
        depth_initial: float = 0.0,
        scene_graph: SceneGraph | None = None,
        mode: str = "position",
        roll: float = 0.0,
    ) -> None:
        super().__init__()
        self._command: InsertionCommand
        arm = resolve_arm(arm, plant, model_instance, scene_graph)
        if not arm.has_feed:
            raise ValueError("arm must have a base feed (feed_range); see ScfabrikController")
        self._arm, self._pipe = arm, pipe
        self._command = command = InsertionCommand(arm, pipe, params, time_step, mode, roll)
        self._pipe_length = float(pipe.length)
        if plant is not None:
            assert model_instance is not None
            check_against_plant(arm, plant, model_instance)
        d0 = self._checked_depth("depth_initial", depth_initial)
        f0, q0, status0, _ = command.plan(d0)
        if status0 is not Status.CONVERGED:
            raise ValueError(f"depth_initial {d0:.6g} m has no clear plan (status {status0.name})")
        nx = arm.nq + 1
        self._x_initial = np.concatenate([[f0], q0])
        self._depth_port = self.DeclareVectorInputPort("depth_desired", 1)
        self._state_port = self.DeclareVectorInputPort("state", 2 * nx)
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        # group 2: the depth the command is planned for
        self._x_index, self._status_index, self._d_index, self._v_index = self._declare_command(
            self._x_initial, [d0], plant, model_instance, pipe_geometry_ids
        )
        self._d_out = self.DeclareStateOutputPort("depth_commanded", self._d_index)

    # ------------------------------------------------------------------ accessors
    @property
    def max_feed_step(self) -> float:
        """The largest feed change of the command per update: max_feed_speed * time_step (m)."""
        return self._command.max_feed_step

    @property
    def x_initial(self) -> np.ndarray:
        """The plan [feed, q] of ``depth_initial`` (where the command starts)."""
        return self._x_initial.copy()

    @property
    def mode(self) -> str:
        """What the tool holds at each depth: "position", "pointing" or "pose"."""
        return self._command.mode

    @property
    def roll(self) -> float:
        """The tool's roll about the tangent (rad, pose mode) from the roll reference."""
        return self._command.roll

    def get_depth_desired_input_port(self) -> Any:
        return self._depth_port

    def get_depth_commanded_output_port(self) -> Any:
        return self._d_out

    def GetDepth(self, context: Any) -> float:
        """The depth (m) the command in ``context`` is planned for."""
        return float(context.get_discrete_state(self._d_index).get_value()[0])

    def plan(self, depth: float) -> tuple[float, np.ndarray, Status, float]:
        """(feed, q, Status, clearance) of the follow-the-leader plan at ``depth`` (m), as
        :func:`drake_snake.insert` makes it in the controller's mode (kept for the last
        depths asked for)."""
        return self._command.plan(depth)

    def target(self, depth: float) -> np.ndarray:
        """The tool target X_BT (4x4, in B) at ``depth``: the centerline point, and in
        pointing and pose modes the tangent frame rolled by :attr:`roll`."""
        return self._command.target(depth)

    def _checked_depth(self, name: str, depth: Any) -> float:
        d = float(np.asarray(depth, dtype=float).reshape(-1)[0]) if np.size(depth) == 1 else None
        length = self._pipe_length
        if d is None or not math.isfinite(d) or not 0.0 <= d <= length:
            raise ValueError(f"{name} must be a depth in [0, {length:.6g}] m, got {depth!r}")
        return d

    # ------------------------------------------------------------------ ports
    def _measured(self, context: Any) -> tuple[np.ndarray | None, bool]:
        """(x = [feed; q] or None, valid): the measured x from ``state``."""
        if not self._state_port.HasValue(context):
            return None, True
        x = np.asarray(self._state_port.Eval(context), dtype=float)[: self._arm.nq + 1]
        if not np.all(np.isfinite(x)):
            return None, False
        return self._command.clip(x), True

    def _measured_clearances(self, context: Any) -> tuple[float, float]:
        pairs = self._pairs(context, self._pipe_ids)
        return (math.inf, math.inf) if pairs is None else _wall_and_other(pairs, self._pipe_ids)

    # ------------------------------------------------------------------ events
    def _query_environment(self, context: Any) -> None:
        self._measured_clearances(context)

    def _update(self, context: Any, discrete_state: Any) -> Any:
        state = context.get_discrete_state
        x_cmd = state(self._x_index).get_value().copy()
        d_cmd = float(state(self._d_index).get_value()[0])
        if not self._depth_port.HasValue(context):
            raise RuntimeError(
                "InsertionController: the required input port 'depth_desired' is not connected"
            )
        d_des = float(self._depth_port.Eval(context)[0])
        wall, other = self._measured_clearances(context)
        _, valid = self._measured(context)
        status = _measured_status(wall, other, 0, valid)
        u = self._command.update(x_cmd, d_cmd, d_des)
        discrete_state.get_mutable_vector(self._d_index).SetFromVector([u.depth])
        if u.solution_status is None:  # the depth was rejected: held
            return self._write(discrete_state, x_cmd, x_cmd, status)
        on_target = u.motion == ON_TARGET and u.depth == d_des
        status.converged = 1.0 if (on_target and u.solution_status is Status.CONVERGED) else 0.0
        status.iterations = 0.0
        status.position_error = u.position_error
        status.orientation_error = u.orientation_error
        status.solver_clearance = u.solution_clearance
        status.target_valid = 1.0
        status.status_code = STATUS_CODES.index(u.solution_status)
        status.motion = u.motion
        status.max_joint_step = float(np.max(np.abs(u.x[1:] - x_cmd[1:])))
        status.solution_position_error = u.solution_position_error
        status.solution_orientation_error = u.solution_orientation_error
        return self._write(discrete_state, u.x, x_cmd, status)
