"""Alg. 3 (§3): SCFABRIK's attempts, refinement, straightening and status, in one call.

Each attempt shapes the arm (Alg. 1/2 passes, the §3.2 winding, the centerline start),
refines it and straightens it; the kernel also measures the result by forward
kinematics and decides its status, so one solve is one compiled call.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from drake_snake._jit import jit
from drake_snake.arm import link_frames_into
from drake_snake.solvers.constraints import (
    VIOLATION_TOL,
    config_violation,
    exact_clearance,
    free_space,
    held_off,
)
from drake_snake.solvers.kinematics import bend_straight, task_errors
from drake_snake.solvers.pointing import POINT_FRAME, POINT_NONE, POINT_ROTATE
from drake_snake.solvers.reaching import reach_loop
from drake_snake.solvers.refine import level, refine, straighten
from drake_snake.solvers.types import IkResult, Status
from drake_snake.solvers.virtual_arm import (
    WINDING_EVALS_MAX,
    WINDING_MAX,
    WINDING_STEP,
    winding_search,
)

#: geometric sweeps per attempt before the local refinement takes over, by orientation
#: measure (position, pointing, pose). On FK-random targets in free space two and three
#: would do for position and pointing, but in pipes fewer sweeps leave shapes that the
#: refinement drags along the wall (measured on the gauntlet: a wall contact and a 32
#: deg step in pointing mode with (2, 3, 6)); four keep the pipe shapes
GEOMETRIC_ITERATIONS = (4, 4, 6)
#: ... and in free space (no pipe, no obstacle), where the refinement and the
#: straightening settle the same shape after fewer (measured on 1000 FK-random targets
#: per mode: the same success and Eq. 6 variance as with the four; pose keeps six,
#: fewer lose targets)
FREE_GEOMETRIC_ITERATIONS = (2, 3, 6)
#: refinement steps per attempt
REFINE_ITERATIONS = 40
#: null-space straightening after convergence: gain (the fraction of the first-order
#: null-space component of q - qref taken a step) and at most this many steps
SHAPE_GAIN = 0.8
SHAPE_STEPS = 6
#: ... in free space the whole first-order component (on 1000 FK-random targets per
#: mode: fewer steps for position and pointing, an Eq. 6 variance no larger)
FREE_SHAPE_GAIN = 1.0
#: the straightening stops after a step that cuts |q - qref|^2 by less than this
#: fraction (a larger one made pipe-tracking shapes 1.3-2.2x the certified minimum
#: Eq. 6 variance on the gauntlet, against 1.01)
SHAPE_MIN_DROP = 1e-4
#: in a pipe, a warm start's straightening reference is the start moved this fraction of
#: the way towards the mean of its joints (the Eq. 6 variance drifts up along a path
#: otherwise)
SHAPE_LEAN = 0.3
#: ... but by no more than this (rad) in any joint, so that the step stays short
SHAPE_LEAN_MAX = float(np.radians(1.5))
#: in a pipe, the answer's Eq. 6 variance then descended in the null space of the task
#: (refine.level): at most this many steps when warm-started (each joint kept within
#: LEVEL_BOX of the start, so that a tracking step stays short; none by default: on the
#: gauntlet one step a waypoint took 0.3 ms for 0.02 of the ratio to the certified
#: minimum, the levelled cold start carrying its shape along the path) ...
LEVEL_STEPS_WARM = 0
LEVEL_BOX = float(np.radians(2.5))
#: ... and this many for a cold start (within the joint limits alone)
LEVEL_STEPS_COLD = 60
#: the descent's gain and the least relative drop of the variance a step must make
LEVEL_GAIN = 0.4
LEVEL_MIN_DROP = 1e-3
#: ... and how far (m) it holds the check points inside the margin (the links between
#: them come nearer the wall)
LEVEL_HOLD_OFF = 1e-3
#: iterations the straightening may use per step (with its closing refinement's 4)
STRAIGHTEN_STEP_COST = 5


class Attempt(IntEnum):
    """The shaping step of an attempt (each ends in refinement). The geometric sweeps
    carry the forward pass's pointing step as their code (pointing.py's POINT_*, >= 0),
    so that the kernel hands an attempt's code to the passes as it is; the other
    starts are negative."""

    #: the Alg. 1 sweeps (position only)
    SWEEPS = POINT_NONE
    #: the sweeps with the Alg. 2 pointing rotation
    SWEEPS_ROTATE = POINT_ROTATE
    #: the sweeps with the whole forward-reached tool frame turned onto the target's
    SWEEPS_FRAME = POINT_FRAME
    #: the arm wound around its virtual arm (§3.2, Alg. 3)
    WINDING = -1
    #: warm starts first try the local refinement alone: the smallest change of shape
    LOCAL = -2
    #: in a pipe, a cold start first winds the arm around the centerline behind the tip
    FOLLOW = -3
    FOLLOW_OTHER_WAY = -4
    #: last resorts: restarts from fixed, spread-out shapes (deterministic, no RNG state)
    RESTART_1 = -5
    RESTART_2 = -6


A = Attempt
#: the shaping steps tried in turn (each attempt ends in refinement): for pose the
#: whole-frame rotation first (it converges most often alone), then the smooth
#: position-only shape, the Alg. 2 pointing rotation, and the virtual-arm winding
ATTEMPTS = {
    "position": (A.SWEEPS,),
    "pointing": (A.SWEEPS, A.SWEEPS_ROTATE, A.SWEEPS_FRAME),
    "pose": (A.SWEEPS_FRAME, A.SWEEPS, A.SWEEPS_ROTATE, A.WINDING, A.RESTART_1, A.RESTART_2),
}

#: the statuses as the kernels return them (Status in types.py)
CONVERGED: int = 0
MAX_ITERATIONS: int = 1
UNREACHABLE: int = 2
OBSTRUCTED: int = 3
NO_STATUS: int = -1
#: the Status of each code the kernels return, by index
STATUS_OF_CODE = (Status.CONVERGED, Status.MAX_ITERATIONS, Status.UNREACHABLE, Status.OBSTRUCTED)
#: a clearance this far below the margin still counts as clear (round-off)
CLEARANCE_SLACK = 1e-9

#: the per-call scalars of :func:`scfabrik`, by index into its float vector
F_TOL_P, F_TOL_O, F_MARGIN, F_RADIUS, F_SHAPE_GAIN, F_SHAPE_DROP = 0, 1, 2, 3, 4, 5
#: ... and into its integer vector
(
    I_BUDGET,
    I_ORIENT,
    I_CONSTRAINED,
    I_CONTINUITY,
    I_BEST_SHAPE,
    I_SHAPE_STEPS,
    I_GEO,
    I_LEVEL_WARM,
    I_LEVEL_COLD,
) = range(9)


def attempt_list(mode, warm, in_pipe, local_only, winding=True):
    """The attempts of one solve, in order (an int64 array for the kernel); ``winding``
    False leaves out the virtual-arm winding."""
    if local_only:
        return np.array([A.LOCAL], dtype=np.int64)
    first = ((A.LOCAL,) if warm else ()) + ((A.FOLLOW, A.FOLLOW_OTHER_WAY) if in_pipe else ())
    rest = tuple(a for a in ATTEMPTS[mode] if winding or a != A.WINDING)
    return np.array(first + rest, dtype=np.int64)


@jit
def shape_and_refine(
    q, qref, a, lo, hi, target, R_t, pointing, orient, cons, geo, budget, tol_p, tol_o,
    constrained, shape_steps, shape_gain, shape_drop,
):  # fmt: skip
    """One attempt: the geometric shaping sweeps, the local refinement when the task
    (or, in an environment, the free space) is not met yet, and the null-space
    straightening once converged. q is updated in place.
    Returns (iterations, position error, orientation error)."""
    used, e_p, e_o = reach_loop(
        q, a, lo, hi, target, R_t, pointing, orient, cons, geo, tol_p, tol_o
    )
    viol = config_violation(q, a, cons) if constrained else 0.0
    if (e_p > tol_p or e_o > tol_o or viol > VIOLATION_TOL) and used < budget:
        n_ref = min(budget - used, REFINE_ITERATIONS)
        it, e_p, e_o = refine(q, a, lo, hi, target, R_t, orient, n_ref, tol_p, tol_o, cons)
        used += it
    # take only as many straightening steps as the budget still pays for
    steps = min(shape_steps, (budget - used) // STRAIGHTEN_STEP_COST)
    if e_p <= tol_p and e_o <= tol_o and steps > 0:
        used += straighten(
            q, qref, a, lo, hi, target, R_t, orient, steps, shape_gain, shape_drop, tol_p,
            tol_o, cons,
        )  # fmt: skip
    return used, e_p, e_o


@jit
def clearance_of(q, a, cons):
    """The exact clearance (m) of configuration q (joint points by the arm's FK)."""
    n = a.shape[0]
    X = np.empty((n, 4, 4))
    link_frames_into(q, a, X)
    P = np.zeros((n + 1, 3))
    for k in range(n):
        for i in range(3):
            P[k + 1, i] = X[k, i, 3]
    return exact_clearance(P, cons)


@jit
def decide_status(e_p, e_o, clearance, tol_p, tol_o, margin, method_status, unreachable):
    """The status of a result from its FK-measured errors and exact clearance: converged
    when within tolerance and clear; else the method's UNREACHABLE / OBSTRUCTED; else
    OBSTRUCTED when only the clearance fails, UNREACHABLE beyond the stretched arm,
    MAX_ITERATIONS otherwise."""
    met = e_p <= tol_p and e_o <= tol_o
    clear = clearance >= margin - CLEARANCE_SLACK
    if met and clear:
        return CONVERGED
    if method_status == UNREACHABLE or method_status == OBSTRUCTED:
        return method_status
    if met:
        return OBSTRUCTED
    if unreachable:
        return UNREACHABLE
    return MAX_ITERATIONS


_new = object.__new__


def ik_result(q, code, e_p, e_o, iterations, mode, method, clearance, q_raw=None):
    """The IkResult of configuration q, its status code (:func:`decide_status`), its
    FK-measured errors and clearance: what every solver, the insertion planner and a
    held tracking waypoint return (the fields set directly: the frozen dataclass's
    __init__ costs a few us a call)."""
    r = _new(IkResult)
    r.__dict__.update(
        q=q,
        status=STATUS_OF_CODE[code],
        position_error=e_p,
        orientation_error=e_o,
        iterations=iterations,
        mode=mode,
        method=method,
        clearance=clearance,
        q_raw=q_raw,
    )
    return r


def decided_result(q, e_p, e_o, clearance, tol_p, tol_o, margin, method_status, unreachable,
                   iterations, mode, method, q_raw=None):  # fmt: skip
    """:func:`ik_result` with the status :func:`decide_status` gives q's FK-measured
    errors and exact clearance (a Python caller's measure: the baselines', a held
    waypoint's)."""
    code = decide_status(e_p, e_o, clearance, tol_p, tol_o, margin, method_status, unreachable)
    return ik_result(q, code, e_p, e_o, iterations, mode, method, clearance, q_raw)


@jit
def measure(q, a, target, R_t, orient):
    """Position and orientation errors of q by the arm's forward kinematics."""
    n = a.shape[0]
    X = np.empty((n, 4, 4))
    link_frames_into(q, a, X)
    P = np.empty((1, 3))
    R = np.empty((3, 3))
    for i in range(3):
        P[0, i] = X[n - 1, i, 3]
        for j in range(3):
            R[i, j] = X[n - 1, i, j]
    e_p, e_o = task_errors(P, R, target, R_t, orient)
    # the reported distance by hypot: the sum of squares overflows for a target beyond
    # about 1e154 m
    dx, dy, dz = P[0, 0] - target[0], P[0, 1] - target[1], P[0, 2] - target[2]
    return math.hypot(math.hypot(dx, dy), dz), e_o


#: a converged configuration whose links cut the margin by less than this (m) between
#: the check points is refined again with the check points held off the wall
NEAR_MISS = 0.003
#: ... by the shortfall and this much more (m)
HOLD_OFF = 2e-4


@jit
def off_the_wall(q, a, lo, hi, target, R_t, orient, cons, clearance, margin, budget, tol_p, tol_o):
    """A converged q whose links come nearer the wall than its check points tell (a
    link's part between them, on the inside of a bend): refined again, up to twice, with
    the check points' free radius and obstacle offsets reduced by the shortfall, kept
    when it converges. q is updated in place. Returns (iterations, position error,
    orientation error, exact clearance) of the final q."""
    used = 0
    e_p, e_o = measure(q, a, target, R_t, orient)
    c = clearance
    qt = q.copy()
    for _ in range(2):
        if c >= margin - CLEARANCE_SLACK or used >= budget:
            break
        tight = held_off(cons, margin - c + HOLD_OFF)
        qt[:] = q
        n_ref = min(budget - used, REFINE_ITERATIONS)
        it, tp, to = refine(qt, a, lo, hi, target, R_t, orient, n_ref, tol_p, tol_o, tight)
        used += it
        if tp > tol_p or to > tol_o:
            break
        ct = clearance_of(qt, a, cons)
        if ct <= c:
            break
        q[:] = qt
        e_p, e_o, c = tp, to, ct
    return used, e_p, e_o, c


@jit
def _clipped_start(q_start, lo, hi):
    """The start clipped into the limits, and whether it is a warm start (not the
    straight arm)."""
    q0 = np.empty(q_start.shape[0])
    for k in range(q0.shape[0]):
        q0[k] = min(hi[k], max(lo[k], q_start[k]))
    warm = False
    for j in range(q0.shape[0]):
        if q0[j] != 0.0:
            warm = True
    return q0, warm


@jit
def _levelled(q, q0, warm, clearance, a, lo, hi, target, R_t, orient, steps, tol_p, tol_o,
              cons, margin):  # fmt: skip
    """Shape where it matters (§5.3): the converged, clear answer q (of exact clearance
    ``clearance``) levelled by Eq. 6 in at most ``steps`` steps (refine.level), within
    LEVEL_BOX of a warm start, in place. Returns (iterations, clearance)."""
    if steps <= 0:
        return 0, clearance
    box = LEVEL_BOX if warm else 0.0
    return level(
        q, q0, box, clearance, a, lo, hi, target, R_t, orient, steps, LEVEL_GAIN,
        LEVEL_MIN_DROP, tol_p, tol_o, cons, margin, LEVEL_HOLD_OFF,
    )  # fmt: skip


@jit
def _reference(q0, warm, lean):
    """The straightening reference: the straight arm for a cold start, else the start
    (continuity along a path), with ``lean`` (a pipe) moved towards the mean of its
    joints (towards less Eq. 6 variance) by at most SHAPE_LEAN_MAX in any joint."""
    nq = q0.shape[0]
    qref = q0.copy() if warm else np.zeros(nq)
    if warm and lean:
        mean = 0.0
        for k in range(nq):
            mean += q0[k] / nq
        far = 0.0
        for k in range(nq):
            far = max(far, abs(mean - q0[k]))
        f = min(SHAPE_LEAN, SHAPE_LEAN_MAX / far) if far > 0.0 else 0.0
        for k in range(nq):
            qref[k] += f * (mean - q0[k])
    return qref


@jit
def _attempt_range(attempts, warm, unreachable, start, lo, hi):
    """Which attempts run, (first, end, the start of the shaping attempts): a cold start
    skips the warm list's leading LOCAL; beyond reach only the first shaping attempt's
    stretch counts (a warm start also keeps its local refinement, its stretch starting
    from the straight arm as a cold start's does: a curled start can stretch into a
    worse local optimum; the nearer of the two wins)."""
    first = 1 if attempts.shape[0] > 1 and attempts[0] == Attempt.LOCAL and not warm else 0
    n_att = attempts.shape[0]
    start_stretch = start
    if unreachable:
        if attempts[first] == Attempt.LOCAL:
            n_att = min(n_att, first + 2)
            start_stretch = bend_straight(np.zeros(start.shape[0]), lo, hi)
        else:
            n_att = min(n_att, first + 1)
    return first, n_att, start_stretch


@jit
def _attempt_start(attempt, q, start, start_stretch, seeds, a, lo, hi, target, R_t, cons,
                   radius, budget, geo):  # fmt: skip
    """The start of one attempt into q and its pointing step and geometric sweeps:
    returns (pointing, sweeps, iterations spent, skipped). The winding is skipped when
    the search could spend more than the ``budget`` left."""
    nq = q.shape[0]
    q[:] = start_stretch if attempt != Attempt.LOCAL else start
    pointing = attempt
    evals = 0
    if attempt == Attempt.LOCAL:
        pointing, geo = POINT_NONE, 0
    elif attempt == Attempt.FOLLOW or attempt == Attempt.FOLLOW_OTHER_WAY:
        q[:] = seeds[0 if attempt == Attempt.FOLLOW else 1]
        pointing = POINT_NONE
    elif attempt == Attempt.RESTART_1 or attempt == Attempt.RESTART_2:
        phase = 1.3 if attempt == Attempt.RESTART_1 else 2.9
        for k in range(nq):
            q[k] = min(hi[k], max(lo[k], 0.5 * hi[k] * math.sin(phase * (k + 1))))
        pointing = POINT_FRAME
    elif attempt == Attempt.WINDING:
        if budget < WINDING_EVALS_MAX:
            return pointing, geo, 0, True
        qw = np.empty(nq)
        found, _, _, evals = winding_search(
            WINDING_STEP, WINDING_MAX, radius, start, a, lo, hi, target, R_t, cons, qw
        )
        if found:
            q[:] = qw
        geo = min(geo, budget - evals)  # the sweeps within what the search left
        pointing = POINT_NONE
    return pointing, geo, evals, False


@jit
def _judge(q, q0, e_p, e_o, a, lo, hi, target, R_t, orient, cons, tol_p, tol_o, margin,
           budget, constrained, continuity, best_shape):  # fmt: skip
    """An attempt's answer q judged: the task error decides convergence, the exact
    clearance "clear" (a near miss taken off the wall first, q updated in place); among
    converged answers the one that moves the joints least from q0 (``continuity``) or
    the straightest (``best_shape``) wins. Returns (score, clear, clearance,
    iterations); a score <= 1 has converged."""
    nq = q.shape[0]
    used = 0
    score = max(e_p / tol_p, e_o / tol_o)
    clear = True
    c = np.inf
    if constrained:
        c = clearance_of(q, a, cons)
        if score <= 1.0 and margin - NEAR_MISS < c < margin - CLEARANCE_SLACK:
            used, e_p, e_o, c = off_the_wall(
                q, a, lo, hi, target, R_t, orient, cons, c, margin, budget, tol_p, tol_o
            )
            score = max(e_p / tol_p, e_o / tol_o)
        clear = c >= margin - CLEARANCE_SLACK
    if continuity and score <= 1.0:
        dev = 0.0
        for k in range(nq):
            dev = max(dev, abs(q[k] - q0[k]))
        score = 1e-3 * (1.0 + dev)
    elif best_shape and score <= 1.0:
        qq = 0.0
        for k in range(nq):
            qq += q[k] * q[k]
        score = 1e-3 * (1.0 + qq)
    return score, clear, c, used


@jit
def _settle(q_out, q_clear, have_clear, c_clear, s_clear, q_any, s_any, q0, a, lo, hi,
            target, R_t, orient, cons, constrained, tol_p, tol_o, margin, unreachable):  # fmt: skip
    """The answer: the best clear configuration (else the start when it is clear, else
    the best overall) into q_out, clipped, measured by forward kinematics and given its
    status. Returns (position error, orientation error, clearance, status)."""
    method_status = UNREACHABLE if unreachable else NO_STATUS
    if not have_clear and constrained:
        # no attempt stayed clear: fall back on the start if it is clear
        c_clear = clearance_of(q0, a, cons)
        if c_clear >= margin - CLEARANCE_SLACK:
            q_clear[:] = q0
            have_clear = True
    if have_clear:
        q_out[:] = q_clear
        if constrained and s_clear > 1.0 and s_any <= 1.0:
            method_status = OBSTRUCTED  # met only by configurations that cut the wall
    else:
        q_out[:] = q_any
    same = have_clear
    for k in range(q_out.shape[0]):
        v = min(hi[k], max(lo[k], q_out[k]))
        same = same and v == q_out[k]
        q_out[k] = v
    e_p, e_o = measure(q_out, a, target, R_t, orient)
    clearance = np.inf
    if constrained:
        # the clear answer's exact clearance is known already (unless the clip moved it)
        clearance = c_clear if same else clearance_of(q_out, a, cons)
    status = decide_status(e_p, e_o, clearance, tol_p, tol_o, margin, method_status, unreachable)
    return e_p, e_o, clearance, status


@jit
def scfabrik(q_start, a, lo, hi, X_BT, cons, attempts, seeds, fp, ip, q_out):
    """Alg. 3 in one call: the attempts in turn until one converges (and, with an
    environment, is clear) or the iteration budget is spent; then the best
    configuration is measured by forward kinematics and given its status.

    q_start: the start (clipped into the limits here); X_BT: the validated 4x4 target;
    seeds: the centerline starts (FOLLOW, FOLLOW_OTHER_WAY); fp, ip: the scalars (F_*
    and I_* indices). q_out receives the result. Returns (iterations, position error,
    orientation error, clearance, status).
    """
    target = X_BT[:3, 3].copy()
    R_t = X_BT[:3, :3].copy()
    q0, warm = _clipped_start(q_start, lo, hi)
    tol_p, tol_o, margin, radius = fp[F_TOL_P], fp[F_TOL_O], fp[F_MARGIN], fp[F_RADIUS]
    budget, orient, constrained = ip[I_BUDGET], ip[I_ORIENT], ip[I_CONSTRAINED] != 0
    nq = q0.shape[0]
    # shape control pulls towards the straight arm, or, when warm-started, towards the
    # start (continuity along a path); tracking's last resort keeps the converged answer
    # nearest q0, and a cold start in a pipe the straightest (the slack can be taken up
    # by winding or by bending; which is gentler cannot be told in advance)
    continuity = ip[I_CONTINUITY] != 0 and warm
    best_shape = ip[I_BEST_SHAPE] != 0 and not warm
    qref = _reference(q0, warm, ip[I_BEST_SHAPE] != 0)
    start = bend_straight(q0, lo, hi)
    reach = math.sqrt(target[0] ** 2 + target[1] ** 2 + target[2] ** 2)
    unreachable = reach > np.sum(a)
    first, n_att, start_stretch = _attempt_range(attempts, warm, unreachable, start, lo, hi)
    # with an environment, the best configuration that stays clear wins over any that
    # does not (a clear start counts): an obstructed target still gets a clear q
    q_clear = np.empty(nq)
    c_clear = np.inf
    q_any = start.copy()
    s_clear = np.inf
    s_any = np.inf
    have_clear = False
    q = np.empty(nq)
    used = 0
    for t in range(first, n_att):
        if used >= budget:
            break
        pointing, geo, evals, skipped = _attempt_start(
            attempts[t], q, start, start_stretch, seeds, a, lo, hi, target, R_t, cons, radius,
            budget - used, min(budget - used, ip[I_GEO]),
        )  # fmt: skip
        if skipped:
            continue
        used += evals
        it, e_p, e_o = shape_and_refine(
            q, qref, a, lo, hi, target, R_t, pointing, orient, cons, geo, budget - used,
            tol_p, tol_o, constrained, ip[I_SHAPE_STEPS], fp[F_SHAPE_GAIN], fp[F_SHAPE_DROP],
        )  # fmt: skip
        used += it
        score, clear, c, it = _judge(
            q, q0, e_p, e_o, a, lo, hi, target, R_t, orient, cons, tol_p, tol_o, margin,
            budget - used, constrained, continuity, best_shape,
        )  # fmt: skip
        used += it
        if clear and score < s_clear:
            q_clear[:] = q
            c_clear = c
            s_clear = score
            have_clear = True
        elif not clear and score < s_any:
            q_any[:] = q
            s_any = score
        if score <= 1.0 and clear and not (continuity or best_shape):
            break
    if have_clear and s_clear <= 1.0 and constrained and ip[I_BEST_SHAPE] != 0 and not continuity:
        steps = ip[I_LEVEL_WARM] if warm else ip[I_LEVEL_COLD]
        steps = min(steps, (budget - used) // STRAIGHTEN_STEP_COST)
        it, c_clear = _levelled(
            q_clear, q0, warm, c_clear, a, lo, hi, target, R_t, orient, steps, tol_p, tol_o,
            cons, margin,
        )  # fmt: skip
        used += it
    e_p, e_o, clearance, status = _settle(
        q_out, q_clear, have_clear, c_clear, s_clear, q_any, s_any, q0, a, lo, hi, target, R_t,
        orient, cons, constrained, tol_p, tol_o, margin, unreachable,
    )  # fmt: skip
    return max(used, 1), e_p, e_o, clearance, status


@jit
def scfabrik_free(q_start, a, lo, hi, X_BT, attempts, fp, ip, q_out):
    """:func:`scfabrik` in free space (no pipe, no obstacle): the constraint arrays are
    made here rather than handed over from Python with every call."""
    seeds = np.zeros((0, q_start.shape[0]))
    return scfabrik(
        q_start, a, lo, hi, X_BT, free_space(a.shape[0]), attempts, seeds, fp, ip, q_out
    )
