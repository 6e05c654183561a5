"""The numpy side of pursuit.value's compiled HJI root (pursuit/_root.py): the arguments it hands the kernel
and what it returns (issue 13: the survivors of the mutation run after the root moved into numba).

Broadcast weights, a 2-D ``c``, a given start ``p0`` and ``_abs_p``'s contract at ``c = 0`` are checked against
the elementwise call and ``brentq``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from uavgames.errors import ConvergenceError
from uavgames.pursuit import ExactValue
from uavgames.pursuit import value as value_module
from uavgames.pursuit.value import hji_scalar

LP, LE, RP, RE = 2.0, 1.0, 1.0, 0.6  # lam_p / r_p = 2 > lam_e / r_e = 1.67
C = np.array([1e-8, 0.02, 3.0, 40.0, 1e5])


def _brentq(c: float) -> float:
    hi = 1.0
    while hji_scalar(hi, LP, LE, RP, RE) < c:
        hi *= 2.0
    return brentq(lambda x: float(hji_scalar(x, LP, LE, RP, RE)) - c, 0.0, hi, xtol=1e-300, rtol=1e-15)


def test_scalar_weights_broadcast_to_every_element():
    full = value_module._newton_root(C, LP, LE, np.full(C.size, RP), np.full(C.size, RE))
    np.testing.assert_array_equal(value_module._newton_root(C, LP, LE, RP, RE), full)
    np.testing.assert_array_equal(value_module._newton_start(C, LP, LE, RP, RE),
                                  value_module._newton_start(C, LP, LE, np.full(C.size, RP), np.full(C.size, RE)))
    np.testing.assert_allclose(full, [_brentq(c) for c in C], rtol=1e-13)


def test_the_shape_of_c_comes_back():
    c2 = np.stack([C, C[::-1]])  # (2, 5)
    for fn in (value_module._newton_root, value_module._newton_start):
        got = fn(c2, LP, LE, np.full(c2.shape, RP), np.full(c2.shape, RE))
        assert got.shape == c2.shape
        np.testing.assert_array_equal(got[1], fn(C[::-1], LP, LE, RP, RE))


def test_a_given_start_is_used(monkeypatch):
    """From the exact root one step is enough (|G - c| at the rounding level); from the asymptote start it is
    not, so a start that was dropped shows up as a ConvergenceError at _MAX_NEWTON = 1."""
    ref = np.array([_brentq(c) for c in C])
    monkeypatch.setattr(value_module, "_MAX_NEWTON", 1)
    got = value_module._newton_root(C, LP, LE, RP, RE, p0=ref)
    np.testing.assert_allclose(got, ref, rtol=1e-14)
    with pytest.raises(ConvergenceError):
        value_module._newton_root(C, LP, LE, RP, RE)


def test_abs_p_is_zero_at_c_zero_on_equal_and_unequal_axes():
    """``_abs_p``: |p| >= 0 with G(|p|) = c; at c = 0 that is 0, in a game with r_p = r_e on one axis (the closed
    form) and r_p != r_e on the other (the root)."""
    ev = ExactValue.of(LP, LE, [1.0, 1.0], [1.0, RP], [1.0, RE])
    c = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])
    got = ev._abs_p(c)
    assert got[0].tolist() == [0.0, 0.0] and got[1, 1] == 0.0 and got[2, 0] == 0.0
    assert got[1, 0] > 0.0 and got[2, 1] == pytest.approx(_brentq(0.5), rel=1e-13)
