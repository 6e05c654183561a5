"""stability_at: the verdict at one delay, and the axis tolerance it states."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import uavgames.delay.stability as stability_module
from uavgames.delay import (
    AXIS_RTOL,
    Stability,
    axis_tolerance,
    classify_abscissa,
    delay_margin,
    rightmost_roots,
    stability_at,
)


def test_classify_abscissa_boundaries():
    tol = 1e-9
    assert classify_abscissa(-2e-9, tol) is Stability.STABLE
    assert classify_abscissa(-1e-9, tol) is Stability.MARGINAL
    assert classify_abscissa(0.0, tol) is Stability.MARGINAL
    assert classify_abscissa(1e-9, tol) is Stability.MARGINAL
    assert classify_abscissa(2e-9, tol) is Stability.UNSTABLE
    assert classify_abscissa(math.nan, tol) is Stability.UNSTABLE
    assert classify_abscissa(-math.inf, tol) is Stability.STABLE


def test_roots_are_those_of_rightmost_roots_and_to_dict_is_json():
    A0, A1 = [[-1.0, 0.3], [0.0, -2.0]], [[0.2, 0.0], [0.5, -0.4]]
    st = stability_at(A0, A1, 0.7, count=5)
    assert np.array_equal(st.rightmost, rightmost_roots(A0, A1, 0.7, count=5))
    assert st.verdict is Stability.STABLE and st.stable and st.abscissa == st.rightmost[0].real
    d = st.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["verdict"] == "stable" and d["tol"] == st.tol


def test_tolerance_scales_with_the_system():
    """A -> c A, tau -> tau / c scales every root by c; the tolerance follows (once the scale is >= 1)."""
    A0, A1 = np.array([[-3.0]]), np.array([[1.0]])
    t1 = axis_tolerance(A0, A1, 0.5)
    t4 = axis_tolerance(4 * A0, 4 * A1, 0.5 / 4)
    assert t1 == pytest.approx(AXIS_RTOL * 4.0) and t4 == pytest.approx(4 * t1)
    # distributed: ||A0|| + tau ||A1||
    assert axis_tolerance(A0, A1, 2.0, distributed=True) == pytest.approx(AXIS_RTOL * 5.0)
    assert axis_tolerance([[-1e-3]], [[0.0]], 1.0) == pytest.approx(AXIS_RTOL)  # floor: max(1, .)


def test_axis_rtol_is_read_from_the_module_that_defines_it(monkeypatch):
    """x' = -x + (1 - 1e-12) x(t - 2): root ~ -3.3e-13, marginal at 1e-9, stable at 1e-14."""
    A0, A1 = [[-1.0]], [[1.0 - 1e-12]]
    assert stability_at(A0, A1, 2.0).verdict is Stability.MARGINAL
    assert delay_margin(A0, A1).method == "marginal-at-zero"
    monkeypatch.setattr(stability_module, "AXIS_RTOL", 1e-14)
    assert stability_at(A0, A1, 2.0).verdict is Stability.STABLE
    assert delay_margin(A0, A1).delay_independent


def test_non_normal_singular_sum_is_marginal_for_every_delay():
    """A0 + A1 = [[0, 10], [0, 0]] is singular (s = 0 a root for every tau; a defective one)."""
    A0 = np.array([[-1.0, 0.0], [0.0, -1.0]])
    A1 = np.array([[1.0, 10.0], [0.0, 1.0]])
    m = delay_margin(A0, A1)
    assert m.tau == 0.0 and m.zero_root_for_every_tau and not m.delay_independent
    for tau in (0.0, 0.5):
        st = stability_at(A0, A1, tau)
        assert st.zero_is_root and st.verdict is not Stability.STABLE


def test_unstable_beats_marginal():
    """x' = x - x(t - tau) with tau = 2: s = 0 and a positive real root (f(s) = s - 1 + e^{-2 s},
    f'(0) = -1 < 0, f -> inf), so unstable, not marginal."""
    st = stability_at([[1.0]], [[-1.0]], 2.0)
    assert st.zero_is_root and st.verdict is Stability.UNSTABLE
    def f(s):
        return s - 1.0 + math.exp(-2.0 * s)

    lo, hi = 0.1, 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    assert st.rightmost[0].real == pytest.approx(lo, rel=1e-9)
