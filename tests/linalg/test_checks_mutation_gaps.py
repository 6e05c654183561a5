"""Mutation gaps of uavgames.linalg.checks (issue 13): the symmetry / PSD / PD rules at their boundaries
(rtol forwarded, ``max(1, |w|)`` and ``|w|`` scales, exact zeros, empty and 1 x 1 matrices), the argument named
in each message, scalars as vectors and size-1 arrays as scalars, and the empty spectrum."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from uavgames.errors import NotFiniteError, NotPositiveDefiniteError, ShapeError
from uavgames.linalg import (
    as_positive_scalar,
    as_vector,
    is_hurwitz,
    require_pd,
    require_psd,
    spectral_abscissa,
)
from uavgames.linalg.checks import is_psd, require_symmetric


# ------------------------------------------------------------------------------- conversions
def test_a_scalar_is_a_vector_of_length_one():
    x = as_vector("x", 3)
    assert x.shape == (1,) and x.dtype == np.float64 and x[0] == 3.0
    assert as_vector("x", 3.0, 1).tolist() == [3.0]


def test_vector_messages_name_the_argument():
    with pytest.raises(ShapeError, match=r"^x has complex entries"):
        as_vector("x", [1j, 0.0])
    with pytest.raises(ShapeError, match=r"^x must be a numeric array"):
        as_vector("x", ["a"])
    with pytest.raises(NotFiniteError, match=r"^x contains NaN or infinity at index \(1,\)"):
        as_vector("x", [0.0, np.nan])


def test_a_size_one_array_is_a_scalar():
    assert as_positive_scalar("g", [2.5]) == 2.5
    assert as_positive_scalar("g", [[2.5]]) == 2.5
    with pytest.raises(ShapeError, match=r"^g has complex entries"):
        as_positive_scalar("g", 1j)


def test_spectral_abscissa_of_the_empty_matrix():
    assert spectral_abscissa(np.zeros((0, 0))) == -np.inf
    assert is_hurwitz(np.zeros((0, 0)))
    with pytest.raises(ShapeError, match=r"^A must be square but has shape 2x3"):
        spectral_abscissa(np.ones((2, 3)))


# -------------------------------------------------------------------------------- symmetry
def test_symmetry_message_states_the_relative_asymmetry():
    # X = [[1, 1], [0, 1]]: ||X - X'|| / ||X|| = sqrt 2 / sqrt 3 = 0.816
    X = np.array([[1.0, 1.0], [0.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(NotPositiveDefiniteError) as exc:
            require_psd("Q", X)
    assert str(exc.value) == ("Q must be symmetric but ||Q - Q'||/||Q|| = 0.816; pass (M + M')/2 or a symmetric "
                              "matrix.")


def test_rtol_is_forwarded_to_the_symmetry_test():
    # relative asymmetry 1e-5 / sqrt 2: symmetric to rtol 1e-3, not to the default 1e-10
    X = np.array([[1.0, 1e-5], [0.0, 1.0]])
    S = 0.5 * (X + X.T)
    np.testing.assert_array_equal(require_symmetric("X", X, rtol=1e-3), S)
    np.testing.assert_array_equal(require_psd("X", X, rtol=1e-3), S)
    np.testing.assert_array_equal(require_pd("X", X, rtol=1e-3), S)
    for f in (require_symmetric, require_psd, require_pd):
        with pytest.raises(NotPositiveDefiniteError, match=r"^X must be symmetric"):
            f("X", X)


# -------------------------------------------------------------------------------------- PSD
def test_psd_of_empty_and_one_by_one_matrices():
    assert require_psd("Q", np.zeros((0, 0))).shape == (0, 0)
    with pytest.raises(NotPositiveDefiniteError, match=r"^Q must be positive semidefinite but its smallest "
                                                       r"eigenvalue is -1;"):
        require_psd("Q", np.array([[-1.0]]))
    np.testing.assert_array_equal(require_psd("Q", np.array([[0.0]])), [[0.0]])


def test_psd_bound_is_rtol_max_1_largest_eigenvalue():
    # |w|_max = 0.5 < 1: the bound is -1e-10
    with pytest.raises(NotPositiveDefiniteError, match=r"smallest eigenvalue is -1\.5e-10"):
        require_psd("Q", np.diag([0.5, -1.5e-10]))
    # |w|_max = 10: the bound is -1e-9, and -5e-10 is accepted
    np.testing.assert_array_equal(require_psd("Q", np.diag([10.0, -5e-10])), np.diag([10.0, -5e-10]))


def test_psd_rule_is_strict_at_rtol_zero():
    np.testing.assert_array_equal(require_psd("Q", np.zeros((2, 2)), rtol=0.0), np.zeros((2, 2)))


# --------------------------------------------------------------------------------------- PD
def test_pd_of_the_empty_matrix_is_rejected():
    with pytest.raises(NotPositiveDefiniteError) as exc:
        require_pd("R", np.zeros((0, 0)))
    assert str(exc.value).startswith("R must be positive definite but its smallest eigenvalue is nan;")


def test_pd_bound_is_relative_to_the_largest_eigenvalue():
    # 1e-12 <= 1e-10 * 1: not positive definite to working accuracy; the message names the smallest eigenvalue
    with pytest.raises(NotPositiveDefiniteError) as exc:
        require_pd("R", np.diag([1.0, 1e-12]))
    assert str(exc.value) == ("R must be positive definite but its smallest eigenvalue is 1e-12; pass a symmetric "
                              "matrix with strictly positive eigenvalues (e.g. a positive diagonal).")
    # |w|_max = 10: 5e-10 <= 1e-10 * 10
    with pytest.raises(NotPositiveDefiniteError, match=r"smallest eigenvalue is 5e-10"):
        require_pd("R", np.diag([10.0, 5e-10]))
    # at the bound itself: 0.5 <= 0.5 * 1
    with pytest.raises(NotPositiveDefiniteError, match=r"smallest eigenvalue is 0\.5"):
        require_pd("R", np.diag([1.0, 0.5]), rtol=0.5)
    np.testing.assert_array_equal(require_pd("R", np.diag([1.0, 0.6]), rtol=0.5), np.diag([1.0, 0.6]))



# ------------------------------------------------------------------------- more boundaries
def test_non_finite_message_lists_at_most_five_indices():
    from uavgames.linalg import as_matrix

    X = np.zeros((2, 4))
    X[0, :] = np.nan
    X[1, :3] = np.inf
    with pytest.raises(NotFiniteError) as exc:
        as_matrix("X", X)
    assert str(exc.value) == ("X contains NaN or infinity at index (0, 0), (0, 1), (0, 2), (0, 3), (1, 0) (and 2 "
                              "more); replace these entries with finite numbers.")
    with pytest.raises(NotFiniteError) as exc:
        as_matrix("Y", [[0.0, np.inf]])
    assert str(exc.value) == "Y contains NaN or infinity at index (0, 1); replace these entries with finite numbers."
    X = np.full((1, 5), np.nan)
    with pytest.raises(NotFiniteError) as exc:
        as_matrix("Z", X)
    assert str(exc.value).startswith("Z contains NaN or infinity at index (0, 0), (0, 1), (0, 2), (0, 3), (0, 4); ")


def test_complex_input_with_zero_imaginary_part_is_real():
    from uavgames.linalg import as_matrix

    Y = as_matrix("X", np.array([[1.0 + 0j, 2.0]]))
    assert Y.dtype == np.float64
    np.testing.assert_array_equal(Y, [[1.0, 2.0]])


def test_symmetry_test_is_inclusive_and_relative_to_the_norm():
    from uavgames.linalg.checks import is_symmetric

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert is_symmetric(np.eye(2), rtol=0.0)
        assert is_symmetric(np.zeros((2, 2)), rtol=0.0)
        # ||X|| = 14.1, ||X - X'|| = 7.1e-10 <= 1e-10 * 14.1
        X = 10 * np.eye(2)
        X[0, 1] = 5e-10
        assert is_symmetric(X)
        X = np.eye(2)
        X[0, 1] = 5e-10  # ||X - X'|| = 7.1e-10 > 1e-10 * 1.41
        assert not is_symmetric(X)


def test_non_finite_message_with_six_entries_counts_the_sixth():
    from uavgames.linalg import as_matrix

    with pytest.raises(NotFiniteError) as exc:
        as_matrix("X", np.full((2, 3), np.nan))
    assert str(exc.value) == ("X contains NaN or infinity at index (0, 0), (0, 1), (0, 2), (1, 0), (1, 1) (and 1 "
                              "more); replace these entries with finite numbers.")


def test_shape_messages_word_for_word():
    from uavgames.linalg import as_matrix

    with pytest.raises(ShapeError) as exc:
        as_matrix("T", np.ones((2, 2, 2)))
    assert str(exc.value) == "T must be a 2-D matrix, got an array with shape (2, 2, 2)."
    with pytest.raises(ShapeError) as exc:
        as_matrix("B", np.ones((2, 1)), (2, 2))
    assert str(exc.value) == ("B must have shape 2x2 but has shape 2x1 (1 columns instead of 2); pass a matrix with "
                              "2 columns.")
    with pytest.raises(ShapeError) as exc:
        as_matrix("B", np.ones((2, 1)), (3, None))
    assert str(exc.value) == ("B must have shape 3x? but has shape 2x1 (2 rows instead of 3); pass a matrix with "
                              "3 rows.")


# ----------------------------------------------------------------------------------- is_psd
# The one PSD rule (require_psd, the Riccati solvers' P check, the hinf designs' and learners' P checks):
# min eig((X + X')/2) >= -rtol * max(||X_s||_2, 1).  Hand-made spectra on both sides of the bound.
@pytest.mark.parametrize("rtol", [1e-10, 1e-9, 1e-8])
def test_is_psd_bound_below_one(rtol):
    # |w|_max = 0.5 < 1: the bound is -rtol itself
    assert is_psd(np.diag([0.5, -0.9 * rtol]), rtol)
    assert not is_psd(np.diag([0.5, -1.1 * rtol]), rtol)


@pytest.mark.parametrize("rtol", [1e-10, 1e-9, 1e-8])
def test_is_psd_bound_scales_with_the_largest_eigenvalue(rtol):
    # |w|_max = 40: the bound is -40 rtol; the largest |eigenvalue| decides, not the last diagonal entry
    Q = np.linalg.qr(np.array([[1.0, 2.0, 0.0], [0.5, -1.0, 3.0], [2.0, 0.0, 1.0]]))[0]
    for lam_min, want in ((-39 * rtol, True), (-41 * rtol, False), (-1.5 * rtol, True)):
        X = Q @ np.diag([40.0, lam_min, 3.0]) @ Q.T
        assert is_psd(X, rtol) is want, lam_min
    # a large negative eigenvalue is its own scale: -40 is not PSD at any rtol < 1
    assert not is_psd(np.diag([-40.0, 1.0]), rtol)


def test_is_psd_uses_the_symmetric_part():
    # X = [[1, 4], [0, 1]]: eigenvalues of X are (1, 1), of (X + X')/2 they are (3, -1)
    X = np.array([[1.0, 4.0], [0.0, 1.0]])
    assert not is_psd(X)
    assert is_psd(np.array([[1.0, 4.0], [-4.0, 1.0]]))  # a skew part adds nothing


def test_is_psd_of_edge_cases():
    assert is_psd(np.zeros((0, 0)))
    assert is_psd(np.zeros((3, 3)), 0.0)
    assert not is_psd(np.array([[-1e-300]]), 0.0)
    assert not is_psd(np.array([[1.0, np.nan], [np.nan, 1.0]]))
    assert is_psd([[2.0]]) is True  # array-like in, a Python bool out
