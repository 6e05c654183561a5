"""A commuting pair on the boundary |mu| = |Re lam|: ``x' = A0 x - x(t - tau)``, ``A0 = [[-1, 3], [-3, -1]]``
(lam = -1 +- 3j, mu = -1).  For Re s >= 0, ``|s - lam| >= 1 >= |mu e^{-s tau}|`` with equality only at
``s = 3j``, where ``3j - lam = 1 = -e^{-3j tau}``: a root on the axis exactly at ``tau = pi/3 + 2 pi k / 3``, and
none in the closed right half-plane for any other delay.  So the smallest delay with an imaginary-axis root
(the margin's definition) is pi/3, and the root touches the axis without crossing.

The closed form used to miss it: the eigenvalues come out as -1.0000000000000002 +- 3j, so ``|mu|^2 - lam^2`` was
a rounding-negative and ``method='auto'`` returned inf while ``'general'`` found pi/3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavgames.delay import delay_margin
from uavgames.delay._scalar import pair_crossings

A0 = np.array([[-1.0, 3.0], [-3.0, -1.0]])


def _det(s, tau, A1):
    return np.linalg.det(s * np.eye(2) - A0 - A1 * np.exp(-s * tau))


def test_the_tangent_root_is_the_margin_for_both_methods():
    A1 = -np.eye(2)
    assert abs(_det(3j, math.pi / 3, A1)) < 1e-12  # the independent check: a root at 3j for tau = pi/3
    auto, general = delay_margin(A0, A1, method="auto"), delay_margin(A0, A1, method="general")
    assert auto.tau == pytest.approx(math.pi / 3, rel=1e-14) and auto.omega == pytest.approx(3.0, rel=1e-14)
    assert general.tau == pytest.approx(math.pi / 3, rel=1e-6)
    for m in (auto, general):
        assert not m.delay_independent and m.verified_below is True and m.verified_above is False
        assert "touches the axis and returns" in m.message


def test_eigenvalues_with_rounding_on_the_boundary_count_as_a_tangency():
    lam, mu = np.array([-1.0000000000000002 + 3j]), np.array([-1.0 + 0j])
    ((t, w),) = pair_crossings(lam, mu)
    assert t == pytest.approx(math.pi / 3, rel=1e-12) and w == pytest.approx(3.0, rel=1e-12)
    assert pair_crossings(np.array([-1.0 - 1e-6 + 3j]), mu) == []  # inside by more than rounding: none


@pytest.mark.parametrize("scale, finite", [(0.99, False), (1.01, True)])
def test_either_side_of_the_boundary(scale, finite):
    """Inside (|mu| < |Re lam|): delay independent; outside: a true crossing, both methods alike."""
    A1 = -scale * np.eye(2)
    auto, general = delay_margin(A0, A1, method="auto"), delay_margin(A0, A1, method="general")
    assert math.isfinite(auto.tau) is finite and math.isfinite(general.tau) is finite
    if finite:
        assert auto.tau == pytest.approx(general.tau, rel=1e-9)
        w = auto.omega  # |3 - w|^2 + 1 = scale^2 at the crossing, and det = 0 there
        assert (w - 3.0) ** 2 + 1.0 == pytest.approx(scale ** 2, rel=1e-12)
        assert abs(_det(1j * w, auto.tau, A1)) < 1e-9
        assert auto.verified_above is True
    else:
        assert auto.delay_independent and general.delay_independent
