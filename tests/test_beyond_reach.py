"""A target beyond the arm's reach (§3: the stretch towards it) from a warm start: the
answer is the best configuration found, never the start left as it was. From curled
starts the solve must come at least as near the target as the cold start's stretch,
measured here by an independent FK; the status says UNREACHABLE; the physical bound
(the distance to the target less the arm's length) holds."""

import numpy as np
import pytest
from test_oracles import task_errors

from drake_snake import SnakeArm, Solver, Status

DIRECTIONS = np.array([[1.0, 0.0, 0.0], [0.8, 0.6, 0.0], [0.6, -0.3, 0.74], [0.9, 0.1, -0.42]])


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_a_warm_start_beyond_reach_stretches_at_least_as_far_as_a_cold_one(mode, rng):
    arm = SnakeArm.paper()
    solver = Solver(arm, mode=mode)
    length = float(np.sum(arm.link_lengths))
    for d in DIRECTIONS:
        d = d / np.linalg.norm(d)
        for distance in (1.05 * length, 25.0 * length):
            X = np.eye(4)
            X[:3, 3] = distance * d
            # the tool x axis along the direction, so that pointing and pose can be met
            # by the straightest arm towards it
            y = np.cross([0.0, 0.0, 1.0], d)
            y = y / np.linalg.norm(y) if np.linalg.norm(y) > 1e-9 else np.array([0.0, 1.0, 0.0])
            X[:3, :3] = np.column_stack([d, y, np.cross(d, y)])
            cold = solver.solve(X)
            e_cold = task_errors(arm, cold.q, X, mode)[0]
            for _ in range(3):
                q0 = rng.uniform(0.6, 1.0) * rng.choice([-1.0, 1.0], arm.nq) * arm.q_upper
                res = solver.solve(X, q0=q0)
                assert res.status is Status.UNREACHABLE
                e_p = task_errors(arm, res.q, X, mode)[0]
                assert e_p >= distance - length - 1e-9
                assert e_p <= e_cold + 1e-9, (mode, d, distance, e_p, e_cold)
                assert not np.array_equal(res.q, q0)
