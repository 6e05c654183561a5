"""Delay margin: closed forms, the sweep across the margin, special cases."""

from __future__ import annotations

import numpy as np
import pytest
from delay_oracles import SEED_GRAPHS

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import delay_margin, rightmost_roots
from uavgames.formation.matrices import formation_matrix
from uavgames.graphs import Digraph

GAINS = BacksteppingGains()


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (0.5, 3.0), (1.0, 1.1)])
def test_scalar_retarded_margin_closed_form(a, b):
    """x' = -a x - b x(t - tau), b > a > 0: j w + a + b e^{-j w tau} = 0 needs |j w + a| = b, so
    w = sqrt(b^2 - a^2), cos(w tau) = -a/b, sin(w tau) = w/b > 0, tau* = arccos(-a/b) / w."""
    w = np.sqrt(b * b - a * a)
    tau = np.arccos(-a / b) / w
    m = delay_margin([[-a]], [[-b]])
    assert m.stable_at_zero and not m.delay_independent
    assert m.tau == pytest.approx(tau, rel=1e-10)
    assert m.omega == pytest.approx(w, rel=1e-10)
    assert m.verified_below and m.verified_above


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (2.0, 5.0)])
def test_scalar_distributed_margin_closed_form(a, b):
    """x' = -a x - b int_{-tau}^0 x: s^2 + a s + b (1 - e^{-s tau}) = 0 at s = j w needs
    (b - w^2)^2 + a^2 w^2 = b^2, so w^2 = 2b - a^2; cos(w tau) = (a^2 - b)/b and sin(w tau) = -a w/b < 0,
    tau* = (2 pi - arccos((a^2 - b)/b)) / w."""
    w = np.sqrt(2 * b - a * a)
    tau = (2 * np.pi - np.arccos((a * a - b) / b)) / w
    m = delay_margin([[-a]], [[-b]], distributed=True)
    assert m.tau == pytest.approx(tau, rel=1e-10)
    assert m.omega == pytest.approx(w, rel=1e-10)
    assert m.verified_below and m.verified_above


@pytest.mark.parametrize("distributed", [False, True])
def test_sweep_across_the_margin_of_the_seed_form(distributed):
    """Seed form with beta = 1 on (2.60): just below the margin stable, just above unstable."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), GAINS)
    m = delay_margin(J, J, distributed=distributed)
    assert np.isfinite(m.tau) and m.tau > 0
    for f, sign in [(0.5, -1), (0.99, -1), (1.01, 1), (1.2, 1)]:
        r = rightmost_roots(J, J, f * m.tau, distributed=distributed, count=2)
        assert np.sign(r[0].real) == sign, (f, r[0])
    r = rightmost_roots(J, J, m.tau, distributed=distributed, count=2)
    assert abs(r[0].real) < 1e-8 and abs(abs(r[0].imag) - m.omega) < 1e-7


def test_distributed_margin_agrees_with_a_scan_of_the_rightmost_root():
    """Independent route: bisection on max Re(root) along tau, x axis of (2.58) in the seed form."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.58"]), GAINS)
    idx = [0, 3, 6, 9, 12, 15]
    Jx = J[np.ix_(idx, idx)]
    m = delay_margin(Jx, Jx, distributed=True)

    def alpha(t):
        return rightmost_roots(Jx, Jx, t, distributed=True, count=2)[0].real

    ts = np.linspace(0.05, 2.0, 14)
    k = next(i for i, t in enumerate(ts) if alpha(t) > 0)
    lo, hi = ts[k - 1], ts[k]
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if alpha(mid) < 0 else (lo, mid)
    assert m.tau == pytest.approx(0.5 * (lo + hi), rel=1e-6)


def test_delay_independent_scalar_has_infinite_margin():
    m = delay_margin([[-2.0]], [[1.0]])  # |b| < a
    assert m.delay_independent and np.isinf(m.tau) and m.stable_at_zero
    for tau in (0.5, 5.0, 40.0):
        assert rightmost_roots([[-2.0]], [[1.0]], tau, count=1)[0].real < 0


def test_unstable_at_zero_gives_margin_zero_with_a_flag():
    m = delay_margin([[0.5]], [[-0.2]])
    assert m.tau == 0.0 and not m.stable_at_zero and m.method == "unstable-at-zero"
    d = m.to_dict()
    assert d["delay_margin_s"] == 0.0 and d["stable_at_zero"] is False


def test_distributed_real_root_crossing_through_zero():
    """x' = -x + 2 int_{-tau}^0 x: det(A0 + tau A1) = -1 + 2 tau = 0 at tau = 1/2 (a real root crosses 0)."""
    m = delay_margin([[-1.0]], [[2.0]], distributed=True)
    assert m.tau == pytest.approx(0.5, rel=1e-12) and m.omega == 0.0
    assert m.verified_below and m.verified_above


def test_margin_to_dict_is_json_friendly():
    import json

    m = delay_margin([[-2.0]], [[1.0]])
    json.dumps(m.to_dict(), allow_nan=False)
