"""Model-based designs: Nash gains (4.30)-(4.31), Theorem 5, Algorithms 1-2, certificates."""

import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.errors import NotStabilizingError, RankDeficientError, RiccatiError
from uavgames.hinf.certificate import l2_gain, l2_gain_hamiltonian, performance_output
from uavgames.hinf.designs import alg1, alg2, nash, suboptimal
from uavgames.hinf.plant import make_plant
from uavgames.linalg import gare_residual, solve_gare_hamiltonian, solve_lyapunov
from uavgames.models import f16_lateral as f16m

from .conftest import random_plant


def _bare_scipy_gare(pl):
    """Independent: SciPy's ARE on the stacked indefinite form, no checks of ours."""
    Baug = np.hstack([pl.B, pl.D])
    Raug = sla.block_diag(pl.R, -pl.gamma**2 * np.eye(pl.p))
    return sla.solve_continuous_are(pl.A, Baug, pl.Q, Raug)


def test_f16_nash_alg1_alg2_agree_with_independent_solvers(f16, f16_nash):
    P_scipy = _bare_scipy_gare(f16)
    P_ham = solve_gare_hamiltonian(f16.A, f16.B, f16.Q, f16.R, f16.D, f16.gamma).P
    K_ref = np.linalg.solve(f16.R, f16.B.T @ P_scipy) @ f16.Cplus
    designs = [f16_nash, alg1(f16), alg1(f16, variant="newton"), alg2(f16)]
    for d in designs:
        assert np.max(np.abs(d.K - K_ref)) <= 1e-8, d.method
        assert np.max(np.abs(d.N - f16.D.T @ P_scipy @ f16.Cplus / f16.gamma**2)) <= 1e-8
        assert np.linalg.norm(d.P - P_ham) <= 1e-8 * np.linalg.norm(P_ham)
        assert gare_residual(f16.A, f16.B, f16.Q, f16.R, d.P, f16.D, f16.gamma) <= 1e-12
        assert d.converged
    # Kleinman iterations converge fast from the seed's F0 (4.60)
    assert all(d.iterations <= 10 for d in designs[1:])


def test_f16_difference_from_printed_4_58_and_4_59(f16_nash):
    """The seed rounds to 4 decimals; ours differ by more than rounding (recorded in seed-notes, H12)."""
    dK = np.abs(f16_nash.K - f16m.K_NASH_SEED)
    dN = np.abs(f16_nash.N - f16m.N_NASH_SEED)
    assert 4.0e-3 < dK.max() < 4.2e-3
    assert np.unravel_index(np.argmax(dK), dK.shape) == (1, 2)  # K[2,3]: ours -0.1029, seed -0.1070
    assert 5e-5 < dN.max() < 6e-5  # N[2,3]: ours -0.00034, printed -0.0004
    assert np.all(dK > 5e-5)  # no entry agrees with the printed digits ...
    rel = np.linalg.norm(f16_nash.K - f16m.K_NASH_SEED) / np.linalg.norm(f16m.K_NASH_SEED)
    assert 2e-3 < rel < 3e-3  # ... but the matrices agree to 0.25 %
    # same signs and the same size everywhere: a slightly different computation, not another design
    assert np.all(np.sign(f16_nash.K) == np.sign(f16m.K_NASH_SEED))


def test_f16_certificate(f16, f16_nash):
    c = f16_nash.certificate
    assert c.stable and c.stable_worst_case
    assert c.max_real_eig < -0.7 and c.max_real_eig_worst_case < -0.7
    assert c.sufficient_condition and c.sufficient_condition_theorem6
    assert c.assumption3 and c.assumption4 and c.assumption5
    assert c.l2_gain < f16.gamma and c.l2_gain_below_gamma
    assert c.cost == pytest.approx(np.trace(f16_nash.P))
    # the certified loop is the output feedback u = -K y, not the state feedback u = -F x
    assert np.allclose(f16_nash.Kx, f16_nash.K @ f16.C)
    assert not np.allclose(f16_nash.Kx, f16_nash.F)
    assert np.allclose(f16_nash.F @ f16.Cplus, f16_nash.K)


def test_l2_gain_python_control_vs_hamiltonian_bisection(f16, f16_nash):
    loops = [(f16.A - f16.B @ f16_nash.Kx, f16.D, performance_output(f16.Q, f16.R, f16_nash.Kx)),
             (f16.A - f16.B @ f16_nash.F, f16.D, performance_output(f16.Q, f16.R, f16_nash.F))]
    for seed in range(3):
        pl = random_plant(seed)
        d = nash(pl)
        loops.append((pl.A - pl.B @ d.F, pl.D, performance_output(pl.Q, pl.R, d.F)))
    for A, Bw, Cz in loops:
        g1 = l2_gain(A, Bw, Cz)
        g2 = l2_gain_hamiltonian(A, Bw, Cz)
        assert g1 == pytest.approx(g2, rel=1e-7)
    assert l2_gain(np.array([[1.0]]), np.eye(1), np.eye(1)) == float("inf")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_plants_state_feedback_nash_bounds_l2_gain_and_algorithms_agree(seed):
    pl = random_plant(seed)
    d = nash(pl)
    # bounded-real lemma: the state-feedback Nash loop has L2 gain < gamma (Theorem 6)
    g = l2_gain(pl.A - pl.B @ d.F, pl.D, performance_output(pl.Q, pl.R, d.F))
    assert g < pl.gamma
    for other in (alg1(pl), alg1(pl, variant="newton"), alg2(pl), alg1(pl.with_(F0=None))):
        assert np.linalg.norm(other.F - d.F) <= 1e-8 * np.linalg.norm(d.F)


def test_seed_one_half_in_algorithm_1_is_what_makes_the_fixed_point_the_gare():
    """(4.33) has no -gamma^2 N'N term; with it, the 1/2 of A_k is needed.  Dropping the 1/2
    converges to the GARE at gamma / sqrt(2) (seed-notes, H2)."""
    pl = random_plant(3, factor=2.0)
    A, B, D, Q, R, g = pl.A, pl.B, pl.D, pl.Q, pl.R, pl.gamma
    F = np.array(pl.F0)
    N = np.zeros((pl.p, pl.n))
    P_old = np.zeros((pl.n, pl.n))
    for _ in range(300):
        P = solve_lyapunov(A - B @ F + D @ N, Q + F.T @ R @ F)  # no 1/2
        F = np.linalg.solve(R, B.T @ P)
        N = D.T @ P / g**2
        if np.linalg.norm(P - P_old) < 1e-13 * np.linalg.norm(P):
            break
        P_old = P
    P_half_gamma = solve_gare_hamiltonian(A, B, Q, R, D, g / np.sqrt(2)).P
    P_seed = alg1(pl).P
    assert np.linalg.norm(P - P_half_gamma) <= 1e-8 * np.linalg.norm(P_half_gamma)
    assert np.linalg.norm(P - P_seed) > 1e-3 * np.linalg.norm(P_seed)
    assert gare_residual(A, B, Q, R, P_seed, D, g) <= 1e-12


def test_suboptimal_theorem5(f16, f16_nash):
    s0 = suboptimal(f16)
    assert np.allclose(s0.K, f16_nash.K, atol=1e-12)
    # Remark 8: with L = 0, K C != R^-1 B'P (B'P is not in the row space of C) -> (4.9) is not exact
    assert s0.extras["theorem5_residual"] > 1e-3
    # with full-state output (C = I) the identity is exact
    s_full = suboptimal(f16.with_(C=np.eye(6)))
    assert s_full.extras["theorem5_residual"] <= 1e-12
    # a non-zero L: P solves (4.10) and K = R^-1 (B'P + L) C+
    L = 0.1 * np.ones((2, 6))
    sL = suboptimal(f16, L)
    P = sL.P
    res = (P @ f16.A + f16.A.T @ P - P @ f16.B @ np.linalg.solve(f16.R, f16.B.T @ P) + f16.Q
           + P @ f16.D @ f16.D.T @ P / f16.gamma**2 + L.T @ np.linalg.solve(f16.R, L))
    assert np.linalg.norm(res) <= 1e-9 * np.linalg.norm(P)
    assert np.allclose(sL.K, np.linalg.solve(f16.R, f16.B.T @ P + L) @ f16.Cplus)


def test_theorem7_stationarity_4_26_holds_only_when_C_plus_C_is_identity(f16, f16_nash):
    """(4.30)-(4.31) with P from (4.14) satisfy (4.26) only if C+ C = I (seed-notes, H4)."""
    assert f16_nash.certificate.residual_4_26 > 1e-6
    assert f16_nash.certificate.cost_closed_loop > 1.05 * f16_nash.certificate.cost
    full = nash(f16.with_(C=np.eye(6)))
    assert full.certificate.residual_4_26 <= 1e-12
    assert full.certificate.cost_closed_loop == pytest.approx(full.certificate.cost, rel=1e-9)


def test_non_stabilizing_F0_raises(f16):
    pl = random_plant(0)
    assert np.max(np.linalg.eigvals(pl.A).real) > 0
    for fn in (alg1, alg2):
        with pytest.raises(NotStabilizingError, match="stabiliz"):
            fn(pl, np.zeros((pl.m, pl.n)))
    with pytest.raises(NotStabilizingError):
        alg1(f16, -3 * f16.F0)


def test_gamma_at_or_below_gamma_star_raises(f16):
    low = f16.with_(gamma=0.03)
    with pytest.raises(RiccatiError, match=r"gamma\* = 0\.0371"):
        nash(low)
    for fn in (alg1, alg2):
        with pytest.raises(RiccatiError, match="gamma"):
            fn(low)


def test_C_without_full_row_rank_raises(f16):
    C = np.vstack([f16.C, f16.C[:1]])
    with pytest.raises(RankDeficientError, match="full row rank"):
        make_plant(f16.A, f16.B, C, f16.D, f16.Q, f16.R, f16.gamma)
    with pytest.raises(RankDeficientError):
        f16.with_(C=np.vstack([f16.C[:3], 2 * f16.C[:1]]))
