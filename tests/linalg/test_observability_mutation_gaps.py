"""Mutation gaps of uavgames.linalg.observability (issue 13): the numerical rank ``#{s > rank_tol max(1, s_max)}``
at its boundaries, scalar and empty systems, the keyword arguments of is_stabilizable / is_detectable, the
right inverse's rank test and its messages, and Mode.describe's formatting rules."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from uavgames.errors import RankDeficientError, ShapeError
from uavgames.linalg import (
    controllability_matrix,
    is_controllable,
    is_detectable,
    is_observable,
    is_stabilizable,
    observability_matrix,
    right_inverse,
    uncontrollable_modes,
    unobservable_modes,
)
from uavgames.linalg.observability import Mode


# ------------------------------------------------------------------------------------------ rank
def test_scalar_systems_have_full_rank_one():
    assert is_observable(1.0, 1.0) and is_controllable(-2.0, 3.0)
    assert not is_observable(1.0, 0.0) and not is_controllable(1.0, 0.0)


def test_empty_system_and_empty_outputs():
    # n = 0: O is 0 x 0 (n p rows, n columns) and rank 0 = n
    assert observability_matrix(np.zeros((0, 0)), np.zeros((2, 0))).shape == (0, 0)
    assert is_observable(np.zeros((0, 0)), np.zeros((1, 0)))
    assert is_controllable(np.zeros((0, 0)), np.zeros((0, 1)))
    # p = 0 outputs: O is 0 x n, rank 0 < n
    assert observability_matrix(np.eye(2), np.zeros((0, 2))).shape == (0, 2)
    assert not is_observable(np.eye(2), np.zeros((0, 2)))


def test_rank_counts_only_singular_values_strictly_above_the_bound():
    # C = 0: every singular value of O is exactly 0 = rank_tol * max(1, 0) for rank_tol = 0 -> rank 0
    assert not is_observable(np.eye(2), np.zeros((1, 2)), rank_tol=0.0)
    assert not is_controllable(np.eye(2), np.zeros((2, 1)), rank_tol=0.0)


def test_rank_bound_is_relative_to_the_largest_singular_value():
    # A = 0: O = [C; 0], singular values 1e3 and 1e-9: 1e-9 <= 1e-10 * 1e3 -> rank 1 (not observable)
    C = np.diag([1e3, 1e-9])
    assert not is_observable(np.zeros((2, 2)), C)
    assert not is_controllable(np.zeros((2, 2)), C.T)
    # singular values 1 and 1.5e-10 > 1e-10 * max(1, 1): rank 2
    C = np.diag([1.0, 1.5e-10])
    assert is_observable(np.zeros((2, 2)), C)
    assert is_controllable(np.zeros((2, 2)), C.T)


# ---------------------------------------------------------------------------- shapes and names
def test_controllability_matrix_checks_B_against_A():
    with pytest.raises(ShapeError, match=r"^B must have shape 3x\? but has shape 2x1"):
        controllability_matrix(np.eye(3), np.ones((2, 1)))
    with pytest.raises(ShapeError, match=r"^A must be square"):
        controllability_matrix(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(ShapeError, match=r"^B must be a 2-D matrix"):
        controllability_matrix(np.eye(2), np.ones(2))
    with pytest.raises(ShapeError, match=r"^A must be square"):
        observability_matrix(np.ones((2, 3)), np.ones((1, 3)))


def test_unobservable_modes_checks_C_against_A():
    with pytest.raises(ShapeError, match=r"^C must have shape \?x2 but has shape 1x3"):
        unobservable_modes(np.eye(2), np.ones((1, 3)))
    with pytest.raises(ShapeError, match=r"^A must be square"):
        unobservable_modes(np.ones((2, 3)), np.ones((1, 3)))
    with pytest.raises(ShapeError, match=r"^C must be a 2-D matrix"):
        unobservable_modes(np.eye(2), np.ones(2))


def test_stabilizable_and_detectable_forward_their_options():
    # diag(1, -2) with the stable mode -2 unobservable / uncontrollable: detectable, stabilizable;
    # with only_unstable=False the stable mode counts too
    A = np.diag([1.0, -2.0])
    C = np.array([[1.0, 0.0]])
    assert is_detectable(A, C) and is_stabilizable(A, C.T)
    assert not is_detectable(A, C, only_unstable=False)
    assert not is_stabilizable(A, C.T, only_unstable=False)


# ------------------------------------------------------------------------------- right inverse
def test_right_inverse_of_one_row_by_hand():
    # C = [3, 4]: C C' = 25, C^+ = C' / 25
    np.testing.assert_allclose(right_inverse([[3.0, 4.0]]), [[0.12], [0.16]], rtol=1e-15)


def test_right_inverse_of_no_rows():
    with pytest.raises(ShapeError, match=r"^C has no rows"):
        right_inverse(np.zeros((0, 3)))


def test_right_inverse_rank_bound_is_inclusive_and_relative():
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    # rank_tol = 0: the zero singular value is <= 0 -> rank deficient, rank counted with > : 1
    with pytest.raises(RankDeficientError, match=r"full row rank 2 for a right inverse, but its rank is 1 "):
        right_inverse(C, rank_tol=0.0)
    # singular values 1e3 and 1e-9 <= 1e-10 * 1e3
    with pytest.raises(RankDeficientError, match=r"but its rank is 1 "):
        right_inverse(np.array([[1e3, 0.0], [0.0, 1e-9]]))
    np.testing.assert_allclose(right_inverse(np.array([[1e3, 0.0], [0.0, 1e-9]]), rank_tol=1e-14),
                               np.diag([1e-3, 1e9]), rtol=1e-12)


def test_right_inverse_messages_and_no_warnings():
    with pytest.raises(ShapeError, match=r"^C must be a 2-D matrix"):
        right_inverse(np.ones(3))
    with pytest.raises(ShapeError, match=r"^C has complex entries"):
        right_inverse(np.array([[1j, 0.0]]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_allclose(right_inverse(np.eye(2)), np.eye(2))


# ------------------------------------------------------------------------------ Mode.describe
def _mode(v, lam=2.0):
    return Mode(complex(lam), np.asarray(v, dtype=complex), 0.0)


def test_describe_default_label_and_real_vector():
    assert _mode([0.0, 1.0]).describe() == "lambda = 2 (vector [0. 1.])"
    assert _mode([0.0, 1.0]).describe("w =") == "lambda = 2 (w = [0. 1.])"


def test_describe_eigenvalue_imaginary_part_threshold():
    # |Im| < 1e-12 is dropped; exactly 1e-12 is shown
    assert Mode(complex(1, 1e-12), np.array([1 + 0j]), 0.0).describe() == "lambda = 1+1e-12j (vector [1.])"
    assert Mode(complex(1, 1e-13), np.array([1 + 0j]), 0.0).describe() == "lambda = 1 (vector [1.])"


def test_describe_vector_is_complex_when_an_imaginary_part_exceeds_1e_12():
    assert "j" in _mode([1.0, 1e-10j]).describe()
    assert "j" in _mode([1.0, 0.5j]).describe()
    assert "j" not in _mode([1.0, 1e-13j]).describe()


def test_describe_rounds_to_4_digits_and_suppresses_small_entries():
    s = _mode([0.123456789, 1.0]).describe()
    assert "0.1235" in s and "0.12346" not in s
    s = _mode([0.123456789 + 0.5j, 1.0]).describe()
    assert "0.1235+0.5j" in s and "0.12346" not in s
    assert _mode([1.0, 1e-9]).describe() == "lambda = 2 (vector [1. 0.])"
    s = _mode([1.0, 1e-9 + 0.5j]).describe()
    assert "e-" not in s and "e+" not in s and "0.+0.5j" in s


def test_pbh_modes_report_the_eigenvalue_in_the_message_form():
    (m,) = uncontrollable_modes(np.diag([2.0, -1.0]), np.array([[0.0], [1.0]]))
    assert m.describe("left eigenvector w =") == "lambda = 2 (left eigenvector w = [1. 0.])"


# ------------------------------------------------------------------------------- PBH tests
_B2 = np.array([[0.0], [1.0]])  # drives the second state only: the first mode is uncontrollable


def _eigs(modes):
    return [m.eigenvalue for m in modes]


def test_stability_bound_of_the_pbh_search_is_relative_to_max_1_largest_eigenvalue():
    # Re lambda >= -stab_tol max(1, |lambda|_max) is tested: -1.5e-10 < -1e-10 * 1 is stable and skipped
    assert uncontrollable_modes(np.diag([-1.5e-10, -1.0]), _B2) == []
    assert is_stabilizable(np.diag([-1.5e-10, -1.0]), _B2)
    # the bound itself is included: -0.5 >= -0.5 * 1
    assert _eigs(uncontrollable_modes(np.diag([-0.5, -1.0]), _B2, stab_tol=0.5)) == [-0.5]
    # |lambda|_max = 4: -0.3 >= -0.1 * 4 is tested
    assert _eigs(uncontrollable_modes(np.diag([-0.3, -4.0]), _B2, stab_tol=0.1)) == [-0.3]


def test_a_skipped_stable_mode_does_not_end_the_search():
    # eigenvalues in the order -1 (stable, controllable), 2 (unstable, uncontrollable)
    modes = uncontrollable_modes(np.diag([-1.0, 2.0]), np.array([[1.0], [0.0]]))
    assert _eigs(modes) == [2.0]


def test_each_distinct_eigenvalue_is_reported_once():
    zero = np.zeros((3, 1))
    # 1, 1, 2 uncontrollable: the repeated 1 once, and 2 after it
    assert sorted(m.eigenvalue.real for m in uncontrollable_modes(np.diag([1.0, 1.0, 2.0]), zero)) == [1.0, 2.0]
    # 1 and -1 are distinct (their sum is 0)
    modes = uncontrollable_modes(np.diag([1.0, -1.0]), np.zeros((2, 1)), only_unstable=False)
    assert sorted(m.eigenvalue.real for m in modes) == [-1.0, 1.0]
    # eigenvalues closer than 1e-9 max(1, |lambda|_max) count as one: 0 and 1e-9 (the bound itself)
    assert len(uncontrollable_modes(np.diag([0.0, 1e-9]), np.zeros((2, 1)))) == 1
    # 10 and 10 + 5e-9: 5e-9 <= 1e-9 * 10
    assert len(uncontrollable_modes(np.diag([10.0, 10.0 + 5e-9]), np.zeros((2, 1)))) == 1


def test_pbh_rank_bound_is_rank_tol_max_1_largest_singular_value():
    # scalar a = 1, b: [a - 1, b] = [0, b] has the one singular value |b|;
    # uncontrollable iff |b| <= rank_tol max(1, |b|)
    assert uncontrollable_modes(1.0, 0.15, rank_tol=0.1) == []
    assert _eigs(uncontrollable_modes(1.0, 0.5, rank_tol=0.5)) == [1.0]
    # A = diag(1, 10), B = [0.3; 0]: at lambda = 1, [A - I, B] has singular values 9 and 0.3 <= 0.1 * 9
    modes = uncontrollable_modes(np.diag([1.0, 10.0]), np.array([[0.3], [0.0]]), rank_tol=0.1)
    assert _eigs(modes) == [1.0, 10.0]
    assert modes[0].sigma == pytest.approx(0.3 / 9, rel=1e-12)
    assert modes[1].sigma == 0.0


def test_pbh_vectors_are_unit_left_and_right_eigenvectors_with_a_real_positive_largest_entry():
    # uncontrollable: w^H [A - lambda I, B] = 0; unobservable: [A - lambda I; C] v = 0
    A = np.array([[1.0, 1.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, -1.0]])
    B = np.array([[0.0], [0.0], [1.0]])
    osc = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    for AA, BB in ((A, B), (osc, B), (np.diag([2.0, -1.0]), _B2)):
        modes = uncontrollable_modes(AA, BB)
        assert modes
        for m in modes:
            w = m.vector
            n = AA.shape[0]
            assert w.shape == (n,)
            assert np.linalg.norm(w) == pytest.approx(1.0, rel=1e-12)
            np.testing.assert_allclose(w.conj() @ np.hstack([AA - m.eigenvalue * np.eye(n), BB]), 0, atol=1e-12)
            k = int(np.argmax(np.abs(w)))
            assert w[k].real > 0 and abs(w[k].imag) <= 1e-15
        modes = unobservable_modes(AA.T, BB.T)
        for m in modes:
            v = m.vector
            n = AA.shape[0]
            np.testing.assert_allclose(np.vstack([AA.T - m.eigenvalue * np.eye(n), BB.T]) @ v, 0, atol=1e-12)
            k = int(np.argmax(np.abs(v)))
            assert v[k].real > 0 and abs(v[k].imag) <= 1e-15
    # the left eigenvectors of A by hand: lambda = 1: w' A = w' -> w_2 = -w_1 / 2, w = (2, -1, 0) / sqrt 5;
    # lambda = 3: w_1 = 0, w = (0, 1, 0)
    modes = {round(m.eigenvalue.real): m.vector for m in uncontrollable_modes(A, B)}
    np.testing.assert_allclose(modes[1], np.array([2.0, -1.0, 0.0]) / np.sqrt(5), atol=1e-12)
    np.testing.assert_allclose(modes[3], [0.0, 1.0, 0.0], atol=1e-12)


def test_uncontrollable_modes_checks_B_against_A():
    with pytest.raises(ShapeError, match=r"^B must have shape 2x\? but has shape 3x1"):
        uncontrollable_modes(np.eye(2), np.ones((3, 1)))
    with pytest.raises(ShapeError, match=r"^A must be square"):
        uncontrollable_modes(np.ones((2, 3)), np.ones((2, 1)))
    with pytest.raises(ShapeError, match=r"^B must be a 2-D matrix"):
        uncontrollable_modes(np.eye(2), np.ones(2))
