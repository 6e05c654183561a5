"""Tests of observability/controllability rank tests and the right inverse."""

from __future__ import annotations

import control
import numpy as np
import pytest

from uavgames.errors import NotFiniteError, RankDeficientError, ShapeError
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


@pytest.mark.parametrize("seed", range(8))
def test_matches_python_control(seed):
    rng = np.random.default_rng(seed)
    n, p, m = rng.integers(1, 7), rng.integers(1, 4), rng.integers(1, 4)
    A = rng.standard_normal((n, n))
    C = rng.standard_normal((p, n))
    B = rng.standard_normal((n, m))
    O = observability_matrix(A, C)
    assert O.shape == (n * p, n)
    np.testing.assert_allclose(O, control.obsv(A, C), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(controllability_matrix(A, B), control.ctrb(A, B), rtol=1e-12, atol=1e-12)
    assert is_observable(A, C) and is_controllable(A, B)  # generic
    assert is_detectable(A, C) and is_stabilizable(A, B)


def test_unobservable_and_uncontrollable_examples():
    A = np.diag([1.0, 2.0])
    C = np.array([[1.0, 0.0]])
    assert not is_observable(A, C)
    assert not is_detectable(A, C)
    modes = unobservable_modes(A, C)
    assert len(modes) == 1 and modes[0].eigenvalue == pytest.approx(2.0)
    np.testing.assert_allclose(np.abs(modes[0].vector), [0.0, 1.0], atol=1e-12)
    assert "lambda = 2" in modes[0].describe()
    # the unobservable mode is stable -> detectable but not observable
    A2 = np.diag([1.0, -2.0])
    assert not is_observable(A2, C) and is_detectable(A2, C)
    assert len(unobservable_modes(A2, C, only_unstable=False)) == 1
    # duality
    B = C.T
    assert not is_controllable(A, B) and not is_stabilizable(A, B)
    assert is_stabilizable(A2, B)
    m = uncontrollable_modes(A, B)
    assert len(m) == 1 and m[0].eigenvalue == pytest.approx(2.0)
    # double integrator: observable from position, not from velocity
    Adi = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert is_observable(Adi, [[1.0, 0.0]])
    assert not is_observable(Adi, [[0.0, 1.0]])
    assert not is_detectable(Adi, [[0.0, 1.0]])  # the mode 0 is on the imaginary axis


def test_observability_validation():
    with pytest.raises(ShapeError, match="C must have shape"):
        observability_matrix(np.eye(3), np.ones((1, 2)))
    with pytest.raises(ShapeError, match="square"):
        observability_matrix(np.ones((2, 3)), np.ones((1, 3)))
    with pytest.raises(NotFiniteError):
        observability_matrix(np.eye(2), [[np.nan, 0.0]])


@pytest.mark.parametrize("seed", range(5))
def test_right_inverse(seed):
    rng = np.random.default_rng(seed)
    p = int(rng.integers(1, 4))
    n = p + int(rng.integers(0, 4))
    C = rng.standard_normal((p, n))
    Cr = right_inverse(C)
    assert Cr.shape == (n, p)
    np.testing.assert_allclose(C @ Cr, np.eye(p), atol=1e-12)
    np.testing.assert_allclose(Cr, C.T @ np.linalg.inv(C @ C.T), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Cr, np.linalg.pinv(C), rtol=1e-10, atol=1e-12)


def test_right_inverse_rank_deficient():
    C = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])
    with pytest.raises(RankDeficientError, match="C must have full row rank 2 .*rank is 1"):
        right_inverse(C)
    with pytest.raises(RankDeficientError, match="C must have full row rank"):
        right_inverse(np.ones((3, 2)))
    with pytest.raises(ValueError):  # RankDeficientError is a ValueError
        right_inverse(np.zeros((1, 3)))
    with pytest.raises(ShapeError, match="2-D"):
        right_inverse(np.ones(3))
    with pytest.raises(NotFiniteError):
        right_inverse([[1.0, np.nan]])
