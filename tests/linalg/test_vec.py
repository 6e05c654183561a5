"""Property tests of the vectorisation operators and the quadratic basis."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavgames.errors import NotFiniteError, ShapeError
from uavgames.linalg import (
    commutation_matrix,
    duplication_matrix,
    elimination_matrix,
    quad_basis,
    svec,
    tri_size,
    unsvec,
    unvec,
    unvech,
    vec,
    vech,
)

settings.register_profile("linalg", max_examples=60, deadline=None)
settings.load_profile("linalg")

floats = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
dims = st.integers(1, 6)


def matrices(m, n):
    return arrays(np.float64, (m, n), elements=floats)


@st.composite
def rect(draw):
    m, n = draw(dims), draw(dims)
    return draw(matrices(m, n))


@st.composite
def square(draw):
    n = draw(dims)
    return draw(matrices(n, n))


@st.composite
def symmetric(draw):
    X = draw(square())
    return X + X.T


# ----------------------------------------------------------- explicit values
def test_explicit_values():
    X = np.array([[1.0, 2.0], [3.0, 4.0]])
    np.testing.assert_array_equal(vec(X), [1, 3, 2, 4])
    np.testing.assert_array_equal(vech(X), [1, 3, 4])
    np.testing.assert_array_equal(quad_basis([1.0, 2.0, 3.0]), [1, 2, 3, 4, 6, 9])
    P = np.array([[1.0, 2.0], [2.0, 3.0]])
    np.testing.assert_array_equal(svec(P), [1, 4, 3])
    np.testing.assert_array_equal(unsvec([1, 4, 3]), P)
    np.testing.assert_array_equal(unvech([1, 3, 4]), [[1, 3], [3, 4]])
    P3 = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 5.0], [3.0, 5.0, 6.0]])
    np.testing.assert_array_equal(svec(P3), [1, 4, 6, 4, 10, 6])
    np.testing.assert_array_equal(vech(P3), [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(duplication_matrix(2), [[1, 0, 0], [0, 1, 0], [0, 1, 0], [0, 0, 1]])
    np.testing.assert_array_equal(elimination_matrix(2), [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(
        commutation_matrix(2, 2), [[1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]
    )
    assert [tri_size(n) for n in range(5)] == [0, 1, 3, 6, 10]


# -------------------------------------------------------------- properties
@given(rect())
def test_vec_roundtrip_and_fortran_order(X):
    m, n = X.shape
    v = vec(X)
    assert v.shape == (m * n,)
    np.testing.assert_array_equal(v, X.flatten(order="F"))
    np.testing.assert_array_equal(unvec(v, X.shape), X)


@given(st.data())
def test_vec_of_product_is_kronecker(data):
    m, n, p, q = (data.draw(st.integers(1, 4)) for _ in range(4))
    el = st.floats(-10, 10, allow_nan=False)
    A = data.draw(arrays(np.float64, (m, n), elements=el))
    X = data.draw(arrays(np.float64, (n, p), elements=el))
    B = data.draw(arrays(np.float64, (p, q), elements=el))
    np.testing.assert_allclose(vec(A @ X @ B), np.kron(B.T, A) @ vec(X), atol=1e-8)


@given(symmetric())
def test_vech_duplication_elimination(X):
    n = X.shape[0]
    Dn, Ln = duplication_matrix(n), elimination_matrix(n)
    assert Dn.shape == (n * n, tri_size(n)) and Ln.shape == (tri_size(n), n * n)
    np.testing.assert_array_equal(Dn @ vech(X), vec(X))
    np.testing.assert_array_equal(Ln @ vec(X), vech(X))
    np.testing.assert_array_equal(unvech(vech(X)), X)
    np.testing.assert_array_equal(Ln @ Dn, np.eye(tri_size(n)))
    # Moore-Penrose: D_n^+ vec(X) = vech(X)
    np.testing.assert_allclose(np.linalg.pinv(Dn) @ vec(X), vech(X), atol=1e-9 * (1 + np.abs(X).max()))


@given(square())
def test_elimination_on_any_matrix_takes_lower_triangle(X):
    n = X.shape[0]
    np.testing.assert_array_equal(elimination_matrix(n) @ vec(X), vech(np.tril(X)))
    np.testing.assert_array_equal(vech(X), vech(np.tril(X) + np.tril(X, -1).T))


@given(st.integers(1, 5), st.integers(1, 5), st.data())
def test_commutation(m, n, data):
    A = data.draw(matrices(m, n))
    K = commutation_matrix(m, n)
    np.testing.assert_array_equal(K @ vec(A), vec(A.T))
    np.testing.assert_array_equal(K.T, commutation_matrix(n, m))
    np.testing.assert_array_equal(K @ commutation_matrix(n, m), np.eye(m * n))
    p, q = data.draw(st.integers(1, 3)), data.draw(st.integers(1, 3))
    B = data.draw(matrices(p, q))
    # K_{p,m} (A kron B) K_{n,q} = B kron A
    np.testing.assert_allclose(commutation_matrix(p, m) @ np.kron(A, B) @ commutation_matrix(n, q), np.kron(B, A))


@given(symmetric(), st.data())
def test_quad_basis_svec_identity(P, data):
    n = P.shape[0]
    el = st.floats(-10, 10, allow_nan=False)
    x = data.draw(arrays(np.float64, (n,), elements=el))
    lhs = x @ P @ x
    rhs = quad_basis(x) @ svec(P)
    assert rhs == pytest.approx(lhs, rel=1e-9, abs=1e-9 * (1 + np.abs(P).max() * (1 + x @ x)))
    np.testing.assert_array_equal(unsvec(svec(P)), P)
    # svec = vech with doubled off-diagonals
    r, c = np.triu_indices(n)
    np.testing.assert_array_equal(svec(P), vech(P) * np.where(r == c, 1.0, 2.0))


@given(symmetric(), st.integers(1, 4), st.integers(1, 3))
def test_batched_quad_basis(P, k, j):
    n = P.shape[0]
    rng = np.random.default_rng(k * 10 + j)
    x = rng.standard_normal((k, j, n))
    qb = quad_basis(x)
    assert qb.shape == (k, j, tri_size(n))
    np.testing.assert_allclose(qb @ svec(P), np.einsum("...i,ij,...j->...", x, P, x), rtol=1e-9, atol=1e-6)
    for a in range(k):
        for b in range(j):
            np.testing.assert_array_equal(qb[a, b], quad_basis(x[a, b]))


def test_batched_matrix_operators():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((4, 2, 3, 3))
    S = X + np.swapaxes(X, -1, -2)
    assert vec(X).shape == (4, 2, 9)
    np.testing.assert_array_equal(unvec(vec(X), (3, 3)), X)
    np.testing.assert_array_equal(vec(X)[1, 1], vec(X[1, 1]))
    np.testing.assert_array_equal(vech(S)[2, 0], vech(S[2, 0]))
    np.testing.assert_array_equal(unvech(vech(S)), S)
    np.testing.assert_array_equal(unsvec(svec(S)), S)
    np.testing.assert_array_equal(svec(S)[3, 1], svec(S[3, 1]))


def test_vec_errors():
    with pytest.raises(ShapeError, match="not n\\(n\\+1\\)/2"):
        unvech(np.ones(4))
    with pytest.raises(ShapeError, match="not n\\(n\\+1\\)/2"):
        unsvec(np.ones(5))
    with pytest.raises(ShapeError, match="square"):
        vech(np.ones((2, 3)))
    with pytest.raises(ShapeError, match="square"):
        svec(np.ones((2, 3)))
    with pytest.raises(ShapeError, match="needs 6 entries"):
        unvec(np.ones(5), (2, 3))
    with pytest.raises(ShapeError, match="at least 2"):
        vec(np.ones(3))
    with pytest.raises(NotFiniteError):
        quad_basis([1.0, np.nan])
    with pytest.raises(NotFiniteError):
        vec([[np.inf]])
    with pytest.raises(ShapeError):
        duplication_matrix(-1)
    with pytest.raises(ShapeError):
        commutation_matrix(2.5, 2)
