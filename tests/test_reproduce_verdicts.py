"""Every ``uavgames reproduce`` row's verdict, and that it follows from the row's own evidence.

:data:`EXPECTED` lists the verdict of each of the rows (comment: the evidence it rests on).
:func:`implied` reads the numbers a row prints in ``ours`` / ``check`` and derives the verdict
they support by the rule written next to it (e.g. Theorem 3 claims stability for *every*
delay: a finite delay margin or a right-half-plane root at 2 s makes it ``fails``), so a row
whose verdict no longer follows from what it computed -- say one that always says ``holds`` --
fails here even if its text is unchanged.

Cost: the rows that need no quadrotor simulation (about 30 s in all, mostly the pursuit rows)
run here by default.  The simulation-backed rows (``SLOW``, about 90 s) run here only with
``UAVGAMES_SLOW_ROWS=1``; by default their verdicts are asserted by
``tests/test_reproduce_baseline.py`` (exact verdict and every printed number against
``tests/data/reproduce_rows_801de03.json``, to 1e-3), ``tests/containment/test_rows.py`` and
``tests/flight/test_kind.py``, and :func:`test_baseline_rows_verdicts_follow_from_their_evidence`
checks that the baseline's verdicts follow from the baseline's evidence -- which, with the
baseline test, makes today's verdicts follow from today's evidence.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from uavgames.reproduce import experiments

EXPECTED = {
    "error-matrix": "holds",  # max Re eig J = -1.75 < 0
    "hover": "holds",  # mu = m g
    "lyapunov-ideal": "holds",  # simulated dV/dt < 0
    "step-region": "differs",  # converges with F = F_d; with the PID loop only up to 1.75 m steps
    "single-circle": "holds",
    "single-figure8": "holds",
    "formation-undirected": "holds",
    "formation-directed": "holds",
    "fig6-vs-fig7": "differs",  # the followers' paths differ by 0.74 m
    "formation-2uav-circle": "holds",
    "formation-2uav-figure8": "holds",
    "packet-loss": "holds",  # final formation error < 1 cm with 10 % loss
    "theorem2": "holds",
    "theorem3-delay": "fails",  # delay margin 1.1 s < 2 s, root at +0.048 at tau = 2 s, |x| grows
    "fig8-physical": "holds",  # own state undelayed: delay independent
    "theorem4-lmi": "fails",  # (2.57) infeasible for every P, S
    "hinf-4.58": "differs",  # 4e-3 off, above the printed rounding 5e-5
    "hinf-4.59": "differs",  # 5.8e-5 off, above the printed rounding 5e-5
    "hinf-alg1": "holds",
    "hinf-alg2": "holds",
    "hinf-alg3": "holds",
    "hinf-alg4": "differs",  # 1.4e-6, not the seed's 0.84
    "hinf-gamma-star": "holds",  # 0.05 is the Nash OPFB L2 gain (and Theorem 6's level to 5e-3)
    "hinf-gamma-star-kleinman": "differs",  # 0.49 matches none of our levels (0.064)
    "pursuit-theorem2": "holds",
    "pursuit-lemma3": "holds",  # the bound holds on 201/201 starts
    "pursuit-fig17": "differs",  # the fleeing evader is never captured: closest 0.302 m > 0.25 m
    "pursuit-figs18-19": "holds",
    "pursuit-rigid": "holds",
    "pursuit-irl": "holds",
    "mlf-eigenvalues": "differs",  # 3, 2, 1, 1 vs the seed's 3, 0.667, 0.333, 0.333
    "mlf-remark17": "fails",  # not diagonalisable (a Jordan block)
    "mlf-sign": "differs",  # (5.13)'s sign is unstable, the opposite sign Hurwitz
    "mlf-theorem10": "holds",
    "mlf-theorem11": "holds",
    "mlf-l2-gain": "fails",  # 12.2 > gamma = 3
    "mlf-containment": "holds",
    "mlf-thrust": "differs",  # m g = 4.5813 N, not 4.5126 N
    "flight-loss-10": "holds",
}

SLOW = {"lyapunov-ideal", "step-region", "single-circle", "single-figure8", "formation-undirected",
        "formation-directed", "fig6-vs-fig7", "formation-2uav-circle", "formation-2uav-figure8", "packet-loss",
        "fig8-physical", "mlf-l2-gain", "mlf-containment", "mlf-thrust", "flight-loss-10"}

NUM = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"


def _num(pattern: str, text: str) -> float:
    m = re.search(pattern.replace("#", f"({NUM})"), text)
    assert m, (pattern, text)
    return float(m.group(1))


def _nums(pattern: str, text: str) -> list[float]:
    return [float(x) for x in re.findall(pattern.replace("#", f"({NUM})"), text)]


def _list(after: str, text: str) -> list[float]:
    m = re.search(re.escape(after) + r"\s*\[?((?:" + NUM + r"(?:,\s*)?)+)", text)
    assert m, (after, text)
    return [float(x) for x in re.findall(NUM, m.group(1))]


def _hd(ok: bool, otherwise: str = "fails") -> str:
    return "holds" if ok else otherwise


def _formation(o, c):
    final = _num(r"worst final # m", o)
    limit = _num(r"smallest offset \(# m\)", c)
    return _hd("exit finished" in c and final < limit)


def implied(name: str, o: str, c: str) -> str:  # noqa: C901 - one rule per row
    """The verdict that row ``name``'s own evidence (``ours`` o, ``check`` c) supports."""
    if name == "error-matrix":
        return _hd(_num(r"max Re\(eig J\) = #", o) < 0)
    if name == "hover":
        mu, mg = _num(r"mu = # N", o), _num(r"m g = # N", c)
        return _hd(abs(mu - mg) <= 1e-6 * mg)
    if name == "lyapunov-ideal":
        return _hd(_num(r"max simulated dV/dt = #", o) < 0 and _num(r"predicted V' there = #", c) < 0)
    if name == "step-region":
        k, n = (int(x) for x in re.search(r"(\d+)/(\d+) steps converge", c).groups())
        ideal_ok, pid_ok = k == n, "the run ends" not in o  # seed: global under Assumption 1 (F = F_d)
        return "fails" if not ideal_ok else ("holds" if pid_ok else "differs")
    if name in ("single-circle", "single-figure8"):
        end, final = _num(r"at path end # m", o), _num(r"final # m", o)
        return _hd("exit finished" in c and final < 0.01 and final <= end)
    if name in ("formation-undirected", "formation-directed", "formation-2uav-circle", "formation-2uav-figure8"):
        return _formation(o, c)
    if name == "fig6-vs-fig7":  # the seed: "the same"; 1 cm is far below the formation errors
        return _hd(_num(r"two runs: # m", o) < 0.01, "differs")
    if name == "packet-loss":
        return _hd(_num(r"final # m", o) < 0.01 and _num(r"loss drawn: # %", o) >= 9.0)
    if name == "theorem2":
        eigs = _nums(r"max Re eig J\^c = #", o)
        return _hd(len(eigs) == 3 and max(eigs) < 0 and c.count("True") == 3 and "False" not in c)
    if name == "theorem3-delay":  # claim: stable for every delay
        rho = _num(r"sup_w rho = #", o)
        root = _num(r"rightmost root at tau = 2 s: #", o)
        x0, x1 = _num(r"\|x\| # ->", c), _num(r"-> # in", c)
        independent = "delay margin none" in o and rho <= 1
        return _hd(independent and root < 0 and x1 < x0)
    if name == "fig8-physical":
        return _hd(_num(r"rightmost root #", o) < 0 and _num(r"final # m", c) < 0.01 and "(finished)" in c)
    if name == "theorem4-lmi":
        return _hd("feasible: True" in o)
    if name in ("hinf-4.58", "hinf-4.59"):  # printed to 4 decimals: agreement means |diff| <= 5e-5
        diff = _num(r"\| = #", o)
        return _hd(diff <= 5e-5, "differs")
    if name in ("hinf-alg1", "hinf-alg2", "hinf-alg3"):
        return _hd(_num(r"max \|K - K_nash\| = #", o) < 1e-6)
    if name == "hinf-alg4":
        return _hd(abs(_num(r"\|\|_2 = #", o) - 0.84) < 0.01, "differs")
    if name == "hinf-gamma-star":
        levels = _nums(r"(?:gamma\* =|from|gain) #", o)
        return _hd(any(abs(v - 0.05) <= 5e-3 for v in levels) and "matches: none" not in c, "differs")
    if name == "hinf-gamma-star-kleinman":
        level = _num(r"2 gamma\^-2 DD': #", o)
        return _hd(abs(level - 0.49) <= 5e-3 and "matches: none" not in c, "differs")
    if name == "pursuit-theorem2":
        return _hd(o.count("captured at") == 2 and c.count("True") == 2)
    if name == "pursuit-lemma3":
        k, n = (int(x) for x in re.search(r"holds on (\d+)/(\d+) starts", o).groups())
        return _hd(k == n and _num(r"measured # s", o) <= _num(r"bound # s", o))
    if name == "pursuit-fig17":  # the seed: the pursuer captures in both games
        nash = "Nash evader: captured" in o
        radius = _num(r"capture radius # m", c)
        fleeing = "fleeing evader: captured" in o or _num(r"closest approach # m", o) <= radius
        return "holds" if nash and fleeing else ("differs" if nash else "fails")
    if name == "pursuit-figs18-19":
        vs = [(float(a), float(b)) for a, b in re.findall(rf"max \|v_[pe]\| ({NUM}) <= ({NUM})", o)]
        bounded = all(a <= b + 1e-9 for a, b in vs)
        return _hd(len(vs) == 4 and bounded and max(_nums(r"residual #", o)) < 1e-8)
    if name == "pursuit-rigid":
        return _hd("captured at" in o)
    if name == "pursuit-irl":
        return _hd("converged: True" in o and "captured" in o)
    if name == "mlf-eigenvalues":
        seed = [3.0, 0.667, 0.333, 0.333]
        ours = _list("", o.split("(")[0])
        same = len(ours) == 4 and all(abs(a - b) < 1e-3 for a, b in zip(sorted(ours), sorted(seed)))
        return _hd(same, "differs")
    if name == "mlf-remark17":
        return _hd("all hold" in o and "diagonalisable = True" in o)
    if name == "mlf-sign":
        printed, flipped = _num(r"with \(5.13\): max Re eig #", o), _num(r"\+c_i K_i xi_i: #", o)
        return "holds" if printed < 0 else ("differs" if flipped < 0 else "fails")
    if name == "mlf-theorem10":
        return _hd(_num(r"/ \|\|Q_i\|\| = #", o) >= 0 and _num(r"/ \|\|P_i\|\| = #", o) < 1e-8)
    if name == "mlf-theorem11":
        eigs = _nums(r"(?:max Re eig|\(5.21\)|xi) #", o.split("L2 gain")[0])
        gains = _list("cost output", o)
        gamma = _num(r"\(gamma #\)", o)
        return _hd("(5.50) holds: True" in o and len(eigs) == 3 and max(eigs) < 0 and max(gains) <= gamma)
    if name == "mlf-l2-gain":
        return _hd(_num(r"all followers: #", o) <= 3.0)
    if name == "mlf-containment":
        final = _list("t = 60 s:", o)
        start = _list("(start:", o)
        return _hd(len(final) == len(start) == 4 and all(f * 1000 <= s for f, s in zip(final, start)))
    if name == "mlf-thrust":
        finals = _list("final thrust", o)
        ours_mg = _num(r"; m g = # N", o)
        seed_mg = 4.5126
        assert all(abs(f - ours_mg) < 1e-3 for f in finals), o  # it does converge, to our m g
        return _hd(abs(seed_mg - ours_mg) < 1e-3, "differs")
    if name == "flight-loss-10":
        return _hd("all IDLE = True" in o and re.search(r"\b0 failsafe events", o) is not None)
    raise KeyError(name)


def test_every_row_is_listed():
    names = list(experiments())
    assert len(names) == 39 and set(names) == set(EXPECTED)
    assert SLOW <= set(EXPECTED)


def test_expected_verdicts_are_not_all_the_same():
    assert {v: list(EXPECTED.values()).count(v) for v in ("holds", "fails", "differs")} == \
        {"holds": 25, "fails": 4, "differs": 10}


_SLOW_ON = os.environ.get("UAVGAMES_SLOW_ROWS") == "1"


@pytest.mark.parametrize("name", [n for n in EXPECTED if n not in SLOW] +
                         [pytest.param(n, marks=pytest.mark.skipif(not _SLOW_ON, reason="UAVGAMES_SLOW_ROWS=1 runs it;"
                                                                    " its verdict is asserted by the baseline tests"))
                          for n in EXPECTED if n in SLOW])
def test_row_verdict_follows_from_its_evidence(name):
    row = experiments()[name]().to_dict()
    assert row["verdict"] == EXPECTED[name], (name, row["ours"], row["check"])
    assert implied(name, row["ours"], row["check"]) == EXPECTED[name], (name, row["ours"], row["check"])


def test_baseline_rows_verdicts_follow_from_their_evidence():
    """The stored 24-row baseline (its verdicts are what test_reproduce_baseline asserts today)."""
    base = json.loads((Path(__file__).parent / "data" / "reproduce_rows_801de03.json").read_text())["rows"]
    names = list(experiments())[: len(base)]
    assert len(base) == 24
    for name, row in zip(names, base):
        assert row["verdict"] == EXPECTED[name], name
        assert implied(name, row["ours"], row["check"]) == row["verdict"], (name, row["ours"], row["check"])


@pytest.mark.parametrize("name, ours, check, verdict", [
    ("theorem3-delay", "sup_w rho = 0.9000 (<= 1), largest certified beta = 1.0000; delay margin none; rightmost "
     "root at tau = 2 s: -0.0476 +1.2424j", "time-domain (2.48) from the scenario's initial error: |x| 0.50 -> "
     "1.2e-03 in 60 s", "holds"),
    ("error-matrix", "max Re(eig J) = 0.0100", "", "fails"),
    ("hinf-4.58", "max |K_ours - K_seed| = 4.00e-05 (largest at [2,3])", "", "holds"),
    ("mlf-l2-gain", "all followers: 2.9 (Hamiltonian check 2.9)", "", "holds"),
    ("pursuit-lemma3", "scenario start: measured 1.725 s <= bound 5.016 s; bound holds on 200/201 starts", "", "fails"),
])
def test_the_rules_can_give_the_other_verdict(name, ours, check, verdict):
    assert implied(name, ours, check) == verdict
