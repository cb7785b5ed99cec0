"""The paper's own iteration (method "improved": Alg. 1-2 with the §4.1 limit avoidance,
no local refinement) in the settings of its examples: Table III and Figs. 10-11
(position + pointing, no joint limits, N = 15 sweeps) and Figs. 12-13 (the same with
limit avoidance). What these tests assert is what docs/ARCHITECTURE.md reports ("The
paper's iteration alone"): every status agrees with an independent FK at the paper's
tolerances (0.01 mm, 0.01 deg); the iteration reaches zero error within N = 15 on about half of the
FK-random targets; where it stops short it stops at a fixed point of the sweeps
(more sweeps change nothing), a limit of the method, not of the iteration count.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fk_oracle import errors

from drake_snake import SnakeArm, Status, solve

TOL_P = 1e-5  # 0.01 mm
TOL_O = math.radians(0.01)
N_TABLE_III = 15
COUNT = 60


def paper_arm(limit_deg=None):
    """Table II's arm; ``None``: no joint limits (every yaw and pitch in +-180 deg)."""
    lim = math.pi if limit_deg is None else math.radians(limit_deg)
    return SnakeArm(10, 0.2, 0.0275, -lim, lim)


@pytest.fixture(scope="module")
def targets():
    """FK of joint vectors uniform within +-45 deg: reachable by every arm below."""
    src = paper_arm(45.0)
    rng = np.random.default_rng(20240)
    return [src.fk(q) for q in rng.uniform(src.q_lower, src.q_upper, size=(COUNT, src.nq))]


def check_status(arm, X, r, mode="pointing"):
    """The status says CONVERGED exactly when the independent FK errors are in tolerance."""
    e_p, e_o = errors(arm.link_lengths, r.q, X, mode)
    within = e_p <= TOL_P * (1 + 1e-6) and e_o <= TOL_O * (1 + 1e-6)
    outside = e_p > TOL_P * (1 - 1e-6) or e_o > TOL_O * (1 - 1e-6)
    if r.status is Status.CONVERGED:
        assert within, (e_p, e_o)
    else:
        assert outside, (r.status, e_p, e_o)
    return r.status is Status.CONVERGED


def test_table_iii_setting_zero_error_within_15_sweeps_on_about_half(targets):
    """Table III: position + pointing, no limits, N = 15. The measured rate is 33/60;
    the paper's claim (zero error at N = 15) holds on a subset of the targets."""
    arm = paper_arm()
    converged = 0
    for X in targets:
        r = solve(arm, X, mode="pointing", method="improved", max_iterations=N_TABLE_III)
        assert 1 <= r.iterations <= N_TABLE_III
        converged += check_status(arm, X, r)
    assert converged >= 0.4 * len(targets)


def alg2_sweep(P, X_BT, a):
    """One sweep of Alg. 2 on the joint points of an unlimited arm, written from §2.2 /
    §3.1 again: forward reaching from the target, the rigid rotation about the tip
    that puts the last link along the desired pointing (Fig. 4(b)), backward reaching
    from the base."""
    n = len(a)
    P = P.copy()
    P[n] = X_BT[:3, 3]
    for k in range(n - 1, -1, -1):
        d = P[k] - P[k + 1]
        P[k] = P[k + 1] + a[k] * d / np.linalg.norm(d)
    u = (P[n] - P[n - 1]) / a[n - 1]
    x = X_BT[:3, 0]
    w = np.cross(u, x)
    s = np.linalg.norm(w)
    if s > 1e-15:
        k = w / s
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + s * K + (1.0 - float(u @ x)) * (K @ K)
        P = (P - P[n]) @ R.T + P[n]
    P[0] = 0.0
    for k in range(n):
        d = P[k + 1] - P[k]
        P[k + 1] = P[k] + a[k] * d / np.linalg.norm(d)
    return P


def test_the_misses_end_on_fixed_points_of_the_sweeps(targets):
    """Where the iteration misses (within 1000 sweeps), continuing the sweeps from its
    best answer settles on joint points that one more sweep maps onto themselves,
    with the tip still at least 1 mm off: no iteration count reaches the target from
    there. The full solver (SCFABRIK with its local refinement) solves those targets."""
    arm = paper_arm()
    a = arm.link_lengths
    misses = 0
    for X in targets[:20]:
        r = solve(arm, X, mode="pointing", method="improved", max_iterations=1000)
        if check_status(arm, X, r):
            continue
        misses += 1
        P = arm.joint_points(r.q)
        for _ in range(3000):
            Q = alg2_sweep(P, X, a)
            moved = np.max(np.abs(Q - P))
            P = Q
            if moved < 1e-12:
                break
        assert moved < 1e-10
        assert np.linalg.norm(P[-1] - X[:3, 3]) > 1e-3
        assert check_status(arm, X, solve(arm, X, mode="pointing"))
    assert misses >= 1  # the limit documented in docs/ARCHITECTURE.md


def test_traditional_fabrik_reaches_every_target_without_limits(targets):
    """The segmented baseline (last link along the pointing, FABRIK for the rest) has
    no such fixed points without limits: every target within 50 sweeps."""
    arm = paper_arm()
    for X in targets:
        r = solve(arm, X, mode="pointing", method="fabrik", max_iterations=50)
        assert check_status(arm, X, r)


def test_figs_12_13_limit_avoidance_keeps_the_limits_and_still_reaches(targets):
    """Figs. 12-13: with +-65 deg limits the iteration's answers stay within them (by
    our own comparison with the limits), some reach the target exactly, and at least
    one of those is a target whose unlimited answer bends a joint beyond 65 deg."""
    lim = math.radians(65.0)
    limited, free = paper_arm(65.0), paper_arm()
    reached, beyond = 0, 0
    for X in targets:
        r = solve(limited, X, mode="pointing", method="improved", max_iterations=200)
        assert np.all(np.abs(r.q) <= lim + 1e-12)
        if check_status(limited, X, r):
            reached += 1
            u = solve(free, X, mode="pointing", method="improved", max_iterations=200)
            beyond += u.status is Status.CONVERGED and np.max(np.abs(u.q)) > lim
    assert reached >= 0.15 * len(targets)
    assert beyond >= 1
