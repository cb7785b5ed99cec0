"""Alg. 3 (§3): SCFABRIK's attempts, refinement, straightening and status, in one call.

Each attempt shapes the arm (Alg. 1/2 passes, the §3.2 winding, the centerline start),
refines it and straightens it; the kernel also measures the result by forward
kinematics and decides its status, so one solve is one compiled call.
"""

from __future__ import annotations

import math

import numpy as np

from drake_snake._jit import jit
from drake_snake.arm import link_frames_into
from drake_snake.solvers.constraints import VIOLATION_TOL, config_violation, exact_clearance
from drake_snake.solvers.kinematics import bend_straight, task_errors
from drake_snake.solvers.pointing import POINT_FRAME, POINT_NONE, POINT_ROTATE
from drake_snake.solvers.reaching import reach_loop
from drake_snake.solvers.refine import level, refine, straighten
from drake_snake.solvers.types import Status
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

# Attempts. A non-negative code is a pointing step of the forward pass (pointing.py);
# the negative codes start from another shape.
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
#: the shaping steps tried in turn (each attempt ends in refinement): for pose the
#: whole-frame rotation first (it converges most often alone), then the smooth
#: position-only shape, the Alg. 2 pointing rotation, and the virtual-arm winding
ATTEMPTS = {
    "position": (POINT_NONE,),
    "pointing": (POINT_NONE, POINT_ROTATE, POINT_FRAME),
    "pose": (POINT_FRAME, POINT_NONE, POINT_ROTATE, WINDING, RESTART_1, RESTART_2),
}

#: the statuses as the kernels return them (Status in types.py)
CONVERGED, MAX_ITERATIONS, UNREACHABLE, OBSTRUCTED, NO_STATUS = 0, 1, 2, 3, -1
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
        return np.array([LOCAL], dtype=np.int64)
    first = ((LOCAL,) if warm else ()) + ((FOLLOW, FOLLOW_OTHER_WAY) if in_pipe else ())
    rest = tuple(a for a in ATTEMPTS[mode] if winding or a != WINDING)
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
        short = margin - c + HOLD_OFF
        tight = (
            cons[0], cons[1], cons[2], cons[3], cons[4], cons[5] - short, cons[6], cons[7],
            cons[8], cons[9] + short, cons[10], cons[11],
        )  # fmt: skip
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
    q0 = np.empty(q_start.shape[0])
    for k in range(q0.shape[0]):
        q0[k] = min(hi[k], max(lo[k], q_start[k]))
    tol_p, tol_o, margin, radius = fp[F_TOL_P], fp[F_TOL_O], fp[F_MARGIN], fp[F_RADIUS]
    budget, orient, constrained = ip[I_BUDGET], ip[I_ORIENT], ip[I_CONSTRAINED] != 0
    nq = q0.shape[0]
    warm = False
    for j in range(nq):
        if q0[j] != 0.0:
            warm = True
    # shape control pulls towards the straight arm, or, when warm-started, towards the
    # start (continuity along a path); tracking's last resort keeps the converged answer
    # nearest q0, and a cold start in a pipe the straightest (the slack can be taken up
    # by winding or by bending; which is gentler cannot be told in advance)
    continuity = ip[I_CONTINUITY] != 0 and warm
    best_shape = ip[I_BEST_SHAPE] != 0 and not warm
    qref = q0.copy() if warm else np.zeros(nq)
    if warm and ip[I_BEST_SHAPE] != 0:
        # in a pipe, a warm start's reference leans towards less Eq. 6 variance
        mean = 0.0
        for k in range(nq):
            mean += q0[k] / nq
        far = 0.0
        for k in range(nq):
            far = max(far, abs(mean - q0[k]))
        lean = min(SHAPE_LEAN, SHAPE_LEAN_MAX / far) if far > 0.0 else 0.0
        for k in range(nq):
            qref[k] += lean * (mean - q0[k])
    start = bend_straight(q0, lo, hi)
    reach = math.sqrt(target[0] ** 2 + target[1] ** 2 + target[2] ** 2)
    unreachable = reach > np.sum(a)
    # attempts is the warm list: a cold start skips its leading LOCAL
    first = 1 if attempts.shape[0] > 1 and attempts[0] == LOCAL and not warm else 0
    n_att = attempts.shape[0]
    start_stretch = start
    if unreachable:
        # beyond reach: the first shaping attempt's stretch is the best; a warm start
        # also keeps its local refinement, its stretch starts from the straight arm (as
        # a cold start's does: a curled start can stretch into a worse local optimum),
        # and the nearer of the two wins
        if attempts[first] == LOCAL:
            n_att = min(n_att, first + 2)
            start_stretch = bend_straight(np.zeros(nq), lo, hi)
        else:
            n_att = min(n_att, first + 1)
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
        attempt = attempts[t]
        q[:] = start_stretch if attempt != LOCAL else start
        pointing = attempt
        geo = min(budget - used, ip[I_GEO])
        if attempt == LOCAL:
            pointing, geo = POINT_NONE, 0
        elif attempt == FOLLOW or attempt == FOLLOW_OTHER_WAY:
            q[:] = seeds[0 if attempt == FOLLOW else 1]
            pointing = POINT_NONE
        elif attempt == RESTART_1 or attempt == RESTART_2:
            phase = 1.3 if attempt == RESTART_1 else 2.9
            for k in range(nq):
                q[k] = min(hi[k], max(lo[k], 0.5 * hi[k] * math.sin(phase * (k + 1))))
            pointing = POINT_FRAME
        elif attempt == WINDING:
            if budget - used < WINDING_EVALS_MAX:
                continue  # the search could spend more than the iterations left
            qw = np.empty(nq)
            found, _, _, evals = winding_search(
                WINDING_STEP, WINDING_MAX, radius, start, a, lo, hi, target, R_t, cons, qw
            )
            if found:
                q[:] = qw
            used += evals
            geo = min(geo, budget - used)  # the sweeps within what the search left
            pointing = POINT_NONE
        it, e_p, e_o = shape_and_refine(
            q, qref, a, lo, hi, target, R_t, pointing, orient, cons, geo, budget - used,
            tol_p, tol_o, constrained, ip[I_SHAPE_STEPS], fp[F_SHAPE_GAIN], fp[F_SHAPE_DROP],
        )  # fmt: skip
        used += it
        # the task error decides convergence; the exact clearance decides "clear"
        score = max(e_p / tol_p, e_o / tol_o)
        clear = True
        c = np.inf
        if constrained:
            c = clearance_of(q, a, cons)
            if score <= 1.0 and margin - NEAR_MISS < c < margin - CLEARANCE_SLACK:
                it, e_p, e_o, c = off_the_wall(
                    q, a, lo, hi, target, R_t, orient, cons, c, margin, budget - used, tol_p,
                    tol_o,
                )  # fmt: skip
                used += it
                score = max(e_p / tol_p, e_o / tol_o)
            clear = c >= margin - CLEARANCE_SLACK
        if continuity and score <= 1.0:
            # among converged answers, the one that moves the joints least wins
            dev = 0.0
            for k in range(nq):
                dev = max(dev, abs(q[k] - q0[k]))
            score = 1e-3 * (1.0 + dev)
        elif best_shape and score <= 1.0:
            qq = 0.0
            for k in range(nq):
                qq += q[k] * q[k]
            score = 1e-3 * (1.0 + qq)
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
        # shape where it matters (§5.3): the converged, clear answer levelled by Eq. 6
        steps = ip[I_LEVEL_WARM] if warm else ip[I_LEVEL_COLD]
        steps = min(steps, (budget - used) // STRAIGHTEN_STEP_COST)
        if steps > 0:
            box = LEVEL_BOX if warm else 0.0
            it, c_clear = level(
                q_clear, q0, box, c_clear, a, lo, hi, target, R_t, orient, steps, LEVEL_GAIN,
                LEVEL_MIN_DROP, tol_p, tol_o, cons, margin, LEVEL_HOLD_OFF,
            )  # fmt: skip
            used += it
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
    for k in range(nq):
        v = min(hi[k], max(lo[k], q_out[k]))
        same = same and v == q_out[k]
        q_out[k] = v
    e_p, e_o = measure(q_out, a, target, R_t, orient)
    clearance = np.inf
    if constrained:
        # the clear answer's exact clearance is known already (unless the clip moved it)
        clearance = c_clear if same else clearance_of(q_out, a, cons)
    status = decide_status(e_p, e_o, clearance, tol_p, tol_o, margin, method_status, unreachable)
    return max(used, 1), e_p, e_o, clearance, status


@jit
def free_space(n):
    """The constraint arrays (constraints.pack_constraints) of free space for n modules:
    no pipe and no obstacle, so the kernels never read the radii and offsets."""
    return (
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        np.zeros(0),
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
        np.full(n + 1, np.inf),
        np.full(n, np.inf),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        np.zeros(n + 1),
        np.zeros(0, dtype=np.int64),
        np.zeros(n),
    )


@jit
def scfabrik_free(q_start, a, lo, hi, X_BT, attempts, fp, ip, q_out):
    """:func:`scfabrik` in free space (no pipe, no obstacle): the constraint arrays are
    made here rather than handed over from Python with every call."""
    seeds = np.zeros((0, q_start.shape[0]))
    return scfabrik(
        q_start, a, lo, hi, X_BT, free_space(a.shape[0]), attempts, seeds, fp, ip, q_out
    )
