"""``uavgames reproduce`` gives the same rows and numbers as before the one-house refactor.

The baseline ``tests/data/reproduce_rows_801de03.json`` is ``uavgames reproduce --json`` at
commit 801de03.  Claims, seed text and verdicts must match exactly; in ``ours`` and ``check``
the words must match exactly and every printed number to 1e-3 relative (the printed digits:
a change of the computation shows up far above that, a different BLAS far below), with
numbers below 1e-9 compared only by being below 1e-9 (round-off residuals).
``tools/compare_reproduce.py`` does the exact byte-for-byte comparison.
"""

import json
import math
import re
from pathlib import Path

import pytest

from uavgames.reproduce import experiments, run_rows

BASELINE = json.loads((Path(__file__).parent / "data" / "reproduce_rows_801de03.json").read_text())["rows"]
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _close(a: str, b: str) -> bool:
    x, y = float(a), float(b)
    if abs(x) < 1e-9 and abs(y) < 1e-9:
        return True
    return math.isclose(x, y, rel_tol=1e-3, abs_tol=0.0)


ITERATIONS = re.compile(r"\((\d+) it\.\)")


def _same(before: str, after: str) -> bool:
    # an iteration count of an iteration stopped by a threshold moves by one with the numpy/scipy build:
    # F-16 Algorithm 2 at 1.05 GARE gamma* took 98 iterations with the build of 801de03 and takes 97 with
    # numpy 2.4.6 / scipy 1.17.1 (801de03's own code, checked in a worktree): counts may differ by one
    its_b, its_a = ITERATIONS.findall(before), ITERATIONS.findall(after)
    if len(its_b) != len(its_a) or any(abs(int(a) - int(b)) > 1 for a, b in zip(its_a, its_b)):
        return False
    before, after = ITERATIONS.sub("(# it.)", before), ITERATIONS.sub("(# it.)", after)
    if NUMBER.sub("#", before) != NUMBER.sub("#", after):
        return False
    return all(_close(a, b) for a, b in zip(NUMBER.findall(before), NUMBER.findall(after)))


@pytest.fixture(scope="module")
def rows():
    return [r.to_dict() for r in run_rows(list(experiments())[: len(BASELINE)])]


def test_same_experiments_in_the_same_order():
    """The baseline's rows come first, in their order; kinds added since append theirs."""
    names = list(experiments())
    assert len(names) >= len(BASELINE) and all(not n.startswith("pursuit") for n in names[: len(BASELINE)])


def test_rows_match_the_baseline(rows):
    assert [r["experiment"] for r in rows[: len(BASELINE)]] == [r["experiment"] for r in BASELINE]
    for before, after in zip(BASELINE, rows):
        assert set(after) == set(before)
        for key in ("experiment", "seed", "verdict"):
            assert after[key] == before[key], (key, before["experiment"])
        for key in ("ours", "check"):
            assert _same(before[key], after[key]), (before["experiment"], key, before[key], after[key])


def test_the_comparison_can_fail():
    assert _same("margin 1.104 s, residual 3e-15", "margin 1.1041 s, residual 8e-16")
    assert not _same("margin 1.104 s", "margin 1.204 s")
    assert not _same("feasible: False", "feasible: True")
    assert _same("alg2 converges (98 it.)", "alg2 converges (97 it.)")
    assert not _same("alg2 converges (98 it.)", "alg2 converges (96 it.)")
    assert not _same("alg2 converges (98 it.)", "alg2: ConvergenceError")
