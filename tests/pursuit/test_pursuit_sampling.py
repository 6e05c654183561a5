"""sim.sample_dt of kind pursuit: the stored samples thin out, the metrics (over every step) do not change."""

import numpy as np
import pytest

from uavgames.core.registry import load_scenario, run
from uavgames.errors import ScenarioError


@pytest.mark.parametrize("name", ["pe-5-4", "pe-5-4-rigid"])
def test_sample_dt_thins_the_samples_not_the_metrics(name):
    full = run(load_scenario(name))
    dt = load_scenario(name).sim.dt
    thin = run(load_scenario(name, [f"sim.sample_dt={5 * dt}"]))
    assert thin.metrics == full.metrics
    k = full.game.t.shape[0]
    keep = np.flatnonzero((np.arange(k) % 5 == 0) | (np.arange(k) == k - 1))
    np.testing.assert_array_equal(thin.game.t, full.game.t[keep])
    np.testing.assert_array_equal(thin.game.xi_p, full.game.xi_p[keep])
    assert thin.game.t[-1] == full.game.t[-1]  # the capture (or the time limit) stays the last sample
    np.testing.assert_array_equal(thin.game.min_distance, full.game.min_distance)


def test_sample_dt_must_fit_dt():
    with pytest.raises(ScenarioError, match="whole multiple of dt"):
        load_scenario("pe-5-4", ["sim.sample_dt=0.015"])
