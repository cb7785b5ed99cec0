"""The baselines that apply to a SerialChain: damped least squares on the chain's own
Jacobian, its answers checked by the chain's FK; the Hooke-only methods refused by
name."""

from __future__ import annotations

import numpy as np
import pytest

from drake_snake import Solver
from drake_snake.chain import SerialChain
from drake_snake.solvers.solver import CHAIN_METHODS


def alternating_chain(n=12, link=0.06):
    """Single-axis joints ``link`` apart, each frame rolled 90 deg about x from the last."""
    X = np.tile(np.eye(4), (n, 1, 1))
    roll = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    for j in range(1, n):
        X[j, :3, :3] = roll
        X[j, 0, 3] = link
    X_JT = np.eye(4)
    X_JT[0, 3] = link
    return SerialChain(X, np.tile([0.0, 0.0, 1.0], (n, 1)), X_JT, 0.02, -1.0, 1.0)


@pytest.mark.parametrize("mode", ["position", "pointing", "pose"])
def test_dls_solves_a_chain_checked_by_its_fk(mode):
    chain = alternating_chain()
    solver = Solver(chain, mode=mode, method="dls")
    rng = np.random.default_rng(3)
    ok = 0
    for _ in range(20):
        X = chain.fk(rng.uniform(chain.q_lower, chain.q_upper))
        res = solver.solve(X if mode != "position" else X[:3, 3])
        assert res.method == "dls" and chain.within_limits(res.q)
        got = chain.fk(res.q)
        err_p = float(np.linalg.norm(got[:3, 3] - X[:3, 3]))
        assert res.position_error == pytest.approx(err_p, abs=1e-12)
        if res.success:
            assert err_p <= 1e-5
            if mode == "pose":
                cos = (np.trace(X[:3, :3].T @ got[:3, :3]) - 1.0) / 2.0
                assert np.arccos(min(1.0, cos)) <= np.radians(0.0101)
            elif mode == "pointing":
                assert got[:3, 0] @ X[:3, 0] >= np.cos(np.radians(0.0101))
        ok += res.success
    assert ok >= 18


@pytest.mark.parametrize("method", ["fabrik", "improved", "two_layer"])
def test_the_hooke_methods_refuse_a_chain_naming_those_that_apply(method):
    with pytest.raises(ValueError, match=r"Hooke modules only.*'scfabrik', 'dls'"):
        Solver(alternating_chain(), mode="pose", method=method)
    assert CHAIN_METHODS == ("scfabrik", "dls")
