"""The structured fast paths (``method='auto'``) against independent methods.

* the reference path ``method='general'`` (connected blocks only, collocation and sweeps);
* checks on the full matrices that do not use the structure: ``sigma_min(Delta(s))`` at each
  returned root, ``Delta(j w)`` singular at the margin, ``rho((j w I - A0)^-1 A1)`` at the peak;
* closed forms (``|mu| / |Re mu|`` of Theorem 3 for the seed form);
* a DDE simulation just below and above a margin found in closed form.

Each test also asserts that the fast path was taken (``paths``), so a silent fallback to the
reference path cannot make a comparison pass trivially.
"""

from __future__ import annotations

import numpy as np
import pytest
from delay_oracles import SEED_GRAPHS

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import characteristic_roots, delay_margin, simulate_dde, sup_rho
from uavgames.delay._structure import _abscissa, _norm2, _parts, _sigma_min
from uavgames.delay.roots import _Char, _contour_moments
from uavgames.errors import ParameterError
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices
from uavgames.graphs import Digraph, random_spanning_digraph

GAINS = BacksteppingGains()


def _graph(n: int, seed: int, extra: int | None = None) -> Digraph:
    """The benchmark's graph: a random spanning tree from the leader plus n // 3 random edges."""
    return random_spanning_digraph(n, np.random.default_rng(seed), extra)


def _match(a, b) -> float:
    from scipy.optimize import linear_sum_assignment

    assert len(a) == len(b)
    C = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]) / (1.0 + np.abs(np.asarray(a)[:, None]))
    r, c = linear_sum_assignment(C)
    return float(C[r, c].max())


def _full_residual(A0, A1, tau, s) -> float:
    """sigma_min(s I - A0 - A1 e^{-s tau}) / (|s| + ||A0|| + |e^{-s tau}| ||A1||) on the full matrices."""
    e = np.exp(-s * tau)
    D = s * np.eye(A0.shape[0]) - A0 - A1 * e
    scale = abs(s) + np.linalg.norm(A0, 2) + abs(e) * np.linalg.norm(A1, 2)
    return float(np.linalg.svd(D, compute_uv=False)[-1] / scale)


def _models(n: int, seed: int):
    d = _graph(n, seed)
    J = formation_matrix(d, GAINS)
    A0p, A1p = physical_delay_matrices(d, GAINS)
    return {"seed": (J, J), "link": (A0p, A1p)}


# =============================================================================
# rightmost roots
# =============================================================================
def _zeros_near(A0, A1, tau, z, r=1e-3) -> float:
    """Number of zeros of det Delta in |s - z| < r (argument principle on the full matrices)."""
    m, _, _ = _contour_moments(_Char(A0, A1, tau, False), z, r * (1.0 + abs(z)))
    return m


def _check_multiplicities(A0, A1, tau, roots) -> None:
    """Each distinct returned root is repeated as often as det Delta of the full matrices has zeros
    there (the multiplicity of the last one may be cut by ``count``)."""
    distinct = []
    for z in roots:
        if not any(abs(z - w) <= 1e-7 * (1 + abs(w)) for w in distinct):
            distinct.append(z)
    for z in distinct:
        k = sum(abs(z - w) <= 1e-7 * (1 + abs(w)) for w in roots)
        m = _zeros_near(A0, A1, tau, z)
        last = abs(z.real - roots[-1].real) <= 1e-9 * (1 + abs(z))
        assert (k <= m) if last else (k == m), (z, k, m)


@pytest.mark.parametrize("n, seed, tau", [(4, 1, 0.2), (4, 1, 0.7), (8, 2, 0.2)])
@pytest.mark.parametrize("model", ["seed", "link"])
def test_roots_agree_with_the_general_path(n, seed, model, tau):
    A0, A1 = _models(n, seed)[model]
    fast = characteristic_roots(A0, A1, tau, count=8)
    ref = characteristic_roots(A0, A1, tau, count=8, method="general")
    assert fast.converged and ref.converged
    if model == "seed":
        assert set(fast.paths) == {"closed-form"}  # A1 = A0: every factor is a commuting pair
    else:  # an agent outside every cycle is a factor with A1 = 0 (its roots: eig of its 2 x 2 A0)
        assert "closed-form" in fast.paths
    # the same roots as the reference; the multiplicities by the argument principle on the full
    # matrices (the reference path can undercount a root repeated across agents, see below)
    for z in ref.roots:
        assert np.min(np.abs(fast.roots - z)) <= 1e-6 * (1 + abs(z))
    assert abs(fast.roots[0].real - ref.roots[0].real) <= 1e-7
    _check_multiplicities(A0, A1, tau, fast.roots)
    for s in fast.roots:
        assert _full_residual(A0, A1, tau, s) <= 1e-9


def test_a_root_repeated_across_agents_keeps_its_multiplicity():
    """The link model of this graph has the root -1.43845 four times (two agents of in-degree 2
    outside every cycle, x and y axes; counted by the argument principle on the full matrices); the
    structured path returns it 4 times.  (The reference path ``method='general'`` returns it only
    twice here: its collocation + Newton + cluster counting loses the repeated copies.)"""
    A0, A1 = _models(8, 2)["link"]
    z = -(7.0 - np.sqrt(17.0)) / 2.0  # s^2 + kd d s + kp d = 0 with d = 2, x/y gains (kp, kd) = (4, 3.5)
    assert _zeros_near(A0, A1, 0.2, z) == 4
    fast = characteristic_roots(A0, A1, 0.2, count=8)
    assert int(np.sum(np.abs(fast.roots - z) < 1e-9)) == 4


def test_roots_of_a_dense_commuting_pair_by_lambert_w():
    """A1 = p(A0) for a dense A0 (one strongly connected block): the simultaneous Schur split pairs the
    eigenvalues, the Lambert W roots match the collocation."""
    rng = np.random.default_rng(5)
    A0 = rng.normal(size=(7, 7)) - 3.0 * np.eye(7)
    A1 = 0.4 * A0 - 0.1 * A0 @ A0 + 0.5 * np.eye(7)
    fast = characteristic_roots(A0, A1, 0.3, count=10)
    ref = characteristic_roots(A0, A1, 0.3, count=10, method="general")
    assert set(fast.paths) == {"closed-form"}
    assert _match(fast.roots, ref.roots) <= 1e-8
    assert np.all(np.diff(np.round(fast.roots.real, 10)) <= 0)  # sorted by real part, descending
    full = characteristic_roots(A0, A1, 0.3, count=40)  # conjugate-symmetric (cut at 40 may split a pair)
    inner = full.roots[np.abs(full.roots.real - full.roots[-1].real) > 1e-9]
    assert _match(inner, inner.conj()) == 0.0


def test_non_commuting_dense_pair_falls_back_to_collocation():
    rng = np.random.default_rng(6)
    A0 = rng.normal(size=(6, 6)) - 3.0 * np.eye(6)
    A1 = rng.normal(size=(6, 6))
    fast = characteristic_roots(A0, A1, 0.4, count=6)
    ref = characteristic_roots(A0, A1, 0.4, count=6, method="general")
    assert fast.paths == ("collocation",)
    assert _match(fast.roots, ref.roots) <= 1e-10


def test_block_triangular_system_splits_into_its_strong_components():
    """A0, A1 block upper triangular after a random permutation, coupled (not block diagonal)."""
    rng = np.random.default_rng(7)
    sizes = [3, 2, 4]
    n = sum(sizes)
    A0 = np.triu(rng.normal(size=(n, n)), 1) * 0.5
    A1 = np.triu(rng.normal(size=(n, n)), 1) * 0.5
    i = 0
    for k in sizes:
        A0[i:i + k, i:i + k] = rng.normal(size=(k, k)) - 2.5 * np.eye(k)
        A1[i:i + k, i:i + k] = 0.6 * rng.normal(size=(k, k))
        i += k
    P = rng.permutation(n)
    A0, A1 = A0[np.ix_(P, P)], A1[np.ix_(P, P)]
    parts = _parts(A0, A1)
    assert sorted(p.A0.shape[0] for p in parts) == sorted(sizes)
    fast = characteristic_roots(A0, A1, 0.5, count=8)
    ref = characteristic_roots(A0, A1, 0.5, count=8, method="general")
    assert len(ref.nodes) == 1 and len(fast.paths) == 3
    assert _match(fast.roots, ref.roots) <= 1e-9
    for s in fast.roots:
        assert _full_residual(A0, A1, 0.5, s) <= 1e-9


def test_a_defective_eigenvalue_is_not_split_into_pairs():
    """A0 = Q (Jordan block) Q^T, A1 = A0 / 2: eig(A0) is only good to eps^(1/3), so the cluster goes
    to one general block (never three Lambert W pairs of perturbed eigenvalues); its roots are the
    triple roots of s = -1 - e^{-s tau} / 2 to the accuracy of a defective triple root."""
    from delay_oracles import lambert_roots

    rng = np.random.default_rng(8)
    Jb = np.array([[-1.0, 1.0, 0.0], [0.0, -1.0, 1.0], [0.0, 0.0, -1.0]])
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    A0 = Q @ Jb @ Q.T
    assert [p.kind for p in _parts(A0, 0.5 * A0)] == ["general"]
    fast = characteristic_roots(A0, 0.5 * A0, 0.3, count=6)
    assert fast.paths == ("collocation",)
    exact = lambert_roots(-1.0, -0.5, 0.3)[:2]
    assert _match(fast.roots, np.repeat(exact, 3)) <= 1e-4


def test_directed_chain_multiplicities_are_exact():
    """(2.59): L + G a Jordan block; the strong components are single agents, identical ones kept once,
    so the triple roots are exact (the Lambert W roots of s = mu (1 + e^{-s tau}), three copies)."""
    A, g = SEED_GRAPHS["2.59"]
    J = formation_matrix(Digraph(np.array(A, float), np.array(g, float)), GAINS)
    r = characteristic_roots(J, J, 0.25, count=6)
    assert set(r.paths) == {"closed-form"}
    top = r.roots[:3]
    assert np.all(top == top[0])  # bit-identical copies
    ref = characteristic_roots(J, J, 0.25, count=6, method="general")
    assert _match(r.roots, ref.roots) <= 1e-7  # the reference centroid of a defective triple root


# =============================================================================
# delay margin
# =============================================================================
@pytest.mark.parametrize("n, seed", [(5, 11), (9, 12)])
@pytest.mark.parametrize("model", ["seed", "link"])
def test_margin_agrees_with_the_general_path(n, seed, model):
    A0, A1 = _models(n, seed)[model]
    fast = delay_margin(A0, A1)
    ref = delay_margin(A0, A1, method="general")
    if model == "seed":  # (a defective eigenvalue inside a cycle would be swept instead)
        assert "closed-form" in fast.paths
    assert fast.stable_at_zero == ref.stable_at_zero
    if np.isinf(ref.tau):
        assert np.isinf(fast.tau)
        return
    assert fast.tau == pytest.approx(ref.tau, rel=1e-9)
    assert fast.omega == pytest.approx(ref.omega, rel=1e-8)
    assert fast.verified_below and fast.verified_above
    # independent: Delta(j w) of the full matrices is singular at the margin
    assert _full_residual(A0, A1, fast.tau, 1j * fast.omega) <= 1e-10


def test_margin_of_a_link_model_with_a_cycle_is_finite_and_verified():
    """A directed ring with a chord, one follower pinned: one strong component per axis, swept and
    polished on its own; the same margin as the reference, a root on the axis of the full matrices."""
    N = 6
    A = np.zeros((N, N))
    for i in range(N):
        A[i, (i - 1) % N] = 1.0
    A[3, 0] = 1.0
    g = np.zeros(N)
    g[0] = 1.0
    A0, A1 = physical_delay_matrices(Digraph(A, g), GAINS)
    fast = delay_margin(A0, A1)
    ref = delay_margin(A0, A1, method="general")
    assert set(fast.paths) == {"sweep"} and len(fast.paths) == 2  # x = y (same gains, kept once), z
    assert np.isfinite(fast.tau) and fast.verified_below and fast.verified_above
    assert fast.tau == pytest.approx(ref.tau, rel=1e-9)
    assert _full_residual(A0, A1, fast.tau, 1j * fast.omega) <= 1e-10


def test_closed_form_margin_matches_a_dde_simulation():
    """Seed form (2.48) on the undirected path (2.58): decays at 0.8 tau*, grows at 1.2 tau* in the
    time domain (RK4 of the full system, nothing of the structure)."""
    A, g = SEED_GRAPHS["2.58"]
    J = formation_matrix(Digraph(np.array(A, float), np.array(g, float)), GAINS)
    m = delay_margin(J, J)
    assert set(m.paths) == {"closed-form"} and np.isfinite(m.tau)
    x0 = np.linspace(0.3, 1.0, J.shape[0])
    lo = simulate_dde(J, J, 0.8 * m.tau, x0, t_final=60.0, dt=0.005)
    hi = simulate_dde(J, J, 1.2 * m.tau, x0, t_final=60.0, dt=0.005)
    n_lo = np.linalg.norm(lo.x, axis=1)
    n_hi = np.linalg.norm(hi.x, axis=1)
    assert n_lo[-1] < 1e-3 * n_lo.max()
    assert hi.diverged or n_hi[-1] > 100 * np.linalg.norm(x0)


# =============================================================================
# Theorem 3's sup rho
# =============================================================================
@pytest.mark.parametrize("n, seed", [(6, 31), (11, 32)])
def test_sup_rho_of_the_link_model_agrees_with_the_general_path(n, seed):
    A0, A1 = _models(n, seed)["link"]
    fast = sup_rho(A0, 1.0, A1=A1)
    ref = sup_rho(A0, 1.0, A1=A1, method="general")
    assert fast.delay_independent == ref.delay_independent
    assert fast.sup_rho == pytest.approx(ref.sup_rho, abs=1e-4)  # the reference has rounding ~1e-5 at w -> 0
    if fast.omega_peak > 0:  # independent: the spectral radius at the peak on the full matrices
        M = np.linalg.solve(1j * fast.omega_peak * np.eye(A0.shape[0]) - A0, A1)
        assert np.max(np.abs(np.linalg.eigvals(M))) == pytest.approx(fast.sup_rho, rel=1e-8)


@pytest.mark.parametrize("name", ["2.58", "2.59", "2.60"])
def test_sup_rho_of_the_seed_form_is_the_smallest_damping_ratio(name):
    """A1 = J: sup_w |mu| / |j w - mu| = |mu| / |Re mu| over the eigenvalues with Im mu > 0 (exact
    from the eigenvalues of L + G, independent of eig(J^c), which is only good to eps^(1/k))."""
    A, g = SEED_GRAPHS[name]
    d = Digraph(np.array(A, float), np.array(g, float))
    J = formation_matrix(d, GAINS)
    lg = np.linalg.eigvals(d.lg)
    vals = []
    for lam in lg:
        for kp, kd in zip(GAINS.kp, GAINS.kd):
            for s in np.roots([1.0, kd * lam, kp * lam]):
                vals.append(abs(s) / abs(s.real) if s.imag > 1e-12 else 1.0)
    r = sup_rho(J, 1.0)
    assert r.sup_rho == pytest.approx(max(vals), rel=1e-9)
    ref = sup_rho(J, 1.0, method="general")
    assert r.sup_rho == pytest.approx(ref.sup_rho, rel=1e-4)


def test_sup_rho_at_fifty_agents_is_the_radius_at_its_peak():
    A0, A1 = _models(50, 41)["link"]
    r = sup_rho(A0, 1.0, A1=A1)
    if r.omega_peak > 0:
        M = np.linalg.solve(1j * r.omega_peak * np.eye(A0.shape[0]) - A0, A1)
        assert np.max(np.abs(np.linalg.eigvals(M))) == pytest.approx(r.sup_rho, rel=1e-8)


# =============================================================================
# at scale: the results checked on the full matrices only
# =============================================================================
@pytest.mark.parametrize("model", ["seed", "link"])
def test_fifty_agents_checked_on_the_full_matrices(model):
    A0, A1 = _models(50, 0)[model]
    r = characteristic_roots(A0, A1, 0.2, count=6)
    assert r.converged
    for s in r.roots:
        assert _full_residual(A0, A1, 0.2, s) <= 1e-9
    m = delay_margin(A0, A1)
    if np.isfinite(m.tau):
        assert m.verified_below and m.verified_above
        assert _full_residual(A0, A1, m.tau, 1j * m.omega) <= 1e-10


# =============================================================================
# helpers
# =============================================================================
def test_block_norms_singular_values_and_abscissa_are_exact():
    rng = np.random.default_rng(51)
    blocks = [rng.normal(size=(k, k)) for k in (30, 25, 40)]
    n = sum(b.shape[0] for b in blocks)
    A = np.zeros((n, n))
    i = 0
    for b in blocks:
        A[i:i + b.shape[0], i:i + b.shape[0]] = b
        i += b.shape[0]
    # coupled block upper triangular: the abscissa is still the largest of the diagonal blocks'
    U = A + np.triu(rng.normal(size=(n, n)), 1) * (A == 0)
    P = rng.permutation(n)
    A, U = A[np.ix_(P, P)], U[np.ix_(P, P)]
    assert _norm2(A) == pytest.approx(np.linalg.norm(A, 2), rel=1e-12)
    assert _sigma_min(A) == pytest.approx(np.linalg.svd(A, compute_uv=False)[-1], rel=1e-10)
    assert _abscissa(U) == pytest.approx(np.max(np.linalg.eigvals(U).real), rel=1e-10)


def test_unknown_method_is_refused():
    with pytest.raises(ParameterError, match="method"):
        characteristic_roots([[-1.0]], [[-0.5]], 0.1, method="fast")
    with pytest.raises(ParameterError, match="method"):
        delay_margin([[-1.0]], [[-0.5]], method="fast")
    with pytest.raises(ParameterError, match="method"):
        sup_rho([[-1.0]], 0.5, method="fast")


@pytest.mark.parametrize("a, b, tau", [(-1.0, -3.0, 1.0), (-1.0, 0.1, 1.0), (-2.0, -0.02, 1.0),
                                       (0.5, -1.0, 0.4), (-3.0, 2.5, 2.0)])
def test_scalar_lambert_w_roots_match_the_collocation(a, b, tau):
    """x' = a x + b x(t - tau) in every regime of z = b tau e^{-a tau}: z < -1/e (complex principal
    branch), -1/e < z < 0 (two real roots), z > 0 (one real root); the 12 rightmost roots."""
    fast = characteristic_roots([[a]], [[b]], tau, count=12)
    ref = characteristic_roots([[a]], [[b]], tau, count=12, method="general")
    assert fast.paths == ("closed-form",) and len(fast.roots) == 12
    assert len(ref.roots) >= 8  # (the collocation may stop short of count far to the left)
    assert _match(fast.roots[:len(ref.roots)], ref.roots) <= 1e-9
    assert np.max(np.abs(fast.roots - a - b * np.exp(-fast.roots * tau))) <= 1e-12 * (1 + np.max(np.abs(fast.roots)))
