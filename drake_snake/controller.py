"""ScfabrikController: SCFABRIK (paper §3, Alg. 4) as a discrete-update Drake LeafSystem.

Modelled on Drake's ``DifferentialInverseKinematicsIntegrator``: the commanded q lives
in discrete state, one periodic update at ``time_step`` solves the IK warm-started
from that state and moves the command towards the solution at a bounded joint
speed, and the outputs are the state itself, so no input feeds an output directly
and a loop through the plant and SceneGraph is no algebraic loop.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_snake.arm import SnakeArm
from drake_snake.chain import SerialChain
from drake_snake.environment import EnvironmentQuery
from drake_snake.pipe import Pipe
from drake_snake.scenario import ControllerParams
from drake_snake.scene import arm_geometry_ids, arm_link_of_geometry
from drake_snake.solvers import Obstacles, Solver, Status, orientation_error
from drake_snake.tracking import interpolate_pose, solver_step
from drake_snake.warmup import warm_up

__all__ = [
    "MOTION_CODES",
    "STATUS_FIELDS",
    "STATUS_SIZE",
    "ControllerParams",
    "InsertionController",
    "ScfabrikController",
    "configuration_clearance",
    "half_spaces",
    "rate_limited_step",
    "status_as_dict",
]

#: Layout of the ``status`` output (discrete state group 1), one entry per index:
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
STATUS_INDEX = {name: i for i, name in enumerate(STATUS_FIELDS)}
#: ``status_code`` values, in order.
STATUS_CODES = (Status.CONVERGED, Status.MAX_ITERATIONS, Status.UNREACHABLE, Status.OBSTRUCTED)
#: ``motion`` values, in order.
MOTION_CODES = ("on_target", "moving", "held")
ON_TARGET, MOVING, HELD = range(3)
#: How often a blocked straight step is retried towards a nearer intermediate target.
PATH_BISECTIONS = 3
#: A target whose entries (position in m, rotation matrix entries) all lie within this
#: of the last solved target's is that target: a trajectory held after a knot differs
#: from its value at the knot by round-off only, and is not solved again.
SAME_TARGET_TOLERANCE = 1e-12


def status_as_dict(status):
    """The ``status`` vector as {field: value} (see :data:`STATUS_FIELDS`)."""
    v = np.asarray(status, dtype=float).reshape(-1)
    if v.shape != (STATUS_SIZE,):
        raise ValueError(f"status must have {STATUS_SIZE} entries, got {v.shape}")
    return {name: float(v[i]) for i, name in enumerate(STATUS_FIELDS)}


def _initial_status():
    s = np.zeros(STATUS_SIZE)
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
        s[STATUS_INDEX[name]] = math.inf
    s[STATUS_INDEX["status_code"]] = -1.0
    s[STATUS_INDEX["motion"]] = HELD
    s[STATUS_INDEX["state_valid"]] = 1.0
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


def half_spaces(pairs, X_BW, link_of, skip=frozenset()):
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


def configuration_clearance(arm, q, pipe=None, obstacles=None):
    """Minimum clearance (m) of configuration q to the analytic ``pipe`` and the
    ``obstacles`` half-spaces (both in the base frame); +inf with neither."""
    if pipe is None and (obstacles is None or not len(obstacles)):
        return math.inf
    P = arm.joint_points(q)
    c = math.inf
    if pipe is not None:
        c = float(pipe.clearance_of_points(P, arm.link_radii)[1])
    if obstacles is not None and len(obstacles):
        c = min(c, float(np.min(obstacles.signed_distances(P, arm.link_radii))))
    return c


#: largest deviation of a target's rotation from orthonormal (and of its last row from
#: [0, 0, 0, 1]) that the controller solves for; the solver's own check uses the same
POSE_TOLERANCE = 1e-6


def _is_rigid_transform(X):
    """True when the 4x4 ``X`` is finite with an orthonormal, right-handed rotation and
    last row [0, 0, 0, 1], each within POSE_TOLERANCE."""
    if not np.all(np.isfinite(X)):
        return False
    R = X[:3, :3]
    return bool(
        np.max(np.abs(X[3] - (0.0, 0.0, 0.0, 1.0))) <= POSE_TOLERANCE
        and np.max(np.abs(R.T @ R - np.eye(3))) <= POSE_TOLERANCE
        and np.linalg.det(R) > 0.0
    )


def _step_towards(q_from, q_to, max_step):
    d = q_to - q_from
    m = float(np.max(np.abs(d))) if d.size else 0.0
    if m <= max_step:
        return q_to.copy(), True
    return q_from + d * (max_step / m), False


def rate_limited_step(arm, q_from, q_to, max_step, pipe=None, obstacles=None, margin=0.0):
    """One rate-limited move of the command from ``q_from`` towards ``q_to``.

    Returns (q, motion): ``q_to`` itself with motion ON_TARGET (0) when every joint is
    within ``max_step`` of it; otherwise the straight joint-space step of length
    ``max_step`` in the largest joint (MOVING, 1), provided that configuration keeps
    the clearance to ``pipe`` / ``obstacles`` at least ``min(margin, clearance of
    q_from)``; else ``q_from`` unchanged (HELD, 2). The caller retries towards nearer
    solutions (see :class:`ScfabrikController`).
    """
    q, reached = _step_towards(q_from, q_to, max_step)
    if reached:
        return q, ON_TARGET
    q = arm.clip(q)
    if pipe is None and (obstacles is None or not len(obstacles)):
        return q, MOVING
    need = min(margin, configuration_clearance(arm, q_from, pipe, obstacles))
    if configuration_clearance(arm, q, pipe, obstacles) >= need - 1e-12:
        return q, MOVING
    return q_from.copy(), HELD


def _check_params(params):
    if not isinstance(params, ControllerParams):
        raise ValueError(f"params must be a ControllerParams, got {type(params).__name__}")
    params.validate("params")


class _CommandSystem(LeafSystem):
    """What both controllers share: the discrete state (the command, the status, one
    group of the controller's own, the command's velocity), the outputs computed from
    it (``q_commanded``, ``desired_state`` and ``status``) and the two update events
    (``_initialize``, ``_update`` every ``_time_step``)."""

    # ------------------------------------------------------------------ accessors
    @property
    def arm(self) -> SnakeArm:
        return self._arm

    @property
    def pipe(self) -> Pipe | None:
        return self._pipe

    @property
    def params(self) -> ControllerParams:
        """A copy of the parameters (changing it changes nothing: build a new controller)."""
        return copy.deepcopy(self._params)

    @property
    def time_step(self) -> float:
        return self._time_step

    @property
    def max_joint_step(self) -> float:
        """The largest joint change of the command per update: max_joint_speed *
        time_step (rad)."""
        return self._max_step

    def get_state_input_port(self):
        return self._state_port

    def get_geometry_query_input_port(self):
        return self._query_port

    def get_q_commanded_output_port(self):
        return self._q_out

    def get_desired_state_output_port(self):
        return self._x_out

    def get_status_output_port(self):
        return self._status_out

    def GetPositions(self, context) -> np.ndarray:
        """The command held in ``context``: q (ScfabrikController) or [feed, q]
        (InsertionController)."""
        return context.get_discrete_state(self._command_index).get_value().copy()

    def GetVelocities(self, context) -> np.ndarray:
        """The command's velocity held in ``context`` (the same layout as
        :meth:`GetPositions`)."""
        return context.get_discrete_state(self._velocity_index).get_value().copy()

    def GetStatus(self, context) -> dict:
        """The status held in ``context`` as a dict (see :data:`STATUS_FIELDS`)."""
        return status_as_dict(context.get_discrete_state(self._status_index).get_value())

    # ------------------------------------------------------------------ declarations
    def _declare_command(self, x_initial, own):
        """Declare the state groups 0 (the command ``x_initial``), 1 (the status), 2
        (``own``), 3 (the velocity), the three outputs and the events; returns the four
        group indices."""
        n = len(x_initial)
        self._command_index = self.DeclareDiscreteState(BasicVector(x_initial))
        self._status_index = status_index = self.DeclareDiscreteState(
            BasicVector(_initial_status())
        )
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
        self._status_out = self.DeclareStateOutputPort("status", status_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._time_step, 0.0, self._update)
        # every kernel an update can reach, loaded now rather than inside an update
        # (once per process)
        warm_up()
        return self._command_index, status_index, own_index, self._velocity_index

    def _index_geometry(self, context):
        """At initialization, the SceneGraph query that every update makes, once: what
        it builds on first use (the geometries' index, a thousand wall pieces took
        0.15 s; the masks of the pieces asked about) is then built before the updates."""
        if self._arm_ids and self._query_port.HasValue(context):
            self._query_environment(context)

    @staticmethod
    def _resolve_arm(arm, plant, model_instance, scene_graph):
        """The SnakeArm given, or (for None) the one read from the plant's model
        instance; ValueError for a half-given plant or anything else."""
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

    @staticmethod
    def _check_against_plant(arm, plant, model_instance):
        """ValueError naming what differs between ``arm`` and the arm the plant's model
        instance holds (positions: nq, and the feed first for an arm on a base feed)."""
        from drake_snake.model import arm_differences

        n_plant = plant.num_positions(model_instance)
        n_arm = arm.nq + (1 if arm.has_feed else 0)
        if n_plant != n_arm:
            what = "the arm with its feed has nq + 1" if arm.has_feed else "the arm has nq"
            raise ValueError(
                f"the plant's model instance has {n_plant} positions, {what} = {n_arm}"
            )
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

    def _calc_desired_state(self, context, output):
        # evaluated at every plant step: [x - v (dt - since the last update); v]
        x = context.get_discrete_state(self._command_index).get_value()
        v = context.get_discrete_state(self._velocity_index).get_value()
        dt = self._time_step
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
    target (up to :data:`PATH_BISECTIONS` halvings); when no clear step is found the
    command is held. A target equal to the last one that the command already meets is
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
    ``status`` (see :data:`STATUS_FIELDS`). A target that is not a rigid transform
    (non-finite, or a rotation that is not orthonormal within :data:`POSE_TOLERANCE`, which
    pydrake's RotationMatrix accepts unchecked) holds the last q with v = 0 and sets
    ``target_valid`` to 0.

    The parameters are validated and copied at construction (:attr:`params` returns a
    copy); to change them, build a new controller.
    """

    def __init__(
        self,
        arm: SnakeArm | SerialChain | None,
        time_step: float,
        params: ControllerParams | None = None,
        plant: MultibodyPlant | None = None,
        model_instance: ModelInstanceIndex | None = None,
        pipe: Pipe | None = None,
        pipe_geometry_ids: Iterable[GeometryId] = (),
        q_initial: ArrayLike | None = None,
        scene_graph: SceneGraph | None = None,
    ) -> None:
        super().__init__()
        arm = self._resolve_arm(arm, plant, model_instance, scene_graph)
        if arm.has_feed:
            raise ValueError("arm has a base feed: drive it by depths with InsertionController")
        if params is None:
            params = ControllerParams()
        _check_params(params)
        params = copy.deepcopy(params)
        if isinstance(time_step, bool) or not isinstance(time_step, (int, float, np.floating)):
            raise ValueError(f"time_step must be a number, got {time_step!r}")
        if not math.isfinite(time_step) or time_step <= 0.0:
            raise ValueError(f"time_step must be positive and finite, got {time_step!r}")
        self._arm = arm
        self._time_step = float(time_step)
        self._params = params
        self._max_step = params.max_joint_speed * self._time_step
        self._pipe = pipe
        nq = arm.nq
        self._arm_ids: frozenset[GeometryId] = frozenset()
        self._link_of = {}
        if plant is not None:
            self._check_against_plant(arm, plant, model_instance)
            self._arm_ids = frozenset(arm_geometry_ids(plant, model_instance))
            # a witness pair binds the link it was measured for (Obstacles.links)
            self._link_of = arm_link_of_geometry(plant, model_instance, arm)
        self._pipe_ids = frozenset(pipe_geometry_ids)
        # the wall pieces are measured even where their contact with the arm is filtered
        self._query = EnvironmentQuery(self._arm_ids, query_only=self._pipe_ids)
        if q_initial is None:
            q_initial = np.zeros(nq)
        q_initial = self._checked_q("q_initial", q_initial)
        self._solver_pipe = pipe if params.use_pipe else None
        # built (and validated) once; every update solves with it
        self._solver = Solver(
            arm,
            mode=params.mode,
            method=params.method,
            pipe=self._solver_pipe,
            tol_position=params.tol_position,
            tol_orientation=params.tol_orientation,
            clearance_margin=params.clearance_margin,
            max_iterations=params.max_iterations,
        )
        self._X_BW = np.linalg.inv(arm.X_WB)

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
            self._declare_command(q_initial, np.eye(4)[:3].reshape(-1))
        )

    # ------------------------------------------------------------------ accessors
    def get_X_WT_desired_input_port(self):
        return self._X_port

    def get_q_measured_input_port(self):
        return self._q_measured_port

    def SetPositions(self, context, q):
        """Set the commanded q held in ``context`` (the warm start of the next update)."""
        q = self._checked_q("q", q)
        context.get_mutable_discrete_state(self._q_index).SetFromVector(q)

    # ------------------------------------------------------------------ internals
    def _checked_q(self, name, q):
        q = self._arm.check_q(q, name)
        if not self._arm.within_limits(q, tol=1e-9):
            raise ValueError(f"{name} is outside the arm's joint limits")
        return self._arm.clip(q)

    def desired_positions(self, context):
        """The ramp that ``desired_state`` follows: the last update's command at the
        next update, reached at the commanded velocity from the one before."""
        q = context.get_discrete_state(self._q_index).get_value()
        v = context.get_discrete_state(self._v_index).get_value()
        dt = self._time_step
        t = context.get_time()
        since = t - math.floor(t / dt + 1e-9) * dt  # time since the last update
        return q - v * (dt - min(max(since, 0.0), dt))

    def _measured_q(self, context):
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

    def _initialize(self, context, discrete_state):
        q, _ = self._measured_q(context)
        if q is not None:
            discrete_state.get_mutable_vector(self._q_index).SetFromVector(q)
        self._index_geometry(context)
        return EventStatus.Succeeded()

    def _query_environment(self, context):
        self._environment(context)

    def _environment(self, context):
        """Obstacle half-spaces (base frame) and the measured minimum clearances
        (pipe wall, everything else)."""
        if not self._query_port.HasValue(context):
            return None, (math.inf, math.inf)
        if not self._arm_ids:
            raise ValueError(
                "geometry_query is connected but the ScfabrikController was built without "
                "plant and model_instance, so it cannot tell the arm's geometries apart"
            )
        query_object = self._query_port.Eval(context)
        # with the analytic pipe in the solver the wall pieces only count for clearance
        skip = self._pipe_ids if self._solver_pipe is not None else frozenset()
        # of the pieces that only count for the clearance, only the nearest are asked about
        pairs = self._query.pairs(
            query_object, self._params.influence_distance, distance_only=skip, nearest_only=True
        )
        ids = self._pipe_ids
        wall = min((e.distance for e in pairs if e.other_id in ids), default=math.inf)
        other = min((e.distance for e in pairs if e.other_id not in ids), default=math.inf)
        clearances = (wall, other)
        return half_spaces(pairs, self._X_BW, self._link_of, skip), clearances

    def _solve(self, X_BT, q0, obstacles):
        """One step of Alg. 4 from q0, from the pose q0 reaches, with the controller's
        Solver (:func:`drake_snake.tracking.solver_step`)."""
        return solver_step(self._solver, X_BT, q0, self._arm.fk(q0), obstacles)[0]

    def _errors(self, q, X_BT):
        X = self._arm.fk(q)
        mode = self._params.mode
        pos = float(np.linalg.norm(X[:3, 3] - X_BT[:3, 3]))
        return pos, orientation_error(mode, X[:3, :3], X_BT[:3, :3])

    def _move(self, q_cmd, q_sol, X_BT, obstacles):
        """The rate-limited command towards q_sol; when the straight step is not clear,
        towards the solutions for targets nearer the commanded tool pose."""
        p = self._params
        q, motion = rate_limited_step(
            self._arm,
            q_cmd,
            q_sol,
            self._max_step,
            self._solver_pipe,
            obstacles,
            p.clearance_margin,
        )
        if motion != HELD:
            return q, motion
        X_cmd = self._arm.fk(q_cmd)
        s = 1.0
        for _ in range(PATH_BISECTIONS):
            s *= 0.5
            res = self._solve(interpolate_pose(X_cmd, X_BT, s), q_cmd, obstacles)
            q, m = rate_limited_step(
                self._arm,
                q_cmd,
                res.q,
                self._max_step,
                self._solver_pipe,
                obstacles,
                p.clearance_margin,
            )
            if m != HELD:
                return q, MOVING
        return q_cmd.copy(), HELD

    def _update(self, context, discrete_state):
        state = context.get_discrete_state
        q_cmd = state(self._q_index).get_value().copy()
        last = state(self._status_index).get_value()
        if not self._X_port.HasValue(context):
            raise RuntimeError(
                "ScfabrikController: the required input port 'X_WT_desired' is not connected"
            )
        X_WT = self._X_port.Eval(context).GetAsMatrix4()
        obstacles, (wall, other) = self._environment(context)
        status = _INITIAL_STATUS.copy()
        status[STATUS_INDEX["min_clearance"]] = min(wall, other)
        status[STATUS_INDEX["min_wall_clearance"]] = wall
        status[STATUS_INDEX["min_obstacle_clearance"]] = other
        status[STATUS_INDEX["num_obstacle_constraints"]] = (
            0 if obstacles is None else len(obstacles)
        )
        q_measured, valid = self._measured_q(context)
        status[STATUS_INDEX["state_valid"]] = 1.0 if valid else 0.0
        q0 = q_cmd
        if self._params.use_q_measured and q_measured is not None:
            q0 = q_measured
        out_q = discrete_state.get_mutable_vector(self._q_index)
        out_v = discrete_state.get_mutable_vector(self._v_index)
        out_status = discrete_state.get_mutable_vector(self._status_index)
        with np.errstate(over="ignore", invalid="ignore"):  # a huge target overflows in B
            X_BT = self._X_BW @ X_WT
        if not _is_rigid_transform(X_BT):
            # hold the last good q; status says why nothing moved
            out_q.SetFromVector(q_cmd)
            out_v.SetFromVector(np.zeros_like(q_cmd))
            out_status.SetFromVector(status)
            return EventStatus.Succeeded()
        X_last = state(self._target_index).get_value()
        unchanged = (
            obstacles is None
            and q0 is q_cmd
            and last[STATUS_INDEX["converged"]] == 1.0
            and last[STATUS_INDEX["num_obstacle_constraints"]] == 0.0
            and float(np.max(np.abs(X_last - X_BT[:3].reshape(-1)))) <= SAME_TARGET_TOLERANCE
        )
        if unchanged:
            # the command already meets this very target: nothing to solve or move
            status[_CARRIED] = last[_CARRIED]
            status[STATUS_INDEX["iterations"]] = 0.0
            status[STATUS_INDEX["max_joint_step"]] = 0.0
            out_q.SetFromVector(q_cmd)
            out_v.SetFromVector(np.zeros_like(q_cmd))
            out_status.SetFromVector(status)
            return EventStatus.Succeeded()
        res = self._solve(X_BT, q0, obstacles)
        q_next, motion = self._move(q_cmd, res.q, X_BT, obstacles)
        discrete_state.get_mutable_vector(self._target_index).SetFromVector(X_BT[:3].reshape(-1))
        on_target = motion == ON_TARGET
        # both measured against this target by FK (a tracking step's fallback may
        # return its best sub-step, whose own errors are against an intermediate pose)
        pos, ori = self._errors(q_next, X_BT)
        sol_pos, sol_ori = (pos, ori) if on_target else self._errors(res.q, X_BT)
        status[STATUS_INDEX["converged"]] = 1.0 if (on_target and res.success) else 0.0
        status[STATUS_INDEX["iterations"]] = res.iterations
        status[STATUS_INDEX["position_error"]] = pos
        status[STATUS_INDEX["orientation_error"]] = ori
        status[STATUS_INDEX["solver_clearance"]] = res.clearance
        status[STATUS_INDEX["target_valid"]] = 1.0
        status[STATUS_INDEX["status_code"]] = STATUS_CODES.index(res.status)
        status[STATUS_INDEX["motion"]] = motion
        status[STATUS_INDEX["max_joint_step"]] = float(np.max(np.abs(q_next - q_cmd)))
        status[STATUS_INDEX["solution_position_error"]] = sol_pos
        status[STATUS_INDEX["solution_orientation_error"]] = sol_ori
        out_q.SetFromVector(q_next)
        out_v.SetFromVector((q_next - q_cmd) / self._time_step)
        out_status.SetFromVector(status)
        return EventStatus.Succeeded()


#: How often a rate-limited depth step is shrunk before the command is moved straight
#: towards the plan instead (see :class:`InsertionController`).
DEPTH_BISECTIONS = 6
#: how many depths' plans an InsertionController keeps
PLANS_KEPT = 16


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
    range included.
    """

    def __init__(
        self,
        arm,
        pipe,
        time_step,
        params=None,
        plant=None,
        model_instance=None,
        pipe_geometry_ids=(),
        depth_initial=0.0,
        scene_graph=None,
        mode="position",
        roll=0.0,
    ):
        super().__init__()
        from drake_snake.insertion import MODES as INSERTION_MODES
        from drake_snake.insertion import DepthPlanner
        from drake_snake.pipe import Pipe

        arm = self._resolve_arm(arm, plant, model_instance, scene_graph)
        if not arm.has_feed:
            raise ValueError("arm must have a base feed (feed_range); see ScfabrikController")
        if not isinstance(pipe, Pipe):
            raise ValueError(f"pipe must be a Pipe, got {type(pipe).__name__}")
        if params is None:
            params = ControllerParams()
        _check_params(params)
        params = copy.deepcopy(params)
        if isinstance(time_step, bool) or not isinstance(time_step, (int, float, np.floating)):
            raise ValueError(f"time_step must be a number, got {time_step!r}")
        if not math.isfinite(time_step) or time_step <= 0.0:
            raise ValueError(f"time_step must be positive and finite, got {time_step!r}")
        self._arm = arm
        self._pipe = pipe
        self._params = params
        self._time_step = float(time_step)
        self._max_step = params.max_joint_speed * self._time_step
        self._max_feed_step = params.max_feed_speed * self._time_step
        if mode not in INSERTION_MODES:
            raise ValueError(f"mode must be one of {INSERTION_MODES}, got {mode!r}")
        if isinstance(roll, bool) or not isinstance(roll, (int, float, np.floating)):
            raise ValueError(f"roll must be a number (rad), got {roll!r}")
        if not math.isfinite(roll):
            raise ValueError(f"roll must be finite, got {roll!r}")
        if roll != 0.0 and mode != "pose":
            raise ValueError(f"roll is only used in pose mode, got mode {mode!r}")
        self._mode = mode
        self._roll = float(roll)
        lo, hi = arm.feed_range
        if lo > min(hi, float(pipe.entry_point[0])):
            raise ValueError(
                f"the arm's feed_range {arm.feed_range} keeps the base past the pipe's mouth"
            )
        # the plan of one depth, validated and packed once (the swept path built once)
        self._planner = DepthPlanner(arm, pipe, mode, params.clearance_margin)
        self._path = self._planner.path
        # the base may come up to the mouth's plane, not through it
        self._feed_lo, self._feed_hi = self._planner.feed_lo, self._planner.feed_hi
        #: the plans of the last depths asked for (an update asks for a few, and a held
        #: depth is asked for again at every update)
        self._plans = {}
        self._arm_ids = frozenset()
        if plant is not None:
            self._check_against_plant(arm, plant, model_instance)
            self._arm_ids = frozenset(arm_geometry_ids(plant, model_instance))
        self._pipe_ids = frozenset(pipe_geometry_ids)
        self._query = EnvironmentQuery(self._arm_ids, query_only=self._pipe_ids)
        d0 = self._checked_depth("depth_initial", depth_initial)
        f0, q0, status0, _ = self.plan(d0)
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
            self._x_initial, [d0]
        )
        self._d_out = self.DeclareStateOutputPort("depth_commanded", self._d_index)

    # ------------------------------------------------------------------ accessors
    @property
    def max_feed_step(self):
        """The largest feed change of the command per update: max_feed_speed * time_step (m)."""
        return self._max_feed_step

    @property
    def x_initial(self):
        """The plan [feed, q] of ``depth_initial`` (where the command starts)."""
        return self._x_initial.copy()

    def get_depth_desired_input_port(self):
        return self._depth_port

    def get_depth_commanded_output_port(self):
        return self._d_out

    def GetDepth(self, context):
        """The depth (m) the command in ``context`` is planned for."""
        return float(context.get_discrete_state(self._d_index).get_value()[0])

    # ------------------------------------------------------------------ planning
    def _checked_depth(self, name, depth):
        d = float(np.asarray(depth, dtype=float).reshape(-1)[0]) if np.size(depth) == 1 else None
        if d is None or not math.isfinite(d) or not 0.0 <= d <= self._pipe.length:
            raise ValueError(
                f"{name} must be a depth in [0, {self._pipe.length:.6g}] m, got {depth!r}"
            )
        return d

    @property
    def mode(self):
        """What the tool holds at each depth: "position", "pointing" or "pose"."""
        return self._mode

    @property
    def roll(self):
        """The tool's roll about the tangent (rad, pose mode) from the roll reference."""
        return self._roll

    def plan(self, depth):
        """(feed, q, Status, clearance) of the follow-the-leader plan at ``depth`` (m), as
        :func:`drake_snake.insert` makes it in the controller's mode (kept for the last
        depths asked for)."""
        hit = self._plans.get(depth)
        if hit is None:
            p = self._planner.plan(depth, self._roll)
            if len(self._plans) >= PLANS_KEPT:
                self._plans.clear()
            hit = self._plans[depth] = (p.feed, p.q, p.status, p.c, p.X_t)
        return hit[0], hit[1].copy(), hit[2], hit[3]

    def target(self, depth):
        """The tool target X_BT (4x4, in B) at ``depth``: the centerline point, and in
        pointing and pose modes the tangent frame rolled by :attr:`roll`."""
        if self._mode == "position":
            X = np.eye(4)
            X[:3, 3] = self._path.point_at(depth)[0]
            return X
        return self._path.frame(depth, self._roll)

    def _clearance(self, x):
        return self._planner.clearance(x[1:], x[0])

    def _rate_ratio(self, x_from, x_to):
        """How many times the step x_from -> x_to exceeds the rate limits (<= 1: within)."""
        return max(
            abs(x_to[0] - x_from[0]) / self._max_feed_step,
            float(np.max(np.abs(x_to[1:] - x_from[1:]))) / self._max_step,
        )

    def _straight_step(self, x_from, x_to):
        """The straight step from x_from towards x_to at the rate limits (feed and
        joints), clipped to the limits; (x, motion) with HELD when it is not clear."""
        d = x_to - x_from
        scale = max(abs(d[0]) / self._max_feed_step, float(np.max(np.abs(d[1:]))) / self._max_step)
        if scale <= 1.0:
            x = x_to.copy()
        else:
            x = x_from + d / scale
        x[0] = min(max(x[0], self._feed_lo), self._feed_hi)
        x[1:] = self._arm.clip(x[1:])
        need = min(self._params.clearance_margin, self._clearance(x_from))
        if self._clearance(x) >= need - 1e-12:
            return x, (ON_TARGET if scale <= 1.0 else MOVING)
        return x_from.copy(), HELD

    # ------------------------------------------------------------------ events
    def _measured_x(self, context):
        if not self._state_port.HasValue(context):
            return None, True
        x = np.asarray(self._state_port.Eval(context), dtype=float)[: self._arm.nq + 1]
        if not np.all(np.isfinite(x)):
            return None, False
        x = x.copy()
        x[0] = min(max(x[0], self._feed_lo), self._feed_hi)
        x[1:] = self._arm.clip(x[1:])
        return x, True

    def _initialize(self, context, discrete_state):
        x, _ = self._measured_x(context)
        if x is not None:
            discrete_state.get_mutable_vector(self._x_index).SetFromVector(x)
        self._index_geometry(context)
        return EventStatus.Succeeded()

    def _query_environment(self, context):
        self._measured_clearances(context)

    def _measured_clearances(self, context):
        if not self._query_port.HasValue(context):
            return math.inf, math.inf
        if not self._arm_ids:
            raise ValueError(
                "geometry_query is connected but the InsertionController was built without "
                "plant and model_instance, so it cannot tell the arm's geometries apart"
            )
        pairs = self._query.pairs(
            self._query_port.Eval(context),
            self._params.influence_distance,
            distance_only=self._pipe_ids,
            nearest_only=True,
        )
        ids = self._pipe_ids
        wall = min((e.distance for e in pairs if e.other_id in ids), default=math.inf)
        other = min((e.distance for e in pairs if e.other_id not in ids), default=math.inf)
        return wall, other

    def _update(self, context, discrete_state):
        state = context.get_discrete_state
        x_cmd = state(self._x_index).get_value().copy()
        d_cmd = float(state(self._d_index).get_value()[0])
        if not self._depth_port.HasValue(context):
            raise RuntimeError(
                "InsertionController: the required input port 'depth_desired' is not connected"
            )
        d_des = float(self._depth_port.Eval(context)[0])
        wall, other = self._measured_clearances(context)
        status = _initial_status()
        status[STATUS_INDEX["min_clearance"]] = min(wall, other)
        status[STATUS_INDEX["min_wall_clearance"]] = wall
        status[STATUS_INDEX["min_obstacle_clearance"]] = other
        status[STATUS_INDEX["num_obstacle_constraints"]] = 0.0
        _, valid = self._measured_x(context)
        status[STATUS_INDEX["state_valid"]] = 1.0 if valid else 0.0
        out_x = discrete_state.get_mutable_vector(self._x_index)
        out_v = discrete_state.get_mutable_vector(self._v_index)
        out_d = discrete_state.get_mutable_vector(self._d_index)
        out_status = discrete_state.get_mutable_vector(self._status_index)
        if not (math.isfinite(d_des) and 0.0 <= d_des <= self._pipe.length):
            out_x.SetFromVector(x_cmd)
            out_v.SetFromVector(np.zeros_like(x_cmd))
            out_d.SetFromVector([d_cmd])
            out_status.SetFromVector(status)
            return EventStatus.Succeeded()
        # the depth moves at most as far as the feed may (the feed follows the depth)
        step = min(max(d_des - d_cmd, -self._max_feed_step), self._max_feed_step)
        x_next, d_next, motion = None, d_cmd, HELD
        nearest = None  # the clear plan of the smallest depth step tried
        for _ in range(DEPTH_BISECTIONS + 1):
            f, q, st, _ = self.plan(d_cmd + step)
            x_try = np.concatenate([[f], q])
            ratio = self._rate_ratio(x_cmd, x_try)
            if st is Status.CONVERGED and ratio <= 1.0 + 1e-9:
                x_next, d_next = x_try, d_cmd + step
                motion = ON_TARGET if d_next == d_des else MOVING
                break
            if step == 0.0:
                break  # the command is off the plan of its own depth
            if st is Status.CONVERGED:
                nearest = (x_try, d_cmd + step)
            # the plan moves about linearly with a small depth step: shrink it by the
            # ratio it overshoots the rate limits by (at least halve when not clear)
            step *= 0.5 if st is not Status.CONVERGED else min(0.95, 0.98 / ratio)
        if x_next is None:
            f, q, st, _ = self.plan(d_cmd)
            x_plan = np.concatenate([[f], q])
            if nearest is not None and np.max(np.abs(x_plan - x_cmd)) <= 1e-12:
                # on the plan of its depth, the next plan a little farther than a step
                # away (the distal modules' answer is continuous in the depth only to
                # the solver's tolerance): straight towards it at the rate limits, its
                # depth once reached
                x_next, m = self._straight_step(x_cmd, nearest[0])
                if m == ON_TARGET:
                    d_next = nearest[1]
                    m = ON_TARGET if d_next == d_des else MOVING
                motion = m
            else:
                # off the follow-the-leader family: straight towards the plan at d_cmd
                x_next, m = self._straight_step(x_cmd, x_plan)
                motion = MOVING if m != HELD else HELD
        f_sol, q_sol, st_sol, c_sol = self.plan(d_des)
        X_t = self.target(d_des)
        X_cmd = self._arm.fk(x_next[1:], x_next[0])
        X_sol = self._arm.fk(q_sol, f_sol)
        pos = float(np.linalg.norm(X_cmd[:3, 3] - X_t[:3, 3]))
        sol_pos = float(np.linalg.norm(X_sol[:3, 3] - X_t[:3, 3]))
        ori = orientation_error(self._mode, X_cmd[:3, :3], X_t[:3, :3])
        sol_ori = orientation_error(self._mode, X_sol[:3, :3], X_t[:3, :3])
        on_target = motion == ON_TARGET and d_next == d_des
        status[STATUS_INDEX["converged"]] = (
            1.0 if (on_target and st_sol is Status.CONVERGED) else 0.0
        )
        status[STATUS_INDEX["iterations"]] = 0.0
        status[STATUS_INDEX["position_error"]] = pos
        status[STATUS_INDEX["orientation_error"]] = ori
        status[STATUS_INDEX["solver_clearance"]] = c_sol
        status[STATUS_INDEX["target_valid"]] = 1.0
        status[STATUS_INDEX["status_code"]] = STATUS_CODES.index(st_sol)
        status[STATUS_INDEX["motion"]] = motion
        status[STATUS_INDEX["max_joint_step"]] = float(np.max(np.abs(x_next[1:] - x_cmd[1:])))
        status[STATUS_INDEX["solution_position_error"]] = sol_pos
        status[STATUS_INDEX["solution_orientation_error"]] = sol_ori
        out_x.SetFromVector(x_next)
        out_v.SetFromVector((x_next - x_cmd) / self._time_step)
        out_d.SetFromVector([d_next])
        out_status.SetFromVector(status)
        return EventStatus.Succeeded()
