"""Bad inputs raise named errors with a fix-it message."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.delay import (
    delay_margin,
    lmi_corrected,
    rightmost_roots,
    sup_rho,
)
from uavgames.errors import DelayError, NotFiniteError, ShapeError

I2 = -np.eye(2)


@pytest.mark.parametrize(
    "A0, A1, err, words",
    [
        (np.ones((2, 3)), np.ones((2, 3)), ShapeError, "square"),
        (I2, np.ones((3, 3)), ShapeError, "same shape"),
        (np.array([1.0, 2.0]), I2, ShapeError, "2-D"),
        (np.array([[np.nan, 0], [0, -1]]), I2, NotFiniteError, "NaN"),
        (I2, np.array([[0, np.inf], [0, 0]]), NotFiniteError, "NaN or infinity"),
    ],
)
def test_bad_matrices(A0, A1, err, words):
    with pytest.raises(err, match=words):
        rightmost_roots(A0, A1, 0.5)
    with pytest.raises(err):
        delay_margin(A0, A1)


@pytest.mark.parametrize("tau, words", [(-0.1, "negative"), (np.nan, "NaN"), (np.inf, "infinite"), ("x", "number")])
def test_bad_delays(tau, words):
    with pytest.raises(DelayError, match=words):
        rightmost_roots(I2, I2, tau)
    with pytest.raises(DelayError):
        lmi_corrected(I2, I2, tau)


def test_delay_must_be_a_scalar():
    with pytest.raises(ShapeError, match="scalar"):
        rightmost_roots(I2, I2, [0.1, 0.2])


def test_bad_count_and_beta():
    with pytest.raises(ValueError, match="count"):
        rightmost_roots(I2, I2, 0.5, count=0)
    with pytest.raises(NotFiniteError, match="beta"):
        sup_rho(I2, np.nan)

