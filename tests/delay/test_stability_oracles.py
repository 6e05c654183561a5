"""delay.stability: the verdict rule, the messages and the forwarded options against hand analyses (issue 13,
mutation review of the small delay modules).

Oracles: scalar characteristic equations solved by hand / brentq, the documented rule
(``sigma_min(Delta(0)) <= tol`` makes ``s = 0`` a root), the documented message formats, and the documented
defaults of ``stability_at`` (the options are passed to ``rightmost_roots`` unchanged).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import uavgames.delay.stability as stability_module
from uavgames.delay.roots import rightmost_roots
from uavgames.delay.stability import Stability, axis_tolerance, classify_abscissa, stability_at


def test_zero_root_makes_a_stable_looking_system_marginal():
    """x' = a0 x - x(t - tau), a0 = 1 - 1e-9, tau = 0.999: Delta(0) = -(a0 - 1) = 1e-9 <= tol = 2e-9 (s = 0 is a
    root to the tolerance), while the computed rightmost root is the real root of s - a0 + e^{-s tau} = 0
    near -1e-9 / (1 - tau) = -1e-6, left of -tol.  The rule makes it marginal, abscissa 0.0."""
    a0, tau = 1.0 - 1e-9, 0.999
    r = stability_at([[a0]], [[-1.0]], tau)
    tol = 1e-9 * (abs(a0) + 1.0)
    assert r.tol == pytest.approx(tol, rel=1e-14)
    s1 = brentq(lambda s: s - a0 + math.exp(-s * tau), -1e-4, -1e-8, xtol=1e-22)
    assert s1 < -100 * tol
    assert r.rightmost[0].real == pytest.approx(s1, abs=1e-12) and abs(r.rightmost[0].imag) <= 1e-12
    assert r.zero_is_root is True and r.on_axis.size == 0
    assert r.verdict is Stability.MARGINAL and r.abscissa == 0.0
    assert not r.stable


def test_zero_root_at_exactly_the_tolerance_counts(monkeypatch):
    """sigma_min(Delta(0)) <= tol, with equality: AXIS_RTOL = 0.5, A0 = -1.5, A1 = 0.5: scale = 2, tol = 1.0,
    |Delta(0)| = |-1.5 + 0.5| = 1.0 (all exact in binary)."""
    monkeypatch.setattr(stability_module, "AXIS_RTOL", 0.5)
    r = stability_at([[-1.5]], [[0.5]], 1.0)
    assert r.tol == 1.0 and r.zero_is_root is True
    assert r.verdict is not Stability.STABLE


def test_default_distributed_tolerance_is_at_tau_zero():
    """axis_tolerance's default tau is 0: distributed gives AXIS_RTOL max(1, ||A0||), whatever A1."""
    A0, A1 = np.diag([-3.0, -1.0]), np.array([[0.0, 5.0], [0.0, 0.0]])
    assert axis_tolerance(A0, A1, distributed=True) == pytest.approx(3e-9, rel=1e-14)
    assert axis_tolerance(A0, A1) == pytest.approx(8e-9, rel=1e-14)
    assert axis_tolerance(A0, A1, 2.0, distributed=True) == pytest.approx(13e-9, rel=1e-14)


def test_tolerance_without_a_delayed_matrix():
    """_tol(A0, None, ...) = AXIS_RTOL max(1, ||A0||_2), whatever tau and the form."""
    A0 = np.array([[-3.0, 0.0], [0.0, 1.0]])
    for tau, dist in ((0.0, False), (2.0, True), (5.0, False)):
        assert stability_module._tol(A0, None, tau, dist) == pytest.approx(3e-9, rel=1e-14)
    assert stability_module._tol(0.1 * A0, None, 1.0, True) == pytest.approx(1e-9, rel=1e-14)


def test_classify_abscissa_of_non_finite_values():
    for tol in (0.0, 1e-9, 5.0):
        assert classify_abscissa(math.inf, tol) is Stability.UNSTABLE
        assert classify_abscissa(math.nan, tol) is Stability.UNSTABLE
        assert classify_abscissa(-math.inf, tol) is Stability.STABLE
    assert classify_abscissa(0.5, 1.0) is Stability.MARGINAL and classify_abscissa(-1.0, 1.0) is Stability.MARGINAL
    assert classify_abscissa(-1.5, 1.0) is Stability.STABLE
    assert classify_abscissa(1.0 + 1e-15, 1.0) is Stability.UNSTABLE


def test_messages_of_each_verdict():
    # unstable: x' = x - x(t - 2) (a positive real root, see test_delay_stability)
    u = stability_at([[1.0]], [[-1.0]], 2.0)
    assert u.verdict is Stability.UNSTABLE
    alpha = u.rightmost[0].real
    assert u.message == f"unstable at tau = 2: rightmost root real part {alpha:.6g} > tol {2e-9:.3g}"
    # stable: x' = -2 x + x(t - 1): every root Re s < 0
    s = stability_at([[-2.0]], [[1.0]], 1.0)
    assert s.verdict is Stability.STABLE
    a = brentq(lambda x: x + 2.0 - math.exp(-x), -2.0, 0.0)
    assert s.abscissa == pytest.approx(a, abs=1e-12)
    assert s.message == f"stable at tau = 1: every root has Re s <= {s.abscissa:.6g} < -tol {-3e-9:.3g}"
    assert s.message.endswith("< -tol -3e-09")
    # marginal without a zero root: x' = -x(t - pi/2), roots +-j on the axis, Delta(0) = 1
    m = stability_at([[0.0]], [[-1.0]], math.pi / 2)
    assert m.verdict is Stability.MARGINAL and m.zero_is_root is False
    assert m.on_axis.size == 2 and np.allclose(np.sort(m.on_axis.imag), [-1.0, 1.0], atol=1e-12)
    assert m.message == "marginal at tau = 1.5708: 2 root(s) with |Re s| <= tol 1e-09: not asymptotically stable"
    # marginal by a retarded zero root
    z = stability_at([[-1.0]], [[1.0]], 0.5)
    assert z.message == ("marginal at tau = 0.5: 1 root(s) with |Re s| <= tol 2e-09; A0 + A1 is singular "
                         "(s = 0 is a root for every delay): not asymptotically stable")
    # marginal by a distributed zero root: x' = -2 x + int_{-2}^0 x (see test_stability_mutation_gaps)
    d = stability_at([[-2.0]], [[1.0]], 2.0, distributed=True)
    assert d.message == ("marginal at tau = 2: 1 root(s) with |Re s| <= tol 4e-09; A0 + tau A1 is singular "
                         "(s = 0 is a root): not asymptotically stable")


def test_options_and_defaults_are_passed_to_rightmost_roots(monkeypatch):
    seen = []

    def spy(*args, **kwargs):
        seen.append((args[3:], kwargs))
        return rightmost_roots(*args, **kwargs)

    monkeypatch.setattr(stability_module, "rightmost_roots", spy)
    A0, A1 = np.array([[-1.0, 1.0], [0.0, -2.0]]), np.array([[0.5, 0.0], [0.2, 0.1]])
    stability_at(A0, A1, 0.7)
    stability_at(A0, A1, 0.7, True, count=3, max_nodes=60, rtol=1e-9, method="general")
    assert seen[0] == ((False, 6), dict(max_nodes=120, rtol=1e-7, method="auto"))
    assert seen[1] == ((True, 3), dict(max_nodes=60, rtol=1e-9, method="general"))


def test_max_nodes_and_rtol_reach_the_collocation():
    """A too small node budget is refused by rightmost_roots (a ConvergenceError), through stability_at too; so
    is a bad method.  The roots equal rightmost_roots' with the same options."""
    from uavgames.errors import ConvergenceError, ParameterError

    A0, A1 = np.array([[-1.0, 3.0], [-3.0, -1.0]]), np.array([[0.2, 0.9], [-0.4, 0.3]])
    with pytest.raises(ConvergenceError):
        rightmost_roots(A0, A1, 8.0, max_nodes=4)
    with pytest.raises(ConvergenceError):
        stability_at(A0, A1, 8.0, max_nodes=4)
    with pytest.raises(ParameterError):
        stability_at(A0, A1, 1.0, method="nope")
    ref = rightmost_roots(A0, A1, 1.0, False, 4, rtol=1e-12)
    got = stability_at(A0, A1, 1.0, count=4, rtol=1e-12).rightmost
    np.testing.assert_array_equal(got, ref)
