"""delay.roots: ``characteristic_roots``' defaults, its ``count`` check, the ``tau = 0`` result and the
dropped count of the closed-form path (issue 13: mutation testing of the math core).

Oracles: ``tau = 0`` turns the DDE into the ODE ``x' = (A0 + A1) x`` (retarded) or ``x' = A0 x``
(distributed, the integral over an empty window), so the roots are the eigenvalues, and
``Delta(s)`` evaluated here (with ``c = 1`` or ``c = tau = 0``) is singular at each of them; the residual
of every root in ``det Delta`` computed here.
"""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.delay import characteristic_roots
from uavgames.errors import ParameterError

A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])


def test_defaults_count_six_and_roots_of_det_delta():
    r = characteristic_roots(A0, A1, 0.5)
    assert len(r.roots) == 6 and r.converged and r.tau == 0.5 and r.distributed is False
    for s in r.roots:
        D = s * np.eye(2) - A0 - np.exp(-0.5 * s) * A1
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-10 * (1 + abs(s))


def test_default_max_nodes_is_120():
    # tau = 1000: the first level wants far more than 120 intervals and is cut to 120
    r = characteristic_roots(A0, A1, 1000.0)
    assert r.nodes == (120,) and r.converged is False
    assert characteristic_roots(A0, A1, 1000.0, max_nodes=121).nodes == (121,)


@pytest.mark.parametrize("count", [0, -1, True, False, 2.0, "3"])
def test_count_must_be_a_positive_integer(count):
    with pytest.raises(ParameterError):
        characteristic_roots(A0, A1, 0.5, count=count)


@pytest.mark.parametrize("count", [1, 2, np.int64(3)])
def test_small_positive_counts_are_accepted(count):
    r = characteristic_roots(A0, A1, 0.5, count=count)
    assert len(r.roots) == int(count)


@pytest.mark.parametrize("distributed", [False, True])
def test_zero_delay_gives_the_eigenvalues_with_their_residuals(distributed):
    r = characteristic_roots(A0, A1, 0.0, distributed, count=4)
    A = A0 if distributed else A0 + A1
    want = np.sort_complex(np.linalg.eigvals(A))[::-1]
    np.testing.assert_allclose(np.sort_complex(r.roots)[::-1], want, atol=1e-14)
    assert r.nodes == (0,) and r.converged is True and r.dropped == 0
    assert r.tau == 0.0 and type(r.tau) is float
    assert r.distributed is distributed
    assert np.all(r.residuals < 1e-14)
    # the residual is the one of Delta at tau = 0, evaluated here
    c = 0.0 if distributed else 1.0
    for s, res in zip(r.roots, r.residuals):
        D = s * np.eye(2) - A0 - c * A1
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-13


def test_closed_form_path_drops_nothing():
    # a scalar is a commuting pair: Lambert W, no collocation
    r = characteristic_roots(np.array([[-1.0]]), np.array([[-2.0]]), 1.0)
    assert r.paths == ("closed-form",) and r.dropped == 0
    assert r.distributed is False


def _dist_residual(s, A0m, A1m, tau):
    c = (1 - np.exp(-s * tau)) / s
    D = s * np.eye(len(A0m)) - A0m - c * A1m
    scale = abs(s) + np.linalg.norm(A0m, 2) + abs(c) * np.linalg.norm(A1m, 2)
    return np.linalg.svd(D, compute_uv=False)[-1] / scale


@pytest.mark.parametrize("method", ["auto", "general"])
def test_distributed_result_and_its_residuals(method):
    """Distributed, both paths: flagged distributed, every residual is the one of the distributed
    Delta (written here) and tiny; a retarded Delta at these roots is far from singular."""
    r = characteristic_roots(A0, A1, 2.0, True, count=4, method=method)
    assert r.distributed is True and r.paths == ("collocation",) and r.nodes[0] >= 10
    assert np.all(np.isfinite(r.residuals)) and np.all(r.residuals < 1e-12)
    for s, res in zip(r.roots, r.residuals):
        assert _dist_residual(s, A0, A1, 2.0) < 1e-12
        D = s * np.eye(2) - A0 - np.exp(-2.0 * s) * A1
        assert np.linalg.svd(D, compute_uv=False)[-1] > 1e-3


def test_closed_form_result_fields():
    r = characteristic_roots(np.array([[-1.0]]), np.array([[-2.0]]), 1.0, count=3)
    assert r.nodes == (0,)
    assert np.all(np.isfinite(r.residuals)) and np.all(r.residuals < 1e-13)


def test_dropped_candidates_of_decoupled_blocks_add_up():
    """Two decoupled dense 2 x 2 blocks: each is collocated on its own, so the full system's dropped
    count is the sum of the counts of the two blocks solved separately (both non-zero here)."""
    P0, P1 = np.array([[-0.422, 0.214], [0.217, 2.118]]), np.array([[-1.112, -0.378], [2.043, 0.647]])
    Q0, Q1 = np.array([[-0.291, 1.439], [0.0, 0.324]]), np.array([[0.952, -0.301], [1.437, -0.633]])
    tau = 0.4
    dp = characteristic_roots(P0, P1, tau, count=6, method="general").dropped
    dq = characteristic_roots(Q0, Q1, tau, count=6, method="general").dropped
    assert dp > 0 and dq > 0
    B0 = np.zeros((4, 4))
    B1 = np.zeros((4, 4))
    B0[:2, :2], B1[:2, :2], B0[2:, 2:], B1[2:, 2:] = P0, P1, Q0, Q1
    r = characteristic_roots(B0, B1, tau, count=6, method="general")
    assert r.paths == ("collocation", "collocation")
    assert r.dropped == dp + dq
