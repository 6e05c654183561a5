"""delay._cheb and delay._common against independent oracles (issue 13, mutation review of the small modules).

Oracles:

* ``cheb``: the nodes are ``cos(pi k / M)``; the differentiation matrix is exact on every polynomial of degree
  <= M (its derivative by ``numpy.polynomial``); the corner entries ``D[0, 0] = -D[M, M] = (2 M^2 + 1) / 6``
  (Trefethen, Spectral Methods in MATLAB, Thm 6.1).
* ``clencurt``: the weights integrate every polynomial of degree <= M exactly (``int_{-1}^1 x^k dx`` by hand),
  and the end weights are ``1 / (M^2 - 1)`` (M even) or ``1 / M^2`` (M odd) (Trefethen, ch. 12).
* ``phi1`` / ``dphi1``: the integrals ``int_0^1 e^{-z t} dt`` and ``-int_0^1 t e^{-z t} dt`` by scipy's quad.
* ``_common``: orderings, components and copy counts written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
import scipy.linalg as sla
from scipy.integrate import quad

from uavgames.delay._cheb import cheb, clencurt, dphi1, phi1
from uavgames.delay._common import (
    _as_real_scalar,
    _blocks,
    _one_float,
    _pair,
    _sorted_desc,
    lowest_in_component,
    validate_tau,
)
from uavgames.errors import DelayError, NotFiniteError, ShapeError

# =============================================================================
# _cheb
# =============================================================================


@pytest.mark.parametrize("M", [1, 2, 3, 4, 5, 8, 11, 16])
def test_cheb_nodes_and_exact_differentiation_of_polynomials(M):
    x, D = cheb(M)
    assert x.shape == (M + 1,) and D.shape == (M + 1, M + 1)
    np.testing.assert_allclose(x, np.cos(np.pi * np.arange(M + 1) / M), rtol=0, atol=1e-15)
    assert x[0] == 1.0 and x[M] == -1.0
    rng = np.random.default_rng(M)
    for deg in range(M + 1):
        c = rng.standard_normal(deg + 1)
        exact = P.polyval(x, P.polyder(c))
        np.testing.assert_allclose(D @ P.polyval(x, c), exact, rtol=0, atol=1e-12 * M * M * (1 + np.abs(c).sum()))
    corner = (2.0 * M * M + 1.0) / 6.0
    assert D[0, 0] == pytest.approx(corner, rel=1e-12) and D[M, M] == pytest.approx(-corner, rel=1e-12)


@pytest.mark.parametrize("M", [1, 2, 3, 4, 5, 6, 7, 10, 13, 20])
def test_clencurt_integrates_polynomials_of_degree_m_exactly(M):
    x, _ = cheb(M)
    w = clencurt(M)
    assert w.shape == (M + 1,)
    for k in range(M + 1):
        exact = (1.0 - (-1.0) ** (k + 1)) / (k + 1)
        assert float(w @ x**k) == pytest.approx(exact, abs=1e-13)
    end = 1.0 / (M * M - 1) if M % 2 == 0 else 1.0 / (M * M)
    assert w[0] == pytest.approx(end, rel=1e-14) and w[M] == pytest.approx(end, rel=1e-14)
    assert np.all(w > 0)


def test_clencurt_of_small_orders_is_trapezoid_and_simpson():
    np.testing.assert_allclose(clencurt(1), [1.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(clencurt(2), [1 / 3, 4 / 3, 1 / 3], rtol=1e-15)


@pytest.mark.parametrize("fn", [cheb, clencurt])
def test_cheb_and_clencurt_need_one_interval(fn):
    with pytest.raises(ValueError, match="M >= 1"):
        fn(0)


_GX, _GW = np.polynomial.legendre.leggauss(60)


def _quad_complex(f):
    """``int_0^1 f`` by 60-point Gauss-Legendre (exact to rounding for ``e^{-z t}``, ``|z| <= 10``), checked
    against scipy's quad on the real part."""
    t = 0.5 * (_GX + 1.0)
    val = complex(0.5 * np.sum(_GW * f(t)))
    ref = quad(lambda u: f(u).real, 0.0, 1.0, epsabs=1e-13, epsrel=1e-12)[0]
    assert abs(val.real - ref) <= 1e-11 * max(1.0, abs(ref))
    return val


ZS = [0.0, 1e-6, 0.1, -0.3, 0.2 + 0.3j, 0.49j, -0.49, 0.499 + 0.01j, 0.51, -0.5 - 0.1j, 1.2 - 0.7j, 3.0 + 4.0j,
      -2.5, 10j, 1.49, -1.45j]


@pytest.mark.parametrize("z", ZS)
def test_phi1_is_the_integral_of_exp_minus_z_t(z):
    exact = _quad_complex(lambda t: np.exp(-z * t))
    got = phi1(z)
    assert isinstance(got, complex)
    assert abs(got - exact) <= 1e-13 * max(1.0, abs(exact))


@pytest.mark.parametrize("z", ZS)
def test_dphi1_is_minus_the_integral_of_t_exp_minus_z_t(z):
    exact = -_quad_complex(lambda t: t * np.exp(-z * t))
    got = dphi1(z)
    assert isinstance(got, complex)
    assert abs(got - exact) <= 1e-12 * max(1.0, abs(exact))


def test_phi1_and_dphi1_at_zero_and_real_input():
    assert phi1(0) == 1.0 and dphi1(0) == -0.5
    assert phi1(2) == pytest.approx((1 - math.exp(-2)) / 2, rel=1e-15)
    assert dphi1(2) == pytest.approx((math.exp(-2) * 3 - 1) / 4, rel=1e-14)


# =============================================================================
# _common: scalars, pairs, ordering
# =============================================================================


@pytest.mark.parametrize("value, want", [(2.5, 2.5), ([3], 3.0), ([[-4]], -4.0), (np.float32(0.5), 0.5), (True, 1.0),
                                         (np.array([[7.25]]), 7.25)])
def test_one_float_returns_the_single_value(value, want):
    got = _one_float(value, ValueError("no"), "shape {shape}")
    assert type(got) is float and got == want


def test_one_float_raises_the_given_errors():
    err = KeyError("not a number")
    with pytest.raises(KeyError) as info:
        _one_float("abc", err, "shape {shape}")
    assert info.value is err
    with pytest.raises(KeyError):
        _one_float(object(), err, "{shape}")
    with pytest.raises(ShapeError, match=r"^got \(2,\)$"):
        _one_float([1.0, 2.0], err, "got {shape}")
    with pytest.raises(ShapeError, match=r"^got \(0,\)$"):
        _one_float([], err, "got {shape}")


def test_as_real_scalar():
    assert _as_real_scalar("gamma", [1.5]) == 1.5 and type(_as_real_scalar("gamma", 2)) is float
    with pytest.raises(NotFiniteError, match="gamma must be finite"):
        _as_real_scalar("gamma", math.inf)
    with pytest.raises(NotFiniteError, match="gamma"):
        _as_real_scalar("gamma", math.nan)
    with pytest.raises(ShapeError, match="gamma must be a real number"):
        _as_real_scalar("gamma", "x")
    with pytest.raises(ShapeError, match=r"gamma must be a scalar.*\(3,\)"):
        _as_real_scalar("gamma", [1, 2, 3])


def test_validate_tau_uses_the_given_name_and_keeps_zero():
    assert validate_tau(0) == 0.0 and validate_tau(-0.0) == 0.0
    with pytest.raises(DelayError, match=r"^tau = -1 s is negative"):
        validate_tau(-1.0)
    with pytest.raises(DelayError, match=r"^tau must be a number"):
        validate_tau("x")
    with pytest.raises(DelayError, match="^tau_hi "):
        validate_tau(-1.0, "tau_hi")
    with pytest.raises(DelayError, match="^tau_hi is NaN"):
        validate_tau(math.nan, "tau_hi")
    with pytest.raises(DelayError, match="^tau_hi is infinite"):
        validate_tau(-math.inf, "tau_hi")
    with pytest.raises(ShapeError, match=r"^tau_hi must be a scalar delay.*\(2,\)"):
        validate_tau([1.0, 2.0], "tau_hi")


def test_pair_checks_and_returns_float_matrices():
    A0, A1 = _pair([[1, 2], [3, 4]], [[0, 1], [1, 0]])
    assert A0.dtype == np.float64 and A1.dtype == np.float64
    np.testing.assert_array_equal(A0, [[1, 2], [3, 4]])
    np.testing.assert_array_equal(A1, [[0, 1], [1, 0]])
    with pytest.raises(ShapeError, match=r"A1 must have the same shape as A0 \(2x2\) but has shape 2x3"):
        _pair(np.eye(2), np.ones((2, 3)))
    with pytest.raises(ShapeError, match=r"3x2"):
        _pair(np.eye(2), np.ones((3, 2)))
    with pytest.raises(ShapeError, match="^A0 is empty"):
        _pair(np.zeros((0, 0)), np.zeros((0, 0)))
    # each check names its matrix
    with pytest.raises(ShapeError, match="^A0 must be square"):
        _pair(np.ones((2, 3)), np.eye(2))
    with pytest.raises(ShapeError, match="^A1 must be a 2-D matrix"):
        _pair(np.eye(2), np.ones(3))
    with pytest.raises(NotFiniteError, match="^A0 contains NaN"):
        _pair([[np.nan]], [[1.0]])
    with pytest.raises(NotFiniteError, match="^A1 contains NaN"):
        _pair([[1.0]], [[np.inf]])


def test_sorted_desc_by_real_part_then_imaginary_part():
    z = [1 - 1j, -2, 1 + 1j, 3 + 0j, 1 + 1e-13 + 0.5j, -2 + 2j, 0.5j]
    got = _sorted_desc(z)
    assert got.dtype == np.complex128
    # 1 - 1j, 1 + 1j and 1 + 1e-13 + 0.5j tie in the real part rounded to 10 digits: larger Im first
    want = [3, 1 + 1j, 1 + 1e-13 + 0.5j, 1 - 1j, 0.5j, -2 + 2j, -2]
    np.testing.assert_array_equal(got, np.array(want, dtype=complex))
    # a real-part difference above the rounding wins over the imaginary part
    np.testing.assert_array_equal(_sorted_desc([1 + 5j, 1 + 1e-9 - 5j]), [1 + 1e-9 - 5j, 1 + 5j])
    real = _sorted_desc(np.array([[2.0, 1.0], [3.0, 0.0]]))
    assert real.dtype == np.complex128
    np.testing.assert_array_equal(real, [3, 2, 1, 0])
    one = _sorted_desc([2.0])
    assert one.dtype == np.complex128 and one.tolist() == [2.0]
    # real parts equal to 10 decimals are a tie (a conjugate pair computed 3e-11 apart): Im > 0 first
    np.testing.assert_array_equal(_sorted_desc([1 + 3e-11 - 1j, 1 + 1j]), [1 + 1j, 1 + 3e-11 - 1j])
    e = _sorted_desc([])
    assert e.size == 0 and e.dtype == np.complex128


# =============================================================================
# _common: blocks and components
# =============================================================================


def _perm_block_diag(blocks, perm):
    A = sla.block_diag(*blocks)
    return A[np.ix_(perm, perm)], perm


def test_blocks_are_the_connected_components_with_copy_counts():
    B = np.array([[-1.0, 2.0], [-3.0, -4.0]])
    C = np.array([[-5.0]])
    E = np.array([[-1.0, 0.5, 0.0], [0.0, -2.0, 0.7], [0.3, 0.0, -3.0]])
    # four diagonal blocks: B, C, B, E (B twice); A1 couples nothing across blocks
    A0 = np.zeros((8, 8))
    A0[0:2, 0:2] = B
    A0[2, 2] = C[0, 0]
    A0[3:5, 3:5] = B
    A0[5:8, 5:8] = E
    A1 = np.zeros((8, 8))
    A1[0, 1] = A1[3, 4] = 0.25
    A1[5, 7] = -0.5
    perm = np.array([5, 0, 3, 2, 6, 1, 4, 7])  # keeps the order inside each block
    A0p, A1p = A0[np.ix_(perm, perm)], A1[np.ix_(perm, perm)]
    blocks = _blocks(A0p, A1p)
    assert len(blocks) == 3 and sum(b.copies * b.idx.size for b in blocks) == 8
    seen = sorted((b.idx.size, b.copies) for b in blocks)
    assert seen == [(1, 1), (2, 2), (3, 1)]
    for b in blocks:
        np.testing.assert_array_equal(b.A0, A0p[np.ix_(b.idx, b.idx)])
        np.testing.assert_array_equal(b.A1, A1p[np.ix_(b.idx, b.idx)])
        assert np.all(np.diff(b.idx) > 0)
        orig = sorted(perm[b.idx].tolist())  # the original indices of this block
        assert orig in ([0, 1], [3, 4], [2], [5, 6, 7])
    # a permutation that reorders a copy inside its block makes it a different block
    swap = np.array([1, 0, 2, 3, 4, 5, 6, 7])
    assert len(_blocks(A0[np.ix_(swap, swap)], A1[np.ix_(swap, swap)])) == 4
    # the spectra of the blocks, with copies, are the spectrum of A0
    ev = np.concatenate([np.repeat(np.linalg.eigvals(b.A0), b.copies) for b in blocks])
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(np.linalg.eigvals(A0)), atol=1e-12)


def test_blocks_with_a_different_delayed_matrix_are_not_copies():
    A0 = np.kron(np.eye(2), np.array([[-1.0, 1.0], [0.0, -2.0]]))
    A1 = np.zeros((4, 4))
    A1[0, 0] = 0.5
    blocks = _blocks(A0, A1)
    assert len(blocks) == 2 and all(b.copies == 1 for b in blocks)
    A1[2, 2] = 0.5
    (b,) = _blocks(A0, A1)
    assert b.copies == 2 and b.idx.tolist() == [0, 1]


def test_blocks_of_a_delayed_coupling_only_join_the_component():
    A0 = np.diag([-1.0, -2.0, -3.0])
    A1 = np.zeros((3, 3))
    A1[2, 0] = 1.0  # couples 0 and 2 (a delayed link), 1 alone
    blocks = _blocks(A0, A1)
    assert sorted(b.idx.tolist() for b in blocks) == [[0, 2], [1]]


def test_strong_blocks_of_a_block_triangular_system():
    # 0 -> 1 -> 2 (a chain, no cycle), 3 <-> 4 (a cycle through A1), 4 -> 0
    A0 = np.diag([-1.0, -2.0, -3.0, -4.0, -5.0])
    A0[1, 0] = A0[2, 1] = 1.0
    A0[0, 4] = 0.5
    A1 = np.zeros((5, 5))
    A1[3, 4] = A1[4, 3] = 0.2
    weak = _blocks(A0, A1)
    assert len(weak) == 1 and weak[0].idx.tolist() == [0, 1, 2, 3, 4]
    strong = _blocks(A0, A1, strong=True)
    assert sorted(b.idx.tolist() for b in strong) == [[0], [1], [2], [3, 4]]
    # det(s I - A0 - c A1) is the product over the strong blocks (block triangular after a permutation)
    s, c = 0.3 + 0.7j, 0.4 - 0.2j
    full = np.linalg.det(s * np.eye(5) - A0 - c * A1)
    prod = np.prod([np.linalg.det(s * np.eye(b.idx.size) - b.A0 - c * b.A1) ** b.copies for b in strong])
    assert abs(full - prod) <= 1e-12 * abs(full)


def test_strong_blocks_with_equal_scalars_are_copies():
    A0 = np.array([[-1.0, 0.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, -1.0]])  # a chain of three equal scalars
    (b,) = _blocks(A0, np.zeros((3, 3)), strong=True)
    assert b.copies == 3 and b.A0.tolist() == [[-1.0]] and b.idx.tolist() == [0]


def test_lowest_in_component():
    i = np.array([1, 3, 4])
    j = np.array([3, 5, 2])
    assert lowest_in_component(6, i, j) == [0, 1, 2, 1, 2, 1]
    assert lowest_in_component(3, np.array([], int), np.array([], int)) == [0, 1, 2]
    assert lowest_in_component(4, np.array([3.0]), np.array([0.0])) == [0, 1, 2, 0]
    assert lowest_in_component(1, [0], [0]) == [0]
