"""The verdict rule of ``stability_at`` at its edges (issue 13 mutation survivors of delay.stability):
``classify_abscissa``'s boundaries and non-finite values, and the root count forwarded to
``rightmost_roots`` -- checked against the stated rule and against Lambert-W roots of a scalar case."""

import math

import numpy as np
import pytest
from scipy.special import lambertw

from uavgames.delay.stability import Stability, classify_abscissa, stability_at


@pytest.mark.parametrize("abscissa, want", [
    (1e-3, Stability.UNSTABLE),              # > tol
    (1e-6, Stability.MARGINAL),              # == tol: "> tol unstable", so tol itself is marginal
    (0.0, Stability.MARGINAL),
    (-1e-6, Stability.MARGINAL),             # == -tol: ">= -tol marginal"
    (-1.0000001e-6, Stability.STABLE),       # just below -tol
    (-math.inf, Stability.STABLE),           # no root at all: nothing to the right
    (math.inf, Stability.UNSTABLE),
    (math.nan, Stability.UNSTABLE),          # nothing certifies stability
])
def test_classify_abscissa_follows_the_stated_rule(abscissa, want):
    assert classify_abscissa(abscissa, 1e-6) is want


def test_count_is_forwarded_and_the_roots_are_lambert_w():
    """x' = a x + b x(t - tau): roots s = a + W_k(b tau e^{-a tau}) / tau.  stability_at returns exactly the
    ``count`` rightmost of them."""
    a, b, tau = -1.0, 0.5, 0.7
    want = np.array([a + lambertw(b * tau * np.exp(-a * tau), k) / tau for k in range(-6, 7)])
    want = want[np.argsort(-want.real)]
    for count in (3, 5):  # the real root and whole conjugate pairs (a pair ties in its real part)
        res = stability_at([[a]], [[b]], tau, count=count)
        assert res.rightmost.size == count
        np.testing.assert_allclose(np.sort_complex(res.rightmost), np.sort_complex(want[:count]), atol=1e-8)
    assert res.verdict is Stability.STABLE and res.abscissa == pytest.approx(want[0].real, abs=1e-10)
