"""Characteristic roots: Lambert W, time-domain growth rates, the distributed form, tau = 0."""

from __future__ import annotations

import numpy as np
import pytest
from delay_oracles import (
    SEED_GRAPHS,
    assert_same_roots,
    growth_rate,
    lambert_roots,
    newton_multistart,
    simulate_retarded,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import characteristic_roots, rightmost_roots
from uavgames.formation.matrices import formation_matrix
from uavgames.graphs import Digraph

GAINS = BacksteppingGains()


@pytest.mark.parametrize(
    "a, b, tau",
    [(-1.0, -2.0, 1.0), (0.5, -1.0, 1.0), (-1.0, 0.5, 2.0), (0.0, -1.0, 1.5), (-3.0, 2.5, 0.3), (1.0, -3.0, 0.2)],
)
def test_scalar_roots_match_lambert_w(a, b, tau):
    got = rightmost_roots([[a]], [[b]], tau, count=8)
    want = lambert_roots(a, b, tau)
    assert_same_roots(got, want[:12], 1e-10)
    np.testing.assert_allclose(np.sort(got.real)[::-1], want.real[:8], atol=1e-10)


@settings(max_examples=15, deadline=None)
@given(
    a=st.floats(-3, 1, allow_nan=False),
    b=st.floats(-3, 3, allow_nan=False).filter(lambda v: abs(v) > 0.05),
    tau=st.floats(0.05, 3, allow_nan=False),
)
def test_rightmost_root_is_the_rightmost_lambert_branch(a, b, tau):
    got = rightmost_roots([[a]], [[b]], tau, count=2)
    want = lambert_roots(a, b, tau, kmax=5)
    assert abs(got[0].real - want[0].real) <= 1e-8 * (1 + abs(want[0]))


def test_commuting_matrix_case_matches_lambert_per_eigenvalue():
    """A0 = J^c, A1 = beta J^c commute, so the roots are the union over eigenvalues mu of J^c of
    mu + W_k(beta mu tau e^{-mu tau}) / tau (undirected graph (2.58): J^c diagonalisable)."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.58"]), GAINS)
    beta, tau = 0.7, 0.6
    want = np.concatenate([lambert_roots(mu, beta * mu, tau, kmax=4) for mu in np.linalg.eigvals(J)])
    want = want[np.lexsort((-want.imag, -want.real))]
    got = rightmost_roots(J, beta * J, tau, count=10)
    np.testing.assert_allclose(got.real, want.real[:10], atol=1e-9)
    assert_same_roots(got, want[:16], 1e-9)


@pytest.mark.parametrize("tau", [0.8, 1.4])
def test_two_state_roots_match_simulated_growth_rate(tau):
    """Single-agent x axis of (2.48), beta = 1: margin 1.1004 s; 0.8 s decays, 1.4 s grows."""
    J = np.array([[0.0, 1.0], [-4.0, -3.5]])
    r = rightmost_roots(J, J, tau, count=4)
    assert r[2].real < r[0].real - 0.2  # a clear gap to the next pair
    t, X = simulate_retarded(J, J, tau, [1.0, 0.0], 40.0)
    rate = growth_rate(t, X, 15.0, 2 * np.pi / abs(r[0].imag))
    assert abs(rate - r[0].real) < 2e-3
    assert np.sign(rate) == np.sign(r[0].real) == (1 if tau > 1.1 else -1)


def test_four_state_roots_match_simulated_growth_rate_on_both_sides():
    rng = np.random.default_rng(7)
    A0 = rng.standard_normal((4, 4))
    A0 -= (np.max(np.linalg.eigvals(A0).real) + 0.5) * np.eye(4)
    A1 = rng.standard_normal((4, 4))
    for tau, sign in [(0.49, -1), (0.77, 1)]:  # margin of this system: 0.6157 s
        r = rightmost_roots(A0, A1, tau, count=4)
        t, X = simulate_retarded(A0, A1, tau, [1.0, 0.5, -0.3, 0.2], 40.0)
        rate = growth_rate(t, X, 15.0, 2 * np.pi / abs(r[0].imag))
        assert abs(rate - r[0].real) < 3e-3
        assert np.sign(r[0].real) == np.sign(rate) == sign


def test_tau_zero_gives_the_delay_free_eigenvalues():
    rng = np.random.default_rng(1)
    A0, A1 = rng.standard_normal((2, 5, 5))
    ev = np.linalg.eigvals(A0 + A1)
    got = rightmost_roots(A0, A1, 0.0, count=5)
    np.testing.assert_allclose(np.sort(got.real)[::-1], np.sort(ev.real)[::-1], atol=1e-12)
    got_d = rightmost_roots(A0, A1, 0.0, distributed=True, count=5)
    np.testing.assert_allclose(np.sort(got_d.real)[::-1], np.sort(np.linalg.eigvals(A0).real)[::-1], atol=1e-12)


def test_tiny_delay_is_close_to_tau_zero():
    J = np.array([[0.0, 1.0], [-4.0, -3.5]])
    got = rightmost_roots(J, J, 1e-6, count=2)
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(np.linalg.eigvals(2 * J)), atol=1e-4)


# ----------------------------------------------------------------- distributed
def augmented(A0, A1):
    """Naive augmentation z = int_{-tau}^0 x(t+s) ds: [x; z]' = [[A0, A1], [I, 0]] [x; z] - [0; x(t - tau)]."""
    n = A0.shape[0]
    B0 = np.block([[A0, A1], [np.eye(n), np.zeros((n, n))]])
    B1 = np.zeros((2 * n, 2 * n))
    B1[n:, :n] = -np.eye(n)
    return B0, B1


def test_distributed_has_no_spurious_zero_root_but_the_augmentation_does():
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), GAINS)[np.ix_([0, 6, 3, 9], [0, 6, 3, 9])]  # x axis
    tau = 1.5
    got = rightmost_roots(J, J, tau, distributed=True, count=8)
    assert np.min(np.abs(got)) > 0.1
    B0, B1 = augmented(J, J)
    aug = rightmost_roots(B0, B1, tau, count=12)
    zeros = np.abs(aug) < 1e-8
    assert zeros.sum() == 4  # n spurious roots at 0 of the augmentation
    nonzero = aug[~zeros]
    assert_same_roots(nonzero, got, 1e-6)


def test_distributed_roots_match_multistart_newton_on_the_characteristic_function():
    """Single agent (2.33), beta = 1, tau = 1.5: the roots are those of s - mu - mu (1 - e^{-s tau}) / s
    over the eigenvalues mu of J (commuting), found by Newton from a grid of starts (never s = 0)."""
    J = formation_matrix([[1.0]], GAINS)
    tau = 1.5
    found = []
    for mu in np.unique(np.round(np.linalg.eigvals(J), 12)):
        def f(s, mu=mu):
            return s - mu - mu * (1 - np.exp(-s * tau)) / s

        def df(s, mu=mu):
            return 1 - mu * (tau * np.exp(-s * tau) * s - (1 - np.exp(-s * tau))) / s**2

        xs, ys = np.meshgrid(np.linspace(-6, 1, 15), np.linspace(-12, 12, 25) + 0.013)
        found.extend(newton_multistart(f, df, (xs + 1j * ys).ravel()))
    found = np.array(found)
    found = found[np.lexsort((-found.imag, -found.real))]
    got = rightmost_roots(J, J, tau, distributed=True, count=12)
    distinct = np.array([z for i, z in enumerate(got) if all(abs(z - w) > 1e-8 for w in got[:i])])
    assert_same_roots(distinct, found, 1e-9)
    np.testing.assert_allclose(distinct.real, found.real[: len(distinct)], atol=1e-9)


def test_distributed_zero_is_a_root_exactly_when_det_a0_plus_tau_a1_vanishes():
    # x' = x - int_{-1}^0 x: A0 + tau A1 = 0 at tau = 1, so s = 0 is a true root
    r = rightmost_roots([[1.0]], [[-1.0]], 1.0, distributed=True, count=3)
    assert abs(r[0]) < 1e-10
    # at tau = 0.5 it is not
    r = rightmost_roots([[1.0]], [[-1.0]], 0.5, distributed=True, count=3)
    assert np.min(np.abs(r)) > 1e-3


def test_defective_roots_of_the_directed_chain_are_reported_with_multiplicity():
    """(2.59): L + G is a 3x3 Jordan block, so every root is triple (and defective); the single-agent
    system has the same roots, simple."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.59"]), GAINS)
    res = characteristic_roots(J, J, 0.5, count=6)
    assert res.converged
    J1 = formation_matrix([[1.0]], GAINS)
    single = rightmost_roots(J1, J1, 0.5, count=2)  # a conjugate pair
    for z in single:
        assert np.sum(np.abs(res.roots - z) < 1e-9) == 3
