"""Theorem 3 (and the seed's 2 s delay) on the seed's own graphs (2.58)-(2.60) and gains."""

from __future__ import annotations

import numpy as np
import pytest
from delay_oracles import SEED_GRAPHS, commuting_margin, jc_eigenvalues

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import (
    beta_max_delay_independent,
    delay_margin,
    rightmost_roots,
    sup_rho,
)
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices
from uavgames.graphs import Digraph

GAINS = BacksteppingGains()  # K1 = diag(2, 2, 3), K2 = diag(1.5, 1.5, 3) (section 2.4.3)

# sup_w |mu / (j w - mu)| = |mu| / |Re mu| for each eigenvalue mu of J^c; expected values
SUP = {"2.58": 2.5679767, "2.59": 8 / 7, "2.60": 8 / 7}
MARGIN = {"2.58": 0.3416590, "2.59": 1.1003774, "2.60": 1.1003774}


@pytest.mark.parametrize("name", sorted(SEED_GRAPHS))
def test_theorem3_fails_on_the_seed_parameters(name):
    d = Digraph(*SEED_GRAPHS[name])
    J = formation_matrix(d, GAINS)
    lg = np.diag(d.lg) if name != "2.58" else np.linalg.eigvals(d.lg)  # chains: L + G triangular
    ev = jc_eigenvalues(lg, GAINS)
    analytic = float(np.max(np.abs(ev) / np.abs(ev.real)))
    s = sup_rho(J, 1.0)
    # (2.59)/(2.60): L + G is a Jordan block, eig(J^c) is good to ~eps^(1/3) / eps^(1/2) only
    tol = {"2.58": 1e-9, "2.59": 1e-4, "2.60": 1e-6}[name]
    assert s.sup_rho == pytest.approx(analytic, rel=tol)
    assert s.sup_rho == pytest.approx(SUP[name], rel=1e-4)
    assert s.limit_at_zero == pytest.approx(1.0, abs=1e-9)  # (-J)^-1 J = -I
    assert s.sup_rho > 1 and not s.delay_independent
    b = beta_max_delay_independent(J)
    assert b.beta_max == pytest.approx(1 / analytic, rel=tol) and b.beta_max < 1
    assert not b.plus_boundary_certified
    # the exact answer: a finite delay margin for beta = 1, so "stable for beta in (-1, 1]
    # independent of delay" is false for the seed's own parameters
    m = delay_margin(J, J)
    assert m.tau == pytest.approx(commuting_margin(ev), rel=1e-9)
    assert m.tau == pytest.approx(MARGIN[name], rel=1e-6)
    assert m.verified_below and m.verified_above


def test_seed_two_second_delay_is_unstable_in_the_seed_form_and_stable_in_the_link_model():
    """Section 2.4.3.3: (2.59) with a 2 s delay.  (2.48) with beta = 1 has a root at 0.0476 + 1.2424j."""
    d = Digraph(*SEED_GRAPHS["2.59"])
    J = formation_matrix(d, GAINS)
    r = rightmost_roots(J, J, 2.0, count=2)
    assert r[0].real == pytest.approx(0.047598, abs=1e-5)
    A0, A1 = physical_delay_matrices(d, GAINS)
    assert rightmost_roots(A0, A1, 2.0, count=2)[0].real < 0


@pytest.mark.parametrize("name", ["2.59", "2.60"])
def test_link_model_on_directed_chains_is_delay_independent(name):
    """A DAG: A1 is strictly block-lower-triangular, so (j w I - A0)^-1 A1 is nilpotent (rho = 0) and the
    roots are the agents' local eigenvalues, independent of tau."""
    A0, A1 = physical_delay_matrices(Digraph(*SEED_GRAPHS[name]), GAINS)
    s = sup_rho(A0, 1.0, A1=A1)
    assert s.sup_rho == 0.0 and s.delay_independent
    assert np.isinf(delay_margin(A0, A1).tau)
    local = np.roots([1.0, 3.5, 4.0])  # x, y axes of an agent with d_i + g_i = 1
    got = rightmost_roots(A0, A1, 2.0, count=1)[0]
    assert np.min(np.abs(local - got)) < 1e-9


def test_link_model_on_the_undirected_graph_is_delay_independent():
    A0, A1 = physical_delay_matrices(Digraph(*SEED_GRAPHS["2.58"]), GAINS)
    s = sup_rho(A0, 1.0, A1=A1)
    assert s.sup_rho == pytest.approx(0.97937, abs=1e-4) and s.delay_independent
    m = delay_margin(A0, A1)
    assert np.isinf(m.tau) and m.delay_independent
    for tau in (2.0, 10.0):
        assert rightmost_roots(A0, A1, tau, count=2)[0].real < 0


def test_beta_just_inside_and_outside_the_certified_range():
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), GAINS)
    bmax = beta_max_delay_independent(J).beta_max  # 0.875 = smallest damping ratio
    assert bmax == pytest.approx(0.875, rel=1e-6)
    assert sup_rho(J, 0.99 * bmax).delay_independent
    assert np.isinf(delay_margin(J, 0.99 * bmax * J).tau)
    assert not sup_rho(J, 1.01 * bmax).delay_independent
    assert np.isfinite(delay_margin(J, 1.01 * bmax * J).tau)


def test_real_eigenvalues_make_beta_one_a_boundary_case_that_holds():
    """With K1 = 1, K2 = 5 every eigenvalue of J^c on (2.60) is real: rho < 1 for w > 0 and rho -> 1 as
    w -> 0, so beta = 1 is certified (2J Hurwitz) and beta = -1 is not (J (1 + beta) = 0)."""
    gains = BacksteppingGains(K1=(1.0, 1.0, 1.0), K2=(5.0, 5.0, 5.0))
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), gains)
    assert np.all(np.abs(np.linalg.eigvals(J).imag) < 1e-6)
    s = sup_rho(J, 1.0)
    assert s.delay_independent and s.boundary and s.omega_peak == 0.0 and s.max_positive_omega < 1
    b = beta_max_delay_independent(J)
    assert b.beta_max == pytest.approx(1.0) and b.plus_boundary_certified and not b.minus_boundary_certified
    assert b.interval == "(-1, 1]"
    assert np.isinf(delay_margin(J, J).tau)
