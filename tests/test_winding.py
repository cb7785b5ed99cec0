"""drake_snake.winding: the pieces of paper §3.2 (Eq. 4-5, Figs. 5-7) on an arm, checked
against their definitions by numpy, and the search (Eq. 2-3) against its promise."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import SnakeArm, solve
from drake_snake import winding as W


def _rolled(X, roll):
    c, s = np.cos(roll), np.sin(roll)
    out = np.array(X, dtype=float)
    out[:3, :3] = out[:3, :3] @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return out


@pytest.fixture(scope="module")
def case():
    arm = SnakeArm.paper()
    q_shape = np.radians(
        [20, -10, 15, -20, 10, 15, -10, 25, -20, 10, -15, -5, 10, -20, 20, 10, -5, 15, 10, -10]
    )
    return arm, _rolled(arm.fk(q_shape), np.radians(45.0))


@pytest.mark.parametrize("theta", [0.0, 0.8, -2.5])
def test_one_winding_is_eq_4_5_and_figs_5_7(case, theta):
    arm, X_BT = case
    w = W.wind(arm, X_BT, theta)
    n, R = arm.n_modules, W.WINDING_RADIUS
    # Eq. 4: each virtual link is the real link shortened by its chord; the tapered ends
    # (base joint and last link on the axis) keep their full length
    alpha = theta / n
    rho = np.array([R if 0 < i < n - 1 else 0.0 for i in range(n + 1)])
    chord2 = rho[:-1] ** 2 + rho[1:] ** 2 - 2 * rho[:-1] * rho[1:] * np.cos(alpha)
    np.testing.assert_allclose(w.virtual_lengths, np.sqrt(arm.link_lengths**2 - chord2))
    np.testing.assert_allclose(
        np.linalg.norm(np.diff(w.virtual_points, axis=0), axis=1), w.virtual_lengths
    )
    # the virtual arm meets the tool point, and its last link the pointing
    np.testing.assert_allclose(w.virtual_points[-1], X_BT[:3, 3], atol=1e-6)
    last = w.virtual_points[-1] - w.virtual_points[-2]
    assert np.degrees(np.arccos(last @ X_BT[:3, 0] / np.linalg.norm(last))) < 1e-3
    # Eq. 5 / Figs. 5-6: each wound joint is rho_i off the virtual joint, normal to the
    # virtual link leaving it; the ends sit on the axis
    offsets = w.wound_points - w.virtual_points
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), rho, atol=1e-12)
    links = np.diff(w.virtual_points, axis=0)
    for i in range(n + 1):
        k = min(i, n - 1)
        assert abs(offsets[i] @ links[k]) < 1e-9
    # the wound real arm: exact, within its limits, its roll error measured by FK
    assert arm.within_limits(w.q)
    roll = W.roll_about_x(arm.fk(w.q)[:3, :3], X_BT[:3, :3])
    assert w.roll_error == pytest.approx(roll, abs=1e-9)


def test_the_winding_turns_the_roll(case):
    arm, X_BT = case
    # over the search's range the roll this target misses (45 deg at theta = 0 before
    # the winding) is wound away
    rolls = [W.wind(arm, X_BT, t).roll_error for t in np.radians([0.0, 360.0, 720.0])]
    assert np.ptp(rolls) > np.radians(30.0), np.degrees(rolls)


def test_the_search_finds_the_roll_and_solve_refines_it(case):
    arm, X_BT = case
    start = abs(W.wind(arm, X_BT, 0.0).roll_error)
    found = W.search(arm, X_BT)
    assert found.found and 0 < found.evaluations <= W._va.WINDING_EVALS_MAX
    assert abs(found.roll_error) < start
    assert abs(found.roll_error) < np.radians(1.0)
    assert found.roll_error == pytest.approx(
        abs(W.roll_about_x(arm.fk(found.q)[:3, :3], X_BT[:3, :3])), abs=1e-9
    )
    refined = solve(arm, X_BT, q0=found.q)
    assert refined.success


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(theta=float("nan")), "theta"),
        (dict(theta=0.0, radius=0.0), "radius must be positive"),
        (dict(theta=0.0, q_virtual=np.zeros(3)), "q_virtual"),
        (dict(theta="1"), "theta must be a number"),
    ],
)
def test_bad_winding_arguments_are_value_errors_naming_them(case, kwargs, match):
    arm, X_BT = case
    with pytest.raises(ValueError, match=match):
        W.wind(arm, X_BT, **kwargs)


def test_bad_arms_targets_and_search_ranges_are_value_errors(case):
    arm, X_BT = case
    with pytest.raises(ValueError, match="arm must be a SnakeArm"):
        W.search("paper", X_BT)
    with pytest.raises(ValueError, match="fixed base"):
        W.search(SnakeArm.paper(feed_range=(0.0, 1.0)), X_BT)
    bad = X_BT.copy()
    bad[:3, :3] *= 2.0
    with pytest.raises(ValueError, match="orthonormal"):
        W.wind(arm, bad, 0.0)
    with pytest.raises(ValueError, match="step must be positive"):
        W.search(arm, X_BT, step=0.0)
    with pytest.raises(ValueError, match="step must be positive"):
        W.search(arm, X_BT, step=1e-9)  # an unbounded walk
