"""Critical attenuation levels (end of seed section 4.4)."""

import numpy as np
import pytest

from uavgames.hinf.certificate import sufficient_condition_margin
from uavgames.hinf.designs import alg1, alg2
from uavgames.hinf.gamma_star import critical_levels, gamma_star_gare, gamma_star_sufficient
from uavgames.errors import RiccatiError
from uavgames.linalg import solve_gare, solve_gare_hamiltonian
from uavgames.models import f16_lateral as f16m

from .conftest import random_plant


def _bisect_hamiltonian(pl, lo, hi, rtol=1e-10):
    def ok(g):
        try:
            solve_gare_hamiltonian(pl.A, pl.B, pl.Q, pl.R, pl.D, g)
        except RiccatiError:
            return False
        return True

    assert ok(hi) and not ok(lo)
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("which", ["f16", 0, 1])
def test_gare_gamma_star_scipy_and_hamiltonian_solvers_agree(f16, which):
    pl = f16 if which == "f16" else random_plant(which)
    lo, hi = gamma_star_gare(pl.A, pl.B, pl.Q, pl.R, pl.D)
    assert hi - lo <= 1e-10 * hi
    ham = _bisect_hamiltonian(pl, 0.5 * hi, 2 * hi)
    assert ham == pytest.approx(hi, rel=1e-7)
    solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, hi * (1 + 1e-6))
    with pytest.raises(RiccatiError):
        solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, lo * (1 - 1e-6))


def test_f16_levels_and_the_seeds_two_values(f16):
    lv = critical_levels(f16)
    assert lv.gare == pytest.approx(0.037137, abs=1e-6)
    # closed forms: B R^-1 B' = diag(20.2^2 / R_ii) on the actuators, D D' = diag(9, 4) there
    r = np.diag(f16.R)
    lam = max(9 * r[0] / 20.2**2, 4 * r[1] / 20.2**2)
    assert lv.theorem6 == pytest.approx(np.sqrt(lam), rel=1e-12)
    assert lv.sufficient == pytest.approx(np.sqrt(2 * lam), rel=1e-12)
    assert lv.sufficient == pytest.approx(0.064166, abs=1e-6)
    # the sufficient condition switches exactly there
    assert sufficient_condition_margin(f16.B, f16.R, f16.D, lv.sufficient * (1 + 1e-9)) >= 0
    assert sufficient_condition_margin(f16.B, f16.R, f16.D, lv.sufficient * (1 - 1e-6)) < 0
    # the L2 gain the Nash OPFB loop achieves (independent of gamma above ~0.2) is the seed's "0.05"
    assert round(lv.opfb_l2_gain, 2) == f16m.GAMMA_STAR_SEED
    assert round(lv.theorem6, 2) == f16m.GAMMA_STAR_SEED
    assert round(lv.gare, 2) != f16m.GAMMA_STAR_SEED
    # no definition gives the seed's 0.49
    for v in (lv.gare, lv.sufficient, lv.theorem6, lv.opfb_l2_gain, lv.opfb_crossing):
        assert abs(v - f16m.GAMMA_STAR_KLEINMAN_SEED) > 0.4
    assert lv.gare < lv.opfb_crossing < lv.opfb_l2_gain < f16.gamma


def test_kleinman_algorithms_converge_below_the_sufficient_condition(f16):
    """Algorithms 1-2 need only gamma > GARE gamma*, not B R^-1 B' >= 2 gamma^-2 D D' (seed-notes, H13)."""
    _, hi = gamma_star_gare(f16.A, f16.B, f16.Q, f16.R, f16.D, rtol=1e-8)
    g = 1.05 * hi
    pl = f16.with_(gamma=g)
    assert sufficient_condition_margin(pl.B, pl.R, pl.D, g) < 0
    ref = solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, g)
    for fn in (alg1, alg2):
        d = fn(pl)
        assert d.converged and not d.certificate.sufficient_condition
        assert np.linalg.norm(d.F - ref.K) <= 1e-8 * np.linalg.norm(ref.K)


def test_unmatched_disturbance_never_satisfies_the_sufficient_condition():
    B = np.array([[0.0], [1.0]])
    D = np.array([[1.0], [0.0]])
    assert gamma_star_sufficient(B, np.eye(1), D) == float("inf")
    assert gamma_star_sufficient(B, np.eye(1), 2 * B) == pytest.approx(np.sqrt(2 * 4.0))
