"""§4.2 / §5.3: the pruned link clearance (min_segment_clearance) against the plain one.

The plain computation is every segment's exact largest distance to the polyline
(segment_max_distances, all pieces, no floor), minimised in numpy; the pruned one must
give the same number, bitwise, on random pipes (sharp corners, blended bends, helices,
fine and coarse chords) and random links (inside, crossing the entry plane, before it,
far outside).
"""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import SnakeArm
from drake_snake.gauntlet import generate
from drake_snake.pipe import Pipe
from drake_snake.pipe_clearance import min_segment_clearance, segment_max_distances
from drake_snake.solvers.constraints import exact_clearance, pack_constraints


def _plain(A, B, bore, pipe):
    d = segment_max_distances(
        A, B, pipe.entry_point, pipe.entry_normal, pipe.vertices, pipe.directions,
        pipe.piece_lengths,
    )  # fmt: skip
    return float(np.min(bore - d))


def _fast(A, B, bore, pipe):
    return float(
        min_segment_clearance(
            A,
            B,
            bore,
            pipe.entry_point,
            pipe.entry_normal,
            pipe.vertices,
            pipe.directions,
            pipe.piece_lengths,
        )  # fmt: skip
    )


def _random_pipe(rng):
    kind = rng.integers(4)
    if kind == 0:  # a helix sampled densely (hundreds of pieces)
        t = np.linspace(0.0, rng.uniform(2.0, 9.0), int(rng.integers(50, 300)))
        r = rng.uniform(0.2, 0.6)
        pts = np.c_[t * rng.uniform(0.05, 0.3), r * np.cos(t), r * np.sin(t)]
        return Pipe(pts, rng.uniform(0.08, 0.2))
    n = int(rng.integers(2, 7))
    pts = np.cumsum(rng.normal(size=(n, 3)) * rng.uniform(0.2, 1.0), axis=0)
    blend = 0.0 if kind == 1 else rng.uniform(0.05, 0.3)
    tol = 10.0 ** rng.uniform(-5, -2)
    while True:
        try:
            return Pipe(pts, rng.uniform(0.05, 0.3), blend, chord_tolerance=tol)
        except ValueError:  # corner arcs too long for the segments: a smaller blend
            blend *= 0.5


def _random_links(rng, pipe, n):
    """n consecutive links near the centerline, with a scatter that reaches the wall and
    beyond; some start before the entry plane."""
    V = pipe.vertices
    start = V[rng.integers(len(V))] + rng.normal(scale=0.1, size=3)
    steps = rng.normal(size=(n, 3))
    steps *= rng.uniform(0.05, 0.4) / np.linalg.norm(steps, axis=1, keepdims=True)
    if rng.random() < 0.3:
        start = pipe.entry_point - 0.3 * pipe.entry_normal
        steps += 0.2 * pipe.entry_normal
    P = np.vstack([start, start + np.cumsum(steps, axis=0)])
    return np.ascontiguousarray(P[:-1]), np.ascontiguousarray(P[1:])


def test_pruned_clearance_is_the_plain_one_bitwise():
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(150):
        pipe = _random_pipe(rng)
        for _ in range(8):
            n = int(rng.integers(1, 13))
            A, B = _random_links(rng, pipe, n)
            bore = pipe.radius - rng.uniform(0.0, 0.04, n)
            plain, fast = _plain(A, B, bore, pipe), _fast(A, B, bore, pipe)
            assert fast == plain or (np.isinf(plain) and fast == plain), (plain, fast)
            checked += np.isfinite(plain)
    assert checked > 500  # most cases had a link past the entry plane


@pytest.mark.parametrize("index", [0, 1, 2, 3, 4, 7, 13])
def test_exact_clearance_on_gauntlet_pipes_matches_the_plain_one(index):
    """Random paper-arm configurations in gauntlet pipes (elbows, S-bends, double
    bends, helices, straight): the solver's exact clearance is the plain minimum."""
    gp = generate(seed=3, count=max(8, index + 1))[index]
    pipe = gp.pipe()
    arm = SnakeArm.paper()
    cons = pack_constraints(arm, pipe, None, 0.005)
    rng = np.random.default_rng(index)
    bore = pipe.radius - arm.link_radii
    for _ in range(60):
        q = rng.uniform(-0.5, 0.5, arm.nq) * rng.uniform(0.0, 1.0)
        P = np.ascontiguousarray(arm.joint_points(q))
        plain = _plain(np.ascontiguousarray(P[:-1]), np.ascontiguousarray(P[1:]), bore, pipe)
        assert exact_clearance(P, cons) == plain


def test_no_link_past_the_entry_plane_is_inf():
    pipe = Pipe([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]], 0.14)
    A = np.array([[-1.0, 0.0, 0.0], [-0.5, 0.1, 0.0]])
    B = np.array([[-0.5, 0.1, 0.0], [-0.2, 0.0, 0.0]])
    assert _fast(A, B, np.full(2, 0.1), pipe) == np.inf
