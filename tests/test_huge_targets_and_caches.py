"""A target far beyond reach is measured without overflow, and a cache keyed by an
object's id never serves a freed object's entry to a new one."""

import warnings

import numpy as np
import pytest

from drake_snake import SnakeArm, Status, solve
from drake_snake.pipe import Pipe
from drake_snake.reachability import pipe_at


@pytest.mark.parametrize("method", ["scfabrik", "dls"])
@pytest.mark.parametrize("distance", [1e155, 1e200, 1e300])
def test_a_target_beyond_1e154_m_has_a_finite_position_error(method, distance):
    arm = SnakeArm.paper()
    X = np.eye(4)
    X[:3, 3] = [distance, -0.5 * distance, 0.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning either
        res = solve(arm, X, mode="position", method=method, max_iterations=30)
    assert res.status is Status.UNREACHABLE
    assert np.isfinite(res.position_error)
    assert res.position_error == pytest.approx(distance * np.hypot(1.0, 0.5), rel=1e-12)
    assert np.all(np.isfinite(res.q))


def test_pipe_at_never_serves_a_freed_pipe_to_one_that_reuses_its_id(monkeypatch):
    import drake_snake.reachability as reachability

    X_shift = np.eye(4)
    X_shift[0, 3] = -0.3
    old = Pipe([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], 0.1)
    new = Pipe([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]], 0.2)
    # the id a new pipe gets once the old one is freed: the same number for both
    monkeypatch.setattr(reachability, "id", lambda obj: 12345, raising=False)
    np.testing.assert_array_equal(pipe_at(old, X_shift).vertices, old.transformed(X_shift).vertices)
    got = pipe_at(new, X_shift)
    np.testing.assert_array_equal(got.vertices, new.transformed(X_shift).vertices)
    assert got.radius == new.radius
