"""nash's hamiltonian_difference is a *relative* difference, and the suboptimal design's certificate
against the closed-loop identity (4.26) (mutation survivors of hinf/designs, docs/mutation.md)."""

import numpy as np
import pytest

from uavgames.hinf.certificate import certify
from uavgames.hinf.designs import nash, suboptimal
from uavgames.linalg import solve_gare, solve_gare_hamiltonian

from .conftest import random_plant


def test_hamiltonian_difference_is_relative_to_P():
    pl = random_plant(3)
    pl = pl.with_(Q=30.0 * pl.Q, R=30.0 * pl.R, gamma=np.sqrt(30.0) * pl.gamma)  # P scales by 30
    d = nash(pl)
    P = np.asarray(solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma).P)
    H = np.asarray(solve_gare_hamiltonian(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma).P)
    assert np.linalg.norm(P) > 100
    want = np.linalg.norm(H - P) / np.linalg.norm(P)
    assert d.extras["hamiltonian_difference"] == pytest.approx(want, rel=1e-9, abs=1e-300)


def test_suboptimal_full_state_certificate_satisfies_4_26():
    """C = I, K = R^-1 (B'P + L): with P from (4.10), -PBK - K'B'P + K'RK = -PBR^-1B'P + L'R^-1L, so
    P Aw + Aw'P + Q + K'RK - gamma^2 N'N = (4.10) = 0 with the plant's Q (not Q + L'R^-1 L): the
    certificate's (4.26) residual is zero and its closed-loop cost is tr(P X0)."""
    pl = random_plant(4)
    pl = pl.with_(C=np.eye(pl.n))
    L = 0.1 * np.arange(pl.m * pl.n, dtype=float).reshape(pl.m, pl.n)
    d = suboptimal(pl, L)
    hand = certify(pl, d.Kx, d.Nx, d.P)  # plant's Q
    assert hand.residual_4_26 < 1e-12
    assert d.certificate.residual_4_26 < 1e-12
    assert d.certificate.cost_closed_loop == pytest.approx(np.trace(d.P @ pl.X0), rel=1e-10)
