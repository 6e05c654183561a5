"""Theorem 4: the seed's LMI (2.57) and the corrected Lyapunov-Krasovskii LMI."""

from __future__ import annotations

import numpy as np
import pytest
from delay_oracles import SEED_GRAPHS

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import (
    delay_margin,
    lmi_corrected,
    lmi_corrected_tau_max,
    lmi_seed,
    rightmost_roots,
)
from uavgames.formation.matrices import formation_matrix
from uavgames.graphs import Digraph

J60 = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), BacksteppingGains())


@pytest.mark.parametrize("J, beta", [(J60, 1.0), (J60, 0.5), (-np.eye(2), 0.5), (-np.eye(2), 0.0)])
def test_seed_lmi_is_infeasible_for_every_system(J, beta):
    """[[beta S, PJ], [J'P, -beta S]] < 0 needs beta S < 0 and -beta S < 0 at once: impossible."""
    r = lmi_seed(J, beta)
    assert not r.feasible
    assert r.status == "infeasible"
    assert r.to_dict()["feasible"] is False


def test_corrected_lmi_is_feasible_for_a_small_delay_and_agrees_with_the_roots():
    r = lmi_corrected(J60, J60, 0.1)
    assert r.feasible and r.status == "optimal" and r.verified
    assert rightmost_roots(J60, J60, 0.1, distributed=True, count=2)[0].real < 0


def test_corrected_lmi_is_sound_and_conservative():
    """tau_lmi <= exact distributed margin (feasible => stable on [0, tau]); infeasible beyond the margin."""
    m = delay_margin(J60, J60, distributed=True)
    t_lmi = lmi_corrected_tau_max(J60, J60, m.tau, rtol=0.05)
    assert 0 < t_lmi < m.tau
    assert rightmost_roots(J60, J60, t_lmi, distributed=True, count=2)[0].real < 0
    assert not lmi_corrected(J60, J60, 1.05 * m.tau).feasible


def test_corrected_lmi_at_tau_zero_is_the_lyapunov_lmi():
    assert lmi_corrected(J60, J60, 0.0).feasible
    assert not lmi_corrected(np.array([[0.1]]), np.array([[0.0]]), 0.0).feasible
