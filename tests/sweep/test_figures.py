"""Summary figures, checked through their data: statistics per grid value and the computed delay margin."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.core.registry import get_kind, validate
from uavgames.errors import SweepError
from uavgames.sweep.figures import pick_metrics, sweep_figures, write_figures
from uavgames.sweep.spec import build_spec
from uavgames.sweep.store import rows_to_table

SHORT = ["sim.t_final=0.5", "seed_form.t_final=1.0", "links.loss.kind=bernoulli"]


def _table(spec, metric):
    """A table of made-up results: ``metric(point) -> value`` (no simulation)."""
    recs = [{"key": p.key, "exit_reason": "finished", "message": "", "error": None, "elapsed_s": 0.0,
             "batched": False, "pid": 1, "metrics": {"worst_rms_formation_error_m": metric(p), "t_end_s": 0.5}}
            for p in spec.points]
    return rows_to_table(spec, list(spec.points), recs)


def _err(p):
    d = dict(p.params)
    return d["seed_form.tau"] * 10 + 100 * d.get("links.loss.p", 0) + p.sample


def test_delay_sweep_figure_data_and_margin(tmp_path):
    spec = build_spec("formation-directed-delay", ["seed_form.tau=0.5,1.0,1.5", "links.loss.p=0.0,0.1"],
                      samples=2, set_=SHORT)
    figs = sweep_figures(spec, _table(spec, _err))
    by_key = {f.key: f for f in figs}
    assert set(by_key) == {"seed_form.tau", "links.loss.p"}
    f = by_key["seed_form.tau"]
    assert f.metrics == ("worst_rms_formation_error_m",)  # the kind's default present in the table
    want = get_kind("formation").analyze(validate(spec.points[0].data), model="seed")["delay_margin_s"]
    assert f.margins == (pytest.approx(want),) and want == pytest.approx(1.10, abs=0.01)  # seed (2.48) on (2.59)
    (ax,) = f.figure.axes
    vlines = [ln for ln in ax.get_lines() if np.allclose(ln.get_xdata(), want)]
    assert len(vlines) == 1  # the margin drawn as a vertical line
    lo, hi = f.series["worst_rms_formation_error_m"]  # one line per loss rate
    assert (lo.label, hi.label) == ("links.loss.p=0.0", "links.loss.p=0.1")
    np.testing.assert_allclose(lo.x, [0.5, 1.0, 1.5])
    np.testing.assert_allclose(lo.mean, [5.5, 10.5, 15.5])  # mean over the two samples
    np.testing.assert_allclose(hi.mean, [15.5, 20.5, 25.5])
    np.testing.assert_allclose(lo.std, [0.5] * 3)
    np.testing.assert_allclose(lo.lo, [5, 10, 15])
    np.testing.assert_array_equal(lo.count, [2, 2, 2])
    assert by_key["links.loss.p"].margins == ()  # not a delay key
    written = write_figures(figs, tmp_path)
    assert [w.path.name for w in written] == ["sweep-seed_form.tau.png", "sweep-links.loss.p.png"]
    assert all(w.path.stat().st_size > 1000 for w in written)


def test_link_delay_without_a_finite_margin():
    spec = build_spec("formation-directed-delay", ["links.delay.tau=0.5,1.0"], set_=["sim.t_final=0.5"])
    (f,) = sweep_figures(spec, _table(spec, lambda p: 1.0))
    assert f.margins == (None,) and "delay-independent" in f.note  # (2.58)-(2.59): the seed's gains
    assert not [ln for ln in f.figure.axes[0].get_lines() if len(set(ln.get_xdata())) == 1]


def test_null_metrics_are_left_out_and_metric_choice():
    spec = build_spec("formation-directed-delay", ["seed_form.tau=0.5,1.0"], set_=["sim.t_final=0.5"])
    table = _table(spec, lambda p: None if p.index == 0 else 2.0)
    (f,) = sweep_figures(spec, table, ["worst_rms_formation_error_m", "t_end_s"], analyze=False)
    (s,) = f.series["worst_rms_formation_error_m"]
    assert np.isnan(s.mean[0]) and s.count[0] == 0 and s.mean[1] == 2.0
    assert pick_metrics(spec, table, ["t_end_s"]) == ("t_end_s",)
    with pytest.raises(SweepError, match="--metric nope"):
        pick_metrics(spec, table, ["nope"])
