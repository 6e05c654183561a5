"""The fields of a design and of its iteration record, against an independent GARE solution
(SciPy's ARE on the stacked indefinite form): mutation survivors of hinf/designs (docs/mutation.md)."""

import math

import numpy as np
import scipy.linalg as sla

from uavgames.hinf.designs import nash, suboptimal

from .conftest import random_plant


def _scipy_P(pl, Q=None):
    Baug = np.hstack([pl.B, pl.D])
    Raug = sla.block_diag(pl.R, -pl.gamma**2 * np.eye(pl.p))
    return sla.solve_continuous_are(pl.A, Baug, pl.Q if Q is None else Q, Raug)


def _check_record_and_fields(pl, d, P, F):
    G = pl.D.T @ P / pl.gamma**2  # worst-case disturbance w = G x (4.31 before C+)
    np.testing.assert_allclose(d.G, G, atol=1e-9 * max(1.0, np.abs(G).max()))
    np.testing.assert_allclose(d.Nx, G @ pl.Cplus @ pl.C, atol=1e-9 * max(1.0, np.abs(G).max()))
    assert d.iterations == 1 and d.converged is True and d.feedback == "y"
    assert isinstance(d.history, tuple) and len(d.history) == 1
    rec = d.history[0]
    assert rec.k == 0 and math.isinf(rec.step)
    np.testing.assert_allclose(rec.F, F, atol=1e-9 * max(1.0, np.abs(F).max()))
    np.testing.assert_allclose(rec.K, F @ pl.Cplus, atol=1e-9 * max(1.0, np.abs(F).max()))
    np.testing.assert_allclose(rec.N, G @ pl.Cplus, atol=1e-9 * max(1.0, np.abs(G).max()))
    assert rec.cost == np.float64(rec.cost) and abs(rec.cost - np.trace(P @ pl.X0)) <= 1e-9 * abs(np.trace(P @ pl.X0))
    assert set(rec.extra) == {"gare_residual"} and 0 <= rec.extra["gare_residual"] <= 1e-10


def test_nash_design_fields_and_record():
    pl = random_plant(3)
    d = nash(pl)
    P = _scipy_P(pl)
    F = np.linalg.solve(pl.R, pl.B.T @ P)
    assert d.method == "nash"
    _check_record_and_fields(pl, d, P, F)
    assert set(d.extras) == {"gare_residual", "hamiltonian_difference"}
    assert 0 <= d.extras["hamiltonian_difference"] <= 1e-8
    assert d.extras["gare_residual"] == d.history[0].extra["gare_residual"]


def test_suboptimal_design_fields_record_and_theorem5_residual():
    pl = random_plant(4)
    L = 0.1 * np.arange(pl.m * pl.n, dtype=float).reshape(pl.m, pl.n)
    d = suboptimal(pl, L)
    QL = pl.Q + L.T @ np.linalg.solve(pl.R, L)
    P = _scipy_P(pl, QL)
    Fe = np.linalg.solve(pl.R, pl.B.T @ P + L)
    assert d.method == "suboptimal"
    _check_record_and_fields(pl, d, P, Fe)
    assert set(d.extras) == {"gare_residual", "theorem5_residual", "L_norm"}
    assert d.extras["L_norm"] == np.linalg.norm(L)
    res5 = np.linalg.norm(Fe @ pl.Cplus @ pl.C - Fe) / np.linalg.norm(Fe)
    assert abs(d.extras["theorem5_residual"] - res5) <= 1e-8 * max(res5, 1e-12) + 1e-12
