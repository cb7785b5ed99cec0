"""track()'s dense path when a waypoint is a jump (§4.2, Alg. 4's continuity): the
tool path cannot be followed in bounded steps, so the arm either moves to the new
solution in bounded, clear joint-space increments ("off_path") or, when such a move
would cut an obstacle, holds its configuration ("held", not converged).

Each case jumps between two random configurations of a 3- or 5-module arm; the
obstacle is a half-space that clears both ends by about 5 mm while the straight joint-space
move between them would cut it (found by a seeded search, then fixed here). Every
figure is checked with the test-side FK and half-space distance of fk_oracle.
"""

import math

import numpy as np
import pytest
from fk_oracle import errors, half_space_clearance, tool_pose

from drake_snake import SnakeArm, track
from drake_snake.solvers import Obstacles
from drake_snake.tracking import MAX_JOINT_STEP

LIMIT = math.radians(60.0)
#: (modules, q at the first waypoint, q whose tool pose is the second, plane normal,
#: plane offset along it (m))
JUMPS = [
    (
        5,
        [0.003, -0.027, -0.581, -0.685, 0.676, -0.417, -0.538, -0.006, -0.147, -0.263],
        [-0.46, 0.153, -0.331, 0.571, 0.555, 0.718, -0.52, 0.448, 0.177, -0.66],
        [-0.7668, 0.6391, 0.0599],
        -0.24365,
    ),
    (
        5,
        [0.639, -0.643, 0.009, -0.356, 0.702, -0.576, -0.33, -0.121, 0.485, -0.672],
        [-0.637, 0.484, -0.383, 0.57, 0.311, 0.1, 0.523, -0.258, -0.728, 0.591],
        [-0.9669, -0.2286, -0.1135],
        -0.15351,
    ),
    (
        3,
        [0.599, 0.574, 0.274, -0.062, 0.265, 0.534],
        [0.032, -0.544, -0.519, 0.311, -0.129, -0.3],
        [-0.9488, -0.2951, 0.1124],
        -0.21174,
    ),
]


@pytest.fixture(params=range(len(JUMPS)), ids=lambda i: f"jump{i}")
def jump(request):
    n, qa, qb, normal, level = JUMPS[request.param]
    arm = SnakeArm(n, 0.1, 0.01, [-LIMIT, -LIMIT], [LIMIT, LIMIT])
    targets = []
    for q in (qa, qb):
        R, p = tool_pose(arm.link_lengths, q)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, p
        targets.append(X)
    normal = np.array(normal) / np.linalg.norm(normal)
    return arm, np.array(qa), np.array(targets), normal * level, normal


def _clearance(arm, q, point, normal):
    return half_space_clearance(arm.link_lengths, arm.link_radii, q, [point], [normal], [-1])


def _steps(path):
    return np.max(np.abs(np.diff(path, axis=0)), axis=1)


def test_the_jump_in_free_space_is_made_in_bounded_joint_steps(jump):
    arm, qa, X, _, _ = jump
    res = track(arm, X, q0=qa)
    assert res.events[1] == "off_path" and not res.tracked[1]
    assert res.results[1].success
    e_p, e_o = errors(arm.link_lengths, res.results[1].q, X[1], "pose")
    assert e_p <= 1e-5 and e_o <= math.radians(0.01)
    # the first waypoint is q0 itself; from there on every step is bounded
    np.testing.assert_allclose(res.path[0], qa, atol=1e-9)
    assert np.all(_steps(res.path) <= MAX_JOINT_STEP + 1e-12)
    np.testing.assert_array_equal(res.path[res.path_index[1]], res.results[1].q)


def test_a_jump_through_an_obstacle_is_held_clear(jump):
    arm, qa, X, point, normal = jump
    assert _clearance(arm, qa, point, normal) >= 0.004  # about 5 mm (rounded inputs)
    res = track(arm, X, q0=qa, obstacles=Obstacles(points=[point], normals=[normal]))
    # every configuration the arm passes through stays clear, every step bounded
    assert min(_clearance(arm, q, point, normal) for q in res.path) >= -1e-9
    assert np.all(_steps(res.path) <= MAX_JOINT_STEP + 1e-12)
    held = res.results[1]
    assert res.events[1] == "held" and not held.success and not res.tracked[1]
    np.testing.assert_allclose(held.q, qa, atol=1e-9)
    e_p, e_o = errors(arm.link_lengths, qa, X[1], "pose")
    assert held.position_error == pytest.approx(e_p, rel=1e-9)
    assert held.orientation_error == pytest.approx(e_o, rel=1e-9, abs=1e-12)
