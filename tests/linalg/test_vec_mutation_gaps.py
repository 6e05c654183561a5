"""Mutation gaps of uavgames.linalg.vec (issue 13): the triangular order n(n+1)/2 -> n for every length
(the empty one and n >= 8 included), and the argument named in each error message."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.errors import NotFiniteError, ShapeError
from uavgames.linalg import commutation_matrix, quad_basis, svec, unsvec, unvec, unvech


def _unvech_by_hand(v, n):
    X = np.zeros((n, n))
    k = 0
    for j in range(n):  # columns of the lower triangle, diagonal included
        for i in range(j, n):
            X[i, j] = X[j, i] = v[k]
            k += 1
    assert k == len(v)
    return X


def _unsvec_by_hand(p, n):
    P = np.zeros((n, n))
    k = 0
    for i in range(n):  # rows of the upper triangle, off-diagonal entries doubled in p
        for j in range(i, n):
            P[i, j] = P[j, i] = p[k] if i == j else p[k] / 2
            k += 1
    assert k == len(p)
    return P


@pytest.mark.parametrize("n", range(0, 16))
def test_every_triangular_length_gives_its_order(n):
    k = n * (n + 1) // 2
    v = np.arange(1.0, k + 1.0)
    np.testing.assert_array_equal(unvech(v), _unvech_by_hand(v, n))
    np.testing.assert_array_equal(unsvec(v), _unsvec_by_hand(v, n))
    assert unvech(v).shape == unsvec(v).shape == (n, n)


def test_non_triangular_lengths_are_rejected():
    tri = {n * (n + 1) // 2 for n in range(30)}
    for k in range(1, 200):
        if k in tri:
            continue
        with pytest.raises(ShapeError, match=rf"^v has length {k}, which is not n\(n\+1\)/2"):
            unvech(np.zeros(k))
        with pytest.raises(ShapeError, match=rf"^p has length {k}, which is not n\(n\+1\)/2"):
            unsvec(np.zeros(k))


def test_the_messages_name_the_argument():
    with pytest.raises(ShapeError, match=r"^v must have at least 1 dimension\(s\)"):
        unvec(1.0, (1, 1))
    with pytest.raises(NotFiniteError, match=r"^v contains NaN"):
        unvec([np.nan], (1, 1))
    with pytest.raises(ShapeError, match=r"^shape entry must be a nonnegative integer, got -1"):
        unvec(np.ones(2), (-1, 2))
    with pytest.raises(ShapeError, match=r"^shape entry must be a nonnegative integer, got 1.5"):
        unvec(np.ones(2), (2, 1.5))
    with pytest.raises(ShapeError, match=r"^v must have at least 1 dimension\(s\)"):
        unvech(2.0)
    with pytest.raises(NotFiniteError, match=r"^v contains NaN"):
        unvech([np.inf])
    with pytest.raises(ShapeError, match=r"^p must have at least 1 dimension\(s\)"):
        unsvec(2.0)
    with pytest.raises(NotFiniteError, match=r"^p contains NaN"):
        unsvec([np.nan])
    with pytest.raises(ShapeError, match=r"^P must be square in its last two axes"):
        svec(np.ones((2, 3)))
    with pytest.raises(ShapeError, match=r"^P must have at least 2 dimension\(s\)"):
        svec(np.ones(3))
    with pytest.raises(ShapeError, match=r"^x must have at least 1 dimension\(s\)"):
        quad_basis(1.0)
    with pytest.raises(NotFiniteError, match=r"^x contains NaN"):
        quad_basis([0.0, np.nan])
    with pytest.raises(ShapeError, match=r"^m must be a nonnegative integer, got 2.5"):
        commutation_matrix(2.5, 2)
    with pytest.raises(ShapeError, match=r"^n must be a nonnegative integer, got -3"):
        commutation_matrix(2, -3)
    with pytest.raises(ShapeError, match=r"^m must be a nonnegative integer, got -1"):
        commutation_matrix(-1, 2)


def test_more_messages_name_the_argument():
    from uavgames.linalg import duplication_matrix, vec, vech

    with pytest.raises(ShapeError, match=r"^X must have at least 2 dimension\(s\)"):
        vec(np.ones(3))
    with pytest.raises(NotFiniteError, match=r"^X contains NaN"):
        vec([[np.nan]])
    with pytest.raises(ShapeError, match=r"^X must be square in its last two axes"):
        vech(np.ones((2, 3)))
    with pytest.raises(ShapeError, match=r"^X must have at least 2 dimension\(s\)"):
        vech(np.ones(3))
    with pytest.raises(ShapeError, match=r"^n must be a nonnegative integer, got -1"):
        duplication_matrix(-1)


def test_integer_input_gives_float_output():
    from uavgames.linalg import vec, vech

    X = np.array([[1, 2], [3, 4]])
    for out in (vec(X), vech(X), svec(X), quad_basis(np.array([1, 2])), unvec(np.array([1, 2]), (1, 2)),
                unvech(np.array([1, 2, 3])), unsvec(np.array([1, 2, 3]))):
        assert out.dtype == np.float64
    # svec doubles the off-diagonal entry; an integer 1 would stay exact, so check a halving too
    np.testing.assert_array_equal(unsvec(np.array([1, 1, 1])), [[1.0, 0.5], [0.5, 1.0]])


def test_size_zero_is_a_valid_order():
    from uavgames.linalg import duplication_matrix, elimination_matrix

    assert duplication_matrix(0).shape == (0, 0)
    assert elimination_matrix(0).shape == (0, 0)
    assert commutation_matrix(0, 3).shape == (0, 0)
    assert unvec(np.zeros(0), (0, 3)).shape == (0, 3)
