"""delay.roots: the candidates dropped by ``_refine`` (both sources: Newton and the clusters), and the
level-to-level settling of ``_block_roots`` (issue 13: mutation testing of the math core).

Oracles: the roots of ``s = -1 - 2 e^{-s}`` (Lambert W, complex only) and of the real factor
``s = -1 + 0.2 e^{-s}`` (brentq); a candidate far to the right of every root cannot converge near
itself (Newton jumps across, more than 0.1 (1 + |c|) away).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

import uavgames.delay.roots as R
from uavgames.delay import characteristic_roots

R0 = complex(-1.0 + lambertw(-2.0 * np.exp(1.0), 0))
R1 = complex(-1.0 + lambertw(-2.0 * np.exp(1.0), 1))


def test_refine_counts_dropped_candidates_of_newton_and_of_the_clusters():
    ch = R._Char(np.array([[-1.0]]), np.array([[-2.0]]), 1.0, False)
    # 2 far candidates (Newton leaves their disc) + a second candidate on R0 (merged by its cluster)
    cand = np.array([60.0, 55.0, R0, R0 + 1e-9, R0.conjugate(), R1, R1.conjugate()])
    out, dropped = R._refine(ch, cand, 6)  # the duplicate counts 2 before it is merged
    assert dropped == 3
    want = [R0, R0.conjugate(), R1, R1.conjugate()]
    assert len(out) == 4 and all(abs(z - w) < 1e-13 for z, w in zip(out, want))
    # the clusters alone
    out, dropped = R._refine(ch, np.array([R0, R0 + 1e-9, R1]), 6)
    assert dropped == 1 and len(out) == 4
    # Newton alone
    out, dropped = R._refine(ch, np.array([60.0, R0, R1]), 4)
    assert dropped == 1 and len(out) == 4


def test_match_err_scaling_is_one_plus_modulus():
    a = np.array([3.0 + 4.0j, 0.5])  # |a| = 5 and 0.5
    b = np.array([0.5 + 1e-3, 3.0 + 4.0j + 6e-3])
    assert R._match_err(a, b) == pytest.approx(max(6e-3 / 6.0, 1e-3 / 1.5), rel=1e-9)
    a = np.array([0.5 + 0.0j])
    assert R._match_err(a, a + 3e-3) == pytest.approx(3e-3 / 1.5, rel=1e-9)


def test_settled_roots_satisfy_the_characteristic_equation():
    """A 2 x 2 block coupling the two factors weakly (collocated): every returned root is a zero of
    det Delta (evaluated here), and the rightmost real one matches brentq on the real line."""
    A0 = np.array([[-1.0, 0.0], [0.0, -1.0]])
    A1 = np.array([[-2.0, 1e-3], [0.0, 0.2]])
    res = characteristic_roots(A0, A1, 1.0, count=5, method="general")
    assert res.converged
    for s in res.roots:
        D = s * np.eye(2) - A0 - np.exp(-s) * A1
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-10 * (1 + abs(s))
    r = brentq(lambda s: s + 1 - 0.2 * np.exp(-s), -2.0, 0.0, xtol=1e-15)
    assert any(abs(z - r) < 1e-12 for z in res.roots)
    assert any(abs(z - R0) < 1e-12 for z in res.roots)
