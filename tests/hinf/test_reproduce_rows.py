"""Chapter-4 rows for `uavgames reproduce`: shape, and verdicts computed (not copied)."""

import pytest

from uavgames.hinf.reproduce_rows import EXPERIMENTS, rows

KEYS = {"experiment", "seed", "ours", "check", "verdict"}


@pytest.fixture(scope="module")
def all_rows():
    return [r.to_dict() for r in rows()]


def test_rows_cover_the_chapter(all_rows):
    assert len(all_rows) == len(EXPERIMENTS)
    assert {"hinf-4.58", "hinf-4.59", "hinf-alg1", "hinf-alg2", "hinf-alg3", "hinf-alg4",
            "hinf-gamma-star", "hinf-gamma-star-kleinman"} == set(EXPERIMENTS)
    for r in all_rows:
        assert set(r) == KEYS
        assert r["verdict"] in {"holds", "fails", "differs"}
        assert all(isinstance(r[k], str) and r[k] for k in KEYS)


def test_verdicts(all_rows):
    v = {name: r["verdict"] for name, r in zip(EXPERIMENTS, all_rows)}
    assert v == {
        "hinf-4.58": "differs",  # 4e-3 > printed rounding
        "hinf-4.59": "differs",  # 5.8e-5 > printed rounding
        "hinf-alg1": "holds",
        "hinf-alg2": "holds",
        "hinf-alg3": "holds",
        "hinf-alg4": "differs",  # ours 1e-6; the seed's literal form is not identifiable
        "hinf-gamma-star": "holds",  # 0.05 = Theorem 6 condition level, not the GARE gamma*
        "hinf-gamma-star-kleinman": "differs",  # 0.49 vs 0.064
    }


def test_single_experiment_callable():
    r = EXPERIMENTS["hinf-alg1"]().to_dict()
    assert r["verdict"] == "holds" and "iterations" in r["ours"]
