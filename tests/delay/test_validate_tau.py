"""One delay validator: uavgames.delay.validate_tau, used by every delay check."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.delay import lmi_corrected_tau_max, simulate_dde, validate_tau
from uavgames.errors import DelayError, LinkModelError, ShapeError
from uavgames.formation.links import DelaySpec


@pytest.mark.parametrize("tau", [0, 0.0, 1, 2.5, np.float32(0.25), np.array(0.5), [0.125]])
def test_good_delays_come_back_as_floats(tau):
    t = validate_tau(tau)
    assert type(t) is float and t == float(np.ravel(tau)[0])


@pytest.mark.parametrize("tau, words", [(-0.1, "negative"), (np.nan, "NaN"), (np.inf, "infinite"), ("x", "number")])
def test_bad_delays_name_the_argument(tau, words):
    with pytest.raises(DelayError, match=f"^link delay.*{words}"):
        validate_tau(tau, "link delay")


def test_a_delay_is_one_value():
    with pytest.raises(ShapeError, match="scalar"):
        validate_tau([0.1, 0.2])
    with pytest.raises(ShapeError, match="scalar"):
        validate_tau([])


def test_simulate_dde_checks_tau_with_it():
    I2 = -np.eye(2)
    for tau, words in [(-0.1, "negative"), (np.nan, "NaN"), (np.inf, "infinite")]:
        with pytest.raises(DelayError, match=words):
            simulate_dde(I2, I2, tau, np.ones(2), 1.0)


def test_lmi_tau_max_checks_tau_hi_with_it():
    with pytest.raises(DelayError, match="tau_hi = -1 s is negative"):
        lmi_corrected_tau_max(-np.eye(2), -np.eye(2), -1.0)


@pytest.mark.parametrize("kw", [dict(tau=-1.0), dict(kind="per-link", per_link=[[0, np.nan], [0, 0]], leader=[0, 0]),
                                dict(kind="per-link", per_link=[[0, 0], [0, 0]], leader=[0.1, -0.2])])
def test_link_delays_are_checked_with_it(kw):
    with pytest.raises(LinkModelError, match=">= 0") as info:
        DelaySpec(**kw)
    assert isinstance(info.value.__cause__, DelayError)
