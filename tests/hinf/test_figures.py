"""Scenario hinf-f16 figures (Figs 20-25) and the computation behind them."""

import numpy as np

from uavgames.hinf.f16_run import simulate_linear
from uavgames.hinf.figures import hinf_f16_figures


def test_hinf_f16_figures_written(tmp_path):
    paths = hinf_f16_figures(tmp_path / "figs")
    names = [p.name for p in paths]
    assert names == ["fig20_open_loop.png", "fig21_nash_worst_case.png", "fig22_alg1_alg2_K.png",
                     "fig23_alg1_N.png", "fig24_alg3_K.png", "fig25_alg4.png"]
    for p in paths:
        assert p.exists() and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10_000


def test_simulate_linear_is_exact():
    A = np.array([[0.0, 1.0], [-4.0, 0.0]])  # x1 = cos(2t) from (1, 0)
    t, X = simulate_linear(A, np.array([1.0, 0.0]), 3.0, 0.01)
    assert np.allclose(X[:, 0], np.cos(2 * t), atol=1e-12)
