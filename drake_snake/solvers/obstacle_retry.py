"""§4.2 with obstacle half-spaces: what SCFABRIK tries when its attempts end short.

When a wall cuts deep through the shape the attempts converge to, every attempt can
end against it: each shaping attempt starts from the straight arm (or the warm start),
the reaching passes project its joint points onto the plane and the refinement slides
them along it, so the arm stays bent towards the wall, and the attempts run out long
before the iteration budget does (on the certified obstacle gauntlet no solve used
more than 37, 54 and 120 of the 200, 300 and 400 iterations of position, pointing and
pose). :func:`retry` spends what the budget has left on
other starts, each a compiled :func:`drake_snake.solvers.scfabrik.scfabrik` call
bounded by the iterations still left, in the order of :data:`STAGES`:

1. **spread-out shapes**: up to :data:`N_STARTS` configurations, every joint a sine
   of its index (phases by the golden angle, two amplitudes), each refined, then
   shaped by one sweep with the last link along the pointing (§2.2's segmented
   placement) and refined, within :data:`START_ITERATIONS`;
2. **the free answer turned away**: the arm's answer without the obstacles, its joint
   points reflected through the plane that holds the base-tip chord and faces the
   deepest-cut obstacle's normal (an isometry: the links keep their lengths, the tip
   its position, the bulge moves to the free side), back to joint angles by
   Shape2angle (Alg. 1, line 7), solved from there;
3. **the wall moved in**: the obstacles pushed back until the free answer clears
   them, then moved to their place in :data:`WALL_STEPS` steps, each the local
   refinement warm-started from the last, the whole solve at the last.

The first converged and clear answer ends the retry; the iterations of every call
count against the one budget.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drake_snake.arm import link_frames_into
from drake_snake.solvers import scfabrik as _sc
from drake_snake.solvers.pointing import POINT_ALIGN

__all__ = ["N_STARTS", "START_ITERATIONS", "WALL_STEPS", "reflected_start", "retry"]

#: the spread-out starts: at most this many, joint k of start j at AMPLITUDES[j % 2]
#: times its upper limit times sin(phase_j (k + 1)), the phases PHASE_0 + j times the
#: golden angle (no two alike, none tuned to a case) ...
N_STARTS = 16
AMPLITUDES = (0.9, 0.5)
PHASE_0 = 0.5
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
#: ... each solved by the local refinement, then one shaping attempt that puts the last
#: link along the pointing (the segmented placement of §2.2) and refines, within this
#: many iterations
START_ITERATIONS = 30
_START_ATTEMPTS = np.array([_sc.Attempt.LOCAL, POINT_ALIGN], dtype=np.int64)
#: the wall is moved in over this many steps (the local refinement warm-started from
#: the last, the whole solve at the last), from this far (m) beyond where the free
#: answer clears it
WALL_STEPS = 8
WALL_SLACK = 1e-3


def _points(q, a):
    """The joint points (n + 1, 3) of q in B by the arm's FK."""
    n = a.shape[0]
    X = np.empty((n, 4, 4))
    link_frames_into(q, a, X)
    P = np.zeros((n + 1, 3))
    P[1:] = X[:, :3, 3]
    return P


def _deepest(P, hs_p, hs_n):
    """The obstacle row that the points P cut deepest (its index) and that depth (m,
    > 0 inside), by the joint points (a half-space's exact test)."""
    h = (P @ hs_n.T) - np.sum(hs_n * hs_p, axis=1)
    low = np.min(h, axis=0)
    j = int(np.argmin(low))
    return j, -float(low[j])


def reflected_start(arm, q_free, a, normal, lo, hi):
    """The configuration whose joint points are q_free's reflected through the plane
    through the base that holds the base-tip chord and is normal to ``normal``'s part
    across the chord (None when that part vanishes), clipped into the limits."""
    P = _points(q_free, a)
    tip = P[-1]
    L = float(np.linalg.norm(tip))
    n = np.asarray(normal, float)
    if L > 1e-9:
        c = tip / L
        n = n - float(n @ c) * c
    norm = float(np.linalg.norm(n))
    if norm < 1e-6:
        return None
    n = n / norm
    R = P - 2.0 * np.outer(P @ n, n)
    try:
        q = arm.angles_from_points(R, tol=1e-6)
    except ValueError:
        return None
    return np.minimum(hi, np.maximum(lo, q))


class _Calls:
    """The compiled calls of one retry, sharing one iteration budget."""

    def __init__(self, solver, X, cons, budget):
        self.s = solver
        self.X = X
        self.cons = cons
        self.left = budget
        self.used = 0
        self.ip = solver._ip_env.copy()
        self.local = np.array([_sc.Attempt.LOCAL], dtype=np.int64)
        self._free = None

    def run(self, q0, X=None, cons=None, attempts=None, cap=None):
        """One scfabrik call from q0 within the iterations left: (q, e_p, e_o,
        clearance, status) or None when none are left."""
        if self.left < 1:
            return None
        s = self.s
        self.ip[_sc.I_BUDGET] = self.left if cap is None else min(cap, self.left)
        q_out = np.empty(q0.shape[0])
        used, e_p, e_o, c, status = _sc.scfabrik(
            q0, s._a, s._lo, s._hi, self.X if X is None else X,
            self.cons if cons is None else cons,
            s._attempts if attempts is None else attempts, s._no_seeds, s._fp, self.ip, q_out,
        )  # fmt: skip
        self.used += used
        self.left -= used
        return q_out, e_p, e_o, c, status

    def free(self):
        """The answer without obstacles (a cold start, solved once), its reflected
        start (:func:`reflected_start` about the obstacle row it cuts deepest) and that
        depth (m): (q_free, q_ref, depth), q_free None when no iterations are left,
        q_ref None when there is no reflection."""
        if self._free is not None:
            return self._free
        if self.left < 1:
            return None, None, 0.0
        s = self.s
        ip = s._ip_free.copy()
        ip[_sc.I_BUDGET] = self.left
        q_out = np.empty(s._arm.nq)
        used, *_ = _sc.scfabrik_free(
            s._zeros, s._a, s._lo, s._hi, self.X, s._attempts, s._fp_free, ip, q_out
        )
        self.used += used
        self.left -= used
        a, lo, hi = s._a, s._lo, s._hi
        j, depth = _deepest(_points(q_out, a), self.cons.hs_points, self.cons.hs_normals)
        q_ref = reflected_start(s._arm, q_out, a, self.cons.hs_normals[j], lo, hi)
        self._free = (q_out, q_ref, depth)
        return self._free


def _moved(cons, shift):
    """The packed constraints with every obstacle plane moved ``shift`` m back (along
    minus its normal)."""
    return cons._replace(hs_points=np.ascontiguousarray(cons.hs_points - shift * cons.hs_normals))


def retry(solver: Any, X: np.ndarray, cons: tuple, budget: int) -> tuple:
    """The retries of the module docstring for the validated target X (4x4) with the
    packed constraints ``cons`` (obstacle rows present) and ``budget`` iterations:
    (q, e_p, e_o, clearance, status, iterations used) of the first converged and clear
    answer, or (None, ..., iterations used) when none is."""
    calls = _Calls(solver, X, cons, budget)
    for stage in STAGES:
        r = stage(calls)
        if r is not None and r[4] == _sc.CONVERGED:
            return (*r, calls.used)
        if calls.left < 1:
            break
    return (None, 0.0, 0.0, 0.0, _sc.MAX_ITERATIONS, calls.used)


def _reflected(calls):
    """Stage: the whole solve from the reflected free answer."""
    q_ref = calls.free()[1]
    return None if q_ref is None else calls.run(q_ref)


def _walled(calls):
    """Stage: the wall moved in from where the free answer clears it."""
    q_free, _, depth = calls.free()
    if q_free is None:
        return None
    back = depth + calls.s._margin + WALL_SLACK
    q = q_free
    r = None
    for i in range(1, WALL_STEPS + 1):
        shift = back * (1.0 - i / WALL_STEPS)
        last = i == WALL_STEPS
        r = calls.run(q, cons=None if last else _moved(calls.cons, shift),
                      attempts=None if last else calls.local)  # fmt: skip
        if r is None:
            return None
        if r[4] == _sc.CONVERGED:
            q = r[0]
    return r


def _spread(calls):
    """Stage: spread-out shapes (every joint a sine of its index, phases by the golden
    angle, amplitudes alternating), each solved warm within START_ITERATIONS."""
    s = calls.s
    k = np.arange(1, s._arm.nq + 1)
    r = None
    for j in range(N_STARTS):
        amp = AMPLITUDES[j % len(AMPLITUDES)]
        phase = (PHASE_0 + GOLDEN_ANGLE * j) % (2.0 * math.pi)
        q0 = np.minimum(s._hi, np.maximum(s._lo, amp * s._hi * np.sin(phase * k)))
        r = calls.run(q0, attempts=_START_ATTEMPTS, cap=START_ITERATIONS)
        if r is None or r[4] == _sc.CONVERGED:
            return r
    return r


#: the stages in order
STAGES = (_spread, _reflected, _walled)
