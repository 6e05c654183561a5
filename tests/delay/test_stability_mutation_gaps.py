"""stability_at for a distributed delay and its result dictionary, against a hand analysis of the
scalar equations (mutation survivors of delay/stability, docs/mutation.md).

Scalar x' = -2 x + int_{-2}^0 x(t + s) ds: Delta(s) = s + 2 - (1 - e^{-2 s}) / s.  Delta(0) = -2 + tau * 1 = 0,
so s = 0 is a root; for Re s >= 0, s != 0, |(1 - e^{-2 s}) / s| <= 2 < |s + 2|, so no other root there:
MARGINAL.  The same matrices as a retarded delay, x' = -2 x + x(t - 2), are stable (|a1| < -a0); the
rightmost root is the real root of s + 2 - e^{-2 s} = 0.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from uavgames.delay.stability import Stability, stability_at


def test_distributed_delay_with_a_zero_root_is_marginal_and_retarded_is_stable():
    d = stability_at([[-2.0]], [[1.0]], 2.0, distributed=True)
    assert d.verdict is Stability.MARGINAL and d.zero_is_root is True and d.distributed is True
    assert d.tol == pytest.approx(1e-9 * (2.0 + 2.0 * 1.0), rel=1e-12)  # w = tau for distributed
    assert d.on_axis.size == 1 and abs(d.on_axis[0]) <= d.tol
    for s in d.rightmost:  # every returned root solves the distributed characteristic equation
        if abs(s) > 1e-6:
            assert abs(s + 2 - (1 - np.exp(-2 * s)) / s) <= 1e-7 * (abs(s) + 4)
    assert "A0 + tau A1 is singular" in d.message

    r = stability_at([[-2.0]], [[1.0]], 2.0, distributed=False)
    assert r.verdict is Stability.STABLE and r.zero_is_root is False and r.on_axis.size == 0
    assert r.tol == pytest.approx(1e-9 * (2.0 + 1.0), rel=1e-12)  # w = 1 for retarded
    s0 = brentq(lambda s: s + 2 - np.exp(-2 * s), -1.0, 0.0)
    assert r.abscissa == pytest.approx(s0, abs=1e-9)


def test_retarded_zero_root_message_names_A0_plus_A1():
    r = stability_at([[-1.0]], [[1.0]], 0.5)
    assert r.verdict is Stability.MARGINAL and r.zero_is_root is True
    assert "A0 + A1 is singular (s = 0 is a root for every delay)" in r.message
    assert "tau A1" not in r.message


def test_to_dict_keys_and_values():
    d = stability_at([[-2.0]], [[1.0]], 2.0, distributed=True)
    out = d.to_dict()
    assert set(out) == {"verdict", "rightmost", "abscissa", "tol", "on_axis", "zero_is_root", "tau",
                        "distributed", "message"}
    assert out["verdict"] == "marginal" and out["tau"] == 2.0 and out["distributed"] is True
    assert out["zero_is_root"] is True and out["abscissa"] == d.abscissa and out["message"] == d.message
    np.testing.assert_array_equal(np.array(out["rightmost"]), np.c_[d.rightmost.real, d.rightmost.imag])
    np.testing.assert_array_equal(np.array(out["on_axis"]), np.c_[d.on_axis.real, d.on_axis.imag])
