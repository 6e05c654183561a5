"""Every ``mlf-*`` reproduce row's verdict, and the numbers each one rests on (seed-notes C1-C8)."""

from __future__ import annotations

import re

import pytest

from uavgames.containment.rows import ROWS, SEED_EIGS, SEED_THRUST
from uavgames.core.verdict import DIFFERS, FAILS, HOLDS

EXPECTED = {
    "mlf-eigenvalues": DIFFERS,  # C3: 3, 2, 1, 1, not 3, 0.667, 0.333, 0.333
    "mlf-remark17": FAILS,  # C2: a Jordan block
    "mlf-sign": DIFFERS,  # C4: (5.13)'s sign is unstable, Theorem 11's is not
    "mlf-theorem10": HOLDS,
    "mlf-theorem11": HOLDS,
    "mlf-l2-gain": FAILS,  # C5: 12.2 > gamma = 3
    "mlf-containment": HOLDS,
    "mlf-thrust": DIFFERS,  # C6: m g = 4.5813 N, not 4.5126 N
}


def test_every_row_is_listed():
    assert set(ROWS) == set(EXPECTED)


@pytest.fixture(scope="module")
def rows():
    return {name: fn() for name, fn in ROWS.items()}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_row_verdict(rows, name):
    r = rows[name]
    assert r.verdict is EXPECTED[name], (name, r.ours)
    assert r.scenario == "mlf-quadrotor" and r.equation


def _numbers(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", text)]


def test_the_numbers_behind_the_verdicts(rows):
    assert _numbers(rows["mlf-eigenvalues"].ours)[:4] == [3.0, 2.0, 1.0, 1.0]
    assert _numbers(rows["mlf-eigenvalues"].seed) == list(SEED_EIGS)
    sign = _numbers(rows["mlf-sign"].ours)
    assert sign[-2] > 0 > sign[-1]  # "(5.13): max Re eig +17.3 ...; with u_i = +c_i K_i xi_i: -0.138"
    l2 = _numbers(rows["mlf-l2-gain"].ours)
    assert l2[0] == pytest.approx(12.2, abs=0.05) and l2[0] == pytest.approx(l2[1], rel=1e-3)
    assert l2[2] == pytest.approx(l2[0], rel=5e-3)  # simulated
    thrust = _numbers(rows["mlf-thrust"].ours)
    assert all(t == pytest.approx(0.467 * 9.81, rel=1e-4) for t in thrust[:4])
    assert thrust[-1] == pytest.approx(SEED_THRUST / 9.81, abs=1e-4)
