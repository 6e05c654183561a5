"""pursuit.value functions the selected tests never called (issue 13: 59 "no tests" mutants):
the closing speed G'(p) against a derivative of G, delta_of_p against the gradient it inverts,
and the policy callables against velocities."""

from __future__ import annotations

import numpy as np
import pytest
from pursuit_cases import PE_5_4, PE_10_8, params

from uavgames.pursuit import ExactValue, nash_policies
from uavgames.pursuit.value import closing_speed, hji_scalar


@pytest.mark.parametrize("rp, re", [(0.1, 0.125), (np.array([0.1, 0.2, 0.3]), np.array([0.125, 0.15, 0.5]))])
def test_closing_speed_is_the_derivative_of_G_and_its_formula(rp, re):
    p = np.array([-3.0, 0.4, 2.5])
    lam_p, lam_e = 5.0, 4.0
    h = 1e-6
    fd = (hji_scalar(p + h, lam_p, lam_e, rp, re) - hji_scalar(p - h, lam_p, lam_e, rp, re)) / (2 * h)
    got = closing_speed(p, lam_p, lam_e, rp, re)
    np.testing.assert_allclose(got, fd, rtol=1e-7, atol=1e-9)
    by_hand = lam_p * np.tanh(p / (2 * np.asarray(rp))) - lam_e * np.tanh(p / (2 * np.asarray(re)))
    np.testing.assert_allclose(got, by_hand, rtol=1e-15)
    assert closing_speed(0.0, lam_p, lam_e, 0.1, 0.125) == 0.0
    # large |p|: tanh -> sign, the closing speed -> (lam_p - lam_e) sign(p)
    assert closing_speed(1e3, lam_p, lam_e, 0.1, 0.125) == pytest.approx(1.0, abs=1e-12)
    assert closing_speed([2, -2], 5, 4, 0.1, 0.125).dtype == np.float64


@pytest.mark.parametrize("game", [PE_5_4, PE_10_8])
def test_G_prime_delta_of_p_and_policies_of_an_exact_value(game):
    ev = ExactValue.of(*params(game))
    delta = np.array([[-3.0, 2.0, -1.0], [0.2, -0.05, 4.0], [0.0, 1.0, -0.5]])
    p = ev.gradient(delta)
    np.testing.assert_allclose(ev.delta_of_p(p), delta, rtol=1e-10, atol=1e-12)  # the inverse it claims
    np.testing.assert_array_equal(np.sign(ev.delta_of_p(p)), np.sign(delta))
    lam_p, lam_e = game["lam_p"], game["lam_e"]
    rp, re = np.diag(game["R_p"]), np.diag(game["R_e"])
    np.testing.assert_allclose(ev.G_prime(p), closing_speed(p, lam_p, lam_e, rp, re), rtol=1e-15)
    # q delta^2 = G(p) on each axis (3.19)
    np.testing.assert_allclose(np.diag(game["Q"]) * delta**2, hji_scalar(p, lam_p, lam_e, rp, re), rtol=1e-9,
                               atol=1e-12)
    vp, ve = ev.velocities(delta)
    pp, pe = ev.policies()
    np.testing.assert_array_equal(pp(delta), vp)
    np.testing.assert_array_equal(pe(delta), ve)
    np_, ne_ = nash_policies(*params(game))
    np.testing.assert_allclose(np_(delta), vp, rtol=1e-15)
    np.testing.assert_allclose(ne_(delta), ve, rtol=1e-15)
    # the closing speed is minus the relative velocity (3.9): delta' = v_p - v_e = -G'(p)
    np.testing.assert_allclose(vp - ve, -ev.G_prime(p), rtol=1e-12, atol=1e-15)
