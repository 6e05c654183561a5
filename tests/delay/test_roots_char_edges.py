"""delay.roots: ``_Char`` far in the left half plane, where ``e^{-s tau}`` overflows (issue 13: mutation
testing of the math core).

The coefficient ``c(s)`` (``e^{-s tau}``, or ``(1 - e^{-s tau}) / s``) and its derivative are evaluated
without a floating-point warning and come out non-finite; ``tr(Delta^-1 Delta')`` is nan (not inf,
which Newton would read as an exact root) when only ``Delta'`` overflows.  Oracle: IEEE arithmetic
(``e^{1600}`` overflows, ``e^{709.2} = 1.0e308`` does not, ``2 * 1.0e308`` does).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import uavgames.delay.roots as R


@pytest.mark.parametrize("distributed", [False, True])
@pytest.mark.parametrize("s", [-800.0, complex(-800.0, 1.0)])
def test_coefficient_overflow_is_silent_and_not_finite(distributed, s):
    ch = R._Char(np.array([[-1.0]]), np.array([[1.0]]), 2.0, distributed)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c, dc = ch.coef(s)
    assert not (np.isfinite(c) and np.isfinite(dc))


def test_only_the_derivative_overflows():
    """tau = 2, s = -354.6: c = e^{709.2} = 1.0e308 is finite, c' = -2 c overflows; with A1 = 1e-10,
    Delta is finite and Delta' is not: nan, and no root is claimed there."""
    ch = R._Char(np.array([[-1.0]]), np.array([[1e-10]]), 2.0, False)
    s = -354.6
    c, dc = ch.coef(s)
    assert np.isfinite(c) and not np.isfinite(dc)
    with np.errstate(over="ignore", invalid="ignore"):
        D, Dp, _ = ch.delta(s)
        assert np.all(np.isfinite(D)) and not np.all(np.isfinite(Dp))
        assert np.isnan(ch.log_det_derivative(s))
