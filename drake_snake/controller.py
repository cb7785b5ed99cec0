"""ScfabrikController: SCFABRIK (paper §3, Alg. 4) as a discrete-update Drake LeafSystem.

Modelled on Drake's ``DifferentialInverseKinematicsIntegrator`` (DESIGN.md §3): q lives
in discrete state, one periodic update at ``time_step`` solves the IK warm-started
from that state, and the outputs are the state itself, so no input feeds an output
directly and a loop through the plant and SceneGraph is no algebraic loop.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_snake.arm import SnakeArm
from drake_snake.scenario import ControllerParams
from drake_snake.scene import arm_geometry_ids, arm_link_of_geometry, environment_pairs
from drake_snake.solvers import METHODS, MODES, Obstacles, Status
from drake_snake.tracking import tracking_step

__all__ = [
    "STATUS_FIELDS",
    "STATUS_SIZE",
    "ControllerParams",
    "ScfabrikController",
    "half_spaces",
    "status_as_dict",
]

#: Layout of the ``status`` output (discrete state group 1), one entry per index:
#:
#: - ``converged``: 1 when the last solve met both tolerances (and the clearance), else 0
#: - ``iterations``: solver iterations of the last update
#: - ``position_error``: m, measured by FK of the commanded q against the target
#: - ``orientation_error``: rad, likewise (its meaning depends on the mode)
#: - ``min_clearance``: m, the minimum signed distance SceneGraph reports between the
#:   arm and any environment geometry within ``influence_distance``; +inf when none is
#:   that close or ``geometry_query`` is not connected
#: - ``min_wall_clearance``, ``min_obstacle_clearance``: the same minimum split between
#:   the pipe wall pieces (``pipe_geometry_ids``) and every other geometry
#: - ``solver_clearance``: m, the clearance the solver measured on its own model
#:   (analytic pipe and the obstacle half-spaces); +inf when it had neither
#: - ``target_valid``: 0 when the last target was not finite (q was held), else 1
#: - ``status_code``: index of the solver's Status in :data:`STATUS_CODES` (-1 when
#:   the target was rejected)
#: - ``num_obstacle_constraints``: half-spaces handed to the solver by the last update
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
)
STATUS_SIZE = len(STATUS_FIELDS)
STATUS_INDEX = {name: i for i, name in enumerate(STATUS_FIELDS)}
#: ``status_code`` values, in order.
STATUS_CODES = (Status.CONVERGED, Status.MAX_ITERATIONS, Status.UNREACHABLE, Status.OBSTRUCTED)


def status_as_dict(status):
    """The ``status`` vector as {field: value} (see :data:`STATUS_FIELDS`)."""
    v = np.asarray(status, dtype=float).reshape(-1)
    if v.shape != (STATUS_SIZE,):
        raise ValueError(f"status must have {STATUS_SIZE} entries, got {v.shape}")
    return {name: float(v[i]) for i, name in enumerate(STATUS_FIELDS)}


def _initial_status():
    s = np.zeros(STATUS_SIZE)
    s[STATUS_INDEX["position_error"]] = math.inf
    s[STATUS_INDEX["orientation_error"]] = math.inf
    s[STATUS_INDEX["min_clearance"]] = math.inf
    s[STATUS_INDEX["min_wall_clearance"]] = math.inf
    s[STATUS_INDEX["min_obstacle_clearance"]] = math.inf
    s[STATUS_INDEX["solver_clearance"]] = math.inf
    s[STATUS_INDEX["status_code"]] = -1.0
    return s


def half_spaces(pairs, X_BW, link_of, skip=frozenset()):
    """SceneGraph pairs (:class:`drake_snake.scene.EnvironmentPair`) as base-frame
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


def _check_params(params, arm):
    if not isinstance(params, ControllerParams):
        raise ValueError(f"params must be a ControllerParams, got {type(params).__name__}")
    if params.method not in METHODS:
        raise ValueError(f"params.method must be one of {sorted(METHODS)}, got {params.method!r}")
    if params.mode not in MODES:
        raise ValueError(f"params.mode must be one of {MODES}, got {params.mode!r}")
    for name in ("tol_position", "tol_orientation", "influence_distance"):
        value = getattr(params, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
            raise ValueError(f"params.{name} must be a positive finite number, got {value!r}")
    m = params.clearance_margin
    if not isinstance(m, (int, float)) or not math.isfinite(m) or m < 0.0:
        raise ValueError(f"params.clearance_margin must be finite and >= 0, got {m!r}")
    it = params.max_iterations
    if isinstance(it, bool) or not isinstance(it, int) or it < 1:
        raise ValueError(f"params.max_iterations must be a positive integer, got {it!r}")


class ScfabrikController(LeafSystem):
    """Solves the arm's IK for a tool target every ``time_step`` seconds (paper Alg. 4).

    .. pydrake_system::

        name: ScfabrikController
        input_ports:
        - X_WT_desired
        - q_measured (optional)
        - geometry_query (optional)
        output_ports:
        - q_commanded
        - desired_state
        - status

    ``X_WT_desired`` is an abstract RigidTransform, the tool target in world; it is
    expressed in the arm's base frame with ``arm.X_WB`` before solving. ``q_measured``
    (nq) seeds q at initialization when connected, and warm-starts every solve when
    ``params.use_q_measured`` (off by default: measured-q feedback on a redundant arm
    can oscillate, drake#9773). ``geometry_query`` (a QueryObject from SceneGraph)
    needs ``plant`` and ``model_instance`` to tell the arm's geometries from the rest;
    each update turns the pairs within ``params.influence_distance`` into half-space
    constraints (:class:`drake_snake.Obstacles`) and reports the minimum signed
    distance in ``status``. Pairs with ``pipe_geometry_ids`` (the pipe wall pieces of
    :mod:`drake_snake.scene`) are left out of the constraints whenever the analytic
    ``pipe`` is handed to the solver, which models the bore exactly; they still count
    for the measured clearance.

    Discrete state: q (group 0), the status (group 1) and the base-frame target of
    the last update (group 2), all written by the one periodic update. The first
    update, and the first after a rejected target, solves freely from q; every later
    one is a tracking step from the last target (Alg. 4, see :meth:`_solve`).

    Outputs (all from state, no direct feedthrough): ``q_commanded`` (nq),
    ``desired_state`` = [q; 0] (2 nq, for a plant's PD desired-state port) and
    ``status`` (see :data:`STATUS_FIELDS`). A non-finite target keeps the last q and
    sets ``target_valid`` to 0.
    """

    def __init__(
        self,
        arm,
        time_step,
        params=None,
        plant=None,
        model_instance=None,
        pipe=None,
        pipe_geometry_ids=(),
        q_initial=None,
    ):
        super().__init__()
        if not isinstance(arm, SnakeArm):
            raise ValueError(f"arm must be a SnakeArm, got {type(arm).__name__}")
        if params is None:
            params = ControllerParams()
        _check_params(params, arm)
        if isinstance(time_step, bool) or not isinstance(time_step, (int, float, np.floating)):
            raise ValueError(f"time_step must be a number, got {time_step!r}")
        if not math.isfinite(time_step) or time_step <= 0.0:
            raise ValueError(f"time_step must be positive and finite, got {time_step!r}")
        if (plant is None) != (model_instance is None):
            raise ValueError("plant and model_instance must be given together")
        self._arm = arm
        self._time_step = float(time_step)
        self._params = params
        self._pipe = pipe
        nq = arm.nq
        self._arm_ids = frozenset()
        self._link_of = {}
        if plant is not None:
            n_plant = plant.num_positions(model_instance)
            if n_plant != nq:
                raise ValueError(
                    f"the plant's model instance has {n_plant} positions, the arm has nq = {nq}"
                )
            self._arm_ids = frozenset(arm_geometry_ids(plant, model_instance))
            # a witness pair binds the link it was measured for (Obstacles.links)
            self._link_of = arm_link_of_geometry(plant, model_instance, arm)
        self._pipe_ids = frozenset(pipe_geometry_ids)
        if q_initial is None:
            q_initial = np.zeros(nq)
        q_initial = self._checked_q("q_initial", q_initial)
        self._solver_pipe = pipe if params.use_pipe else None
        self._X_BW = np.linalg.inv(arm.X_WB)

        self._X_port = self.DeclareAbstractInputPort(
            "X_WT_desired", AbstractValue.Make(RigidTransform())
        )
        self._q_measured_port = self.DeclareVectorInputPort("q_measured", nq)
        self._query_port = self.DeclareAbstractInputPort(
            "geometry_query", AbstractValue.Make(QueryObject())
        )
        self._q_index = self.DeclareDiscreteState(BasicVector(q_initial))
        self._status_index = self.DeclareDiscreteState(BasicVector(_initial_status()))
        # the base-frame target of the last solved update: where a tracking step starts
        self._target_index = self.DeclareDiscreteState(BasicVector(np.eye(4)[:3].reshape(-1)))
        self._q_out = self.DeclareStateOutputPort("q_commanded", self._q_index)
        # [q; 0]: the plant's PD holds q with zero desired velocity; the output depends on
        # the discrete state only, declared through its ticket so it is no feedthrough
        self._x_out = self.DeclareVectorOutputPort(
            "desired_state",
            2 * nq,
            self._calc_desired_state,
            prerequisites_of_calc={self.discrete_state_ticket(self._q_index)},
        )
        self._status_out = self.DeclareStateOutputPort("status", self._status_index)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._time_step, 0.0, self._update)

    # ------------------------------------------------------------------ accessors
    @property
    def arm(self):
        return self._arm

    @property
    def params(self):
        return self._params

    @property
    def time_step(self):
        return self._time_step

    @property
    def pipe(self):
        return self._pipe

    def get_X_WT_desired_input_port(self):
        return self._X_port

    def get_q_measured_input_port(self):
        return self._q_measured_port

    def get_geometry_query_input_port(self):
        return self._query_port

    def get_q_commanded_output_port(self):
        return self._q_out

    def get_desired_state_output_port(self):
        return self._x_out

    def get_status_output_port(self):
        return self._status_out

    def SetPositions(self, context, q):
        """Set the commanded q held in ``context`` (the warm start of the next update)."""
        q = self._checked_q("q", q)
        context.get_mutable_discrete_state(self._q_index).SetFromVector(q)

    def GetPositions(self, context):
        """The commanded q held in ``context``."""
        return context.get_discrete_state(self._q_index).get_value().copy()

    def GetStatus(self, context):
        """The status held in ``context`` as a dict (see :data:`STATUS_FIELDS`)."""
        return status_as_dict(context.get_discrete_state(self._status_index).get_value())

    # ------------------------------------------------------------------ internals
    def _checked_q(self, name, q):
        q = self._arm.check_q(q, name)
        if not self._arm.within_limits(q, tol=1e-9):
            raise ValueError(f"{name} is outside the arm's joint limits")
        return self._arm.clip(q)

    def _calc_desired_state(self, context, output):
        q = context.get_discrete_state(self._q_index).get_value()
        output.SetFromVector(np.concatenate([q, np.zeros_like(q)]))

    def _measured_q(self, context):
        if not self._q_measured_port.HasValue(context):
            return None
        q = np.asarray(self._q_measured_port.Eval(context), dtype=float)
        if not np.all(np.isfinite(q)):
            return None
        return self._arm.clip(q)

    def _initialize(self, context, discrete_state):
        q = self._measured_q(context)
        if q is not None:
            discrete_state.get_mutable_vector(self._q_index).SetFromVector(q)
        return EventStatus.Succeeded()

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
        pairs = environment_pairs(
            query_object, self._arm_ids, self._params.influence_distance, distance_only=skip
        )
        ids = self._pipe_ids
        wall = min((e.distance for e in pairs if e.other_id in ids), default=math.inf)
        other = min((e.distance for e in pairs if e.other_id not in ids), default=math.inf)
        clearances = (wall, other)
        return half_spaces(pairs, self._X_BW, self._link_of, skip), clearances

    def _solve(self, X_BT, q0, obstacles, X_prev):
        """One step of Alg. 4, exactly as :func:`drake_snake.tracking.track` takes it
        (:func:`drake_snake.tracking.tracking_step`)."""
        p = self._params
        kwargs = dict(
            mode=p.mode,
            method=p.method,
            tol_position=p.tol_position,
            tol_orientation=p.tol_orientation,
            max_iterations=p.max_iterations,
            pipe=self._solver_pipe,
            clearance_margin=p.clearance_margin,
            obstacles=obstacles,
        )
        return tracking_step(self._arm, X_BT, q0, X_prev, **kwargs)[0]

    def _update(self, context, discrete_state):
        q_prev = context.get_discrete_state(self._q_index).get_value().copy()
        if not self._X_port.HasValue(context):
            raise RuntimeError(
                "ScfabrikController: the required input port 'X_WT_desired' is not connected"
            )
        X_WT = self._X_port.Eval(context).GetAsMatrix4()
        obstacles, (wall, other) = self._environment(context)
        status = _initial_status()
        status[STATUS_INDEX["min_clearance"]] = min(wall, other)
        status[STATUS_INDEX["min_wall_clearance"]] = wall
        status[STATUS_INDEX["min_obstacle_clearance"]] = other
        status[STATUS_INDEX["num_obstacle_constraints"]] = (
            0 if obstacles is None else len(obstacles)
        )
        q0 = q_prev
        if self._params.use_q_measured:
            q_measured = self._measured_q(context)
            if q_measured is not None:
                q0 = q_measured
        if not np.all(np.isfinite(X_WT)):
            # hold the last good q; status says why nothing moved
            discrete_state.get_mutable_vector(self._q_index).SetFromVector(q_prev)
            discrete_state.get_mutable_vector(self._status_index).SetFromVector(status)
            return EventStatus.Succeeded()
        # the first update (nothing solved yet) may reshape the arm freely; later ones
        # are tracking steps from the last target
        X_BT = self._X_BW @ X_WT
        last = context.get_discrete_state(self._status_index).get_value()
        X_prev = None
        if last[STATUS_INDEX["status_code"]] >= 0.0:
            X_prev = np.eye(4)
            X_prev[:3] = context.get_discrete_state(self._target_index).get_value().reshape(3, 4)
        res = self._solve(X_BT, q0, obstacles, X_prev)
        discrete_state.get_mutable_vector(self._target_index).SetFromVector(X_BT[:3].reshape(-1))
        status[STATUS_INDEX["converged"]] = 1.0 if res.success else 0.0
        status[STATUS_INDEX["iterations"]] = res.iterations
        status[STATUS_INDEX["position_error"]] = res.position_error
        status[STATUS_INDEX["orientation_error"]] = res.orientation_error
        status[STATUS_INDEX["solver_clearance"]] = res.clearance
        status[STATUS_INDEX["target_valid"]] = 1.0
        status[STATUS_INDEX["status_code"]] = STATUS_CODES.index(res.status)
        discrete_state.get_mutable_vector(self._q_index).SetFromVector(res.q)
        discrete_state.get_mutable_vector(self._status_index).SetFromVector(status)
        return EventStatus.Succeeded()
