"""delay.roots: gaps found by mutation testing (issue 13 part 2).

The collocation's documented node schedule (``rightmost_roots``: "the number of nodes starts at
max(10, 4 + tau (||A0|| + ||A1||)/10) and grows by 1.5x until the refined rightmost roots agree to
rtol between two levels"; distributed: ``||A0|| + tau ||A1||``), its cap ``MAX_COLLOCATION_SIZE``,
and the roots themselves checked in the characteristic equation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import uavgames.delay.roots as roots_mod
from uavgames.delay import characteristic_roots, rightmost_roots
from uavgames.errors import ConvergenceError

A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])


def _residual(s, tau, distributed):
    c = (1 - np.exp(-s * tau)) / s if distributed else np.exp(-s * tau)
    D = s * np.eye(2) - A0 - c * A1
    return np.linalg.svd(D, compute_uv=False)[-1] / (abs(s) + 3.0)


@pytest.mark.parametrize("tau, distributed", [(0.5, False), (30.0, False), (10.0, True), (2.0, True)])
def test_node_schedule_starts_where_documented(tau, distributed):
    """A dense 2 x 2 (one collocated block).  First level M0 = max(10, ceil(4 + 0.1 tau s)), s = ||A0|| +
    ||A1|| (retarded) or ||A0|| + tau ||A1|| (distributed); these systems settle at the second level,
    ceil(1.5 M0)."""
    s = np.linalg.norm(A0, 2) + np.linalg.norm(A1, 2) * (tau if distributed else 1.0)
    M0 = max(10, math.ceil(4 + 0.1 * tau * s))
    r = characteristic_roots(A0, A1, tau, distributed, count=4, method="general")
    assert r.paths == ("collocation",) and r.converged
    assert r.nodes == (math.ceil(1.5 * M0),)
    for z in r.roots:
        assert _residual(z, tau, distributed) < 1e-10


def test_collocation_cap_from_the_matrix_size(monkeypatch):
    """MAX_COLLOCATION_SIZE = 10 with n = 2: at most 10 // 2 - 1 = 4 intervals; one level there cannot
    confirm the roots (not converged, rightmost_roots raises).  8 // 2 - 1 = 3 < 4 is refused."""
    monkeypatch.setattr(roots_mod, "MAX_COLLOCATION_SIZE", 10)
    r = characteristic_roots(A0, A1, 0.5, count=2, method="general")
    assert r.nodes == (4,) and r.converged is False
    with pytest.raises(ConvergenceError):
        rightmost_roots(A0, A1, 0.5, count=2, method="general")
    monkeypatch.setattr(roots_mod, "MAX_COLLOCATION_SIZE", 8)
    with pytest.raises(ConvergenceError, match="too large"):
        characteristic_roots(A0, A1, 0.5, count=2, method="general")


@pytest.mark.parametrize("distributed", [False, True])
def test_characteristic_matrix_by_hand(distributed):
    from uavgames.delay import characteristic_matrix

    tau, s = 0.7, complex(-0.3, 1.9)
    c = (1 - np.exp(-s * tau)) / s if distributed else np.exp(-s * tau)
    D = characteristic_matrix(A0.tolist(), A1.tolist(), tau, s, distributed)
    np.testing.assert_allclose(D, s * np.eye(2) - A0 - c * A1, rtol=1e-14, atol=1e-14)
    if distributed:  # the removable singularity: -A0 - tau A1 at s = 0
        np.testing.assert_allclose(characteristic_matrix(A0, A1, tau, 0.0, True), -A0 - tau * A1, atol=1e-15)
    with pytest.raises(Exception, match="tau"):
        characteristic_matrix(A0, A1, -1.0, s, distributed)


def test_roots_result_to_dict():
    import json

    r = characteristic_roots(A0, A1, 0.5, count=3, method="general")
    d = r.to_dict()
    assert set(d) == {"roots", "nodes", "max_residual", "converged", "tau", "distributed"}
    assert d["roots"] == [[float(z.real), float(z.imag)] for z in r.roots] and len(d["roots"]) == 3
    assert d["nodes"] == list(r.nodes) and d["max_residual"] == float(np.max(r.residuals))
    assert 0 < d["max_residual"] < 1e-10
    assert d["converged"] is True and d["tau"] == 0.5 and d["distributed"] is False
    json.dumps(d, allow_nan=False)
    assert characteristic_roots(A0, A1, 0.0, count=2).to_dict()["nodes"] == [0]
