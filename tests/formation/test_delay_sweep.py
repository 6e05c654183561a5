"""Analysis vs simulation across the computed delay margin (the seed's form 2.48)."""

import numpy as np
import pytest

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import delay_margin, rightmost_roots, simulate_dde
from uavgames.formation.matrices import formation_matrix
from uavgames.graphs import Digraph

GRAPHS = {
    "2.59": Digraph([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]),
    "2.60": Digraph([[0, 0], [1, 0]], [1, 0]),
}


@pytest.mark.parametrize("name", list(GRAPHS))
def test_simulation_agrees_with_margin_on_both_sides(name):
    J = formation_matrix(GRAPHS[name], BacksteppingGains())
    m = delay_margin(J, J)  # (2.48) with beta = 1
    assert m.stable_at_zero and np.isfinite(m.tau)
    x0 = np.random.default_rng(0).normal(size=J.shape[0])
    below = simulate_dde(J, J, 0.85 * m.tau, x0, 150.0, dt=0.01)
    above = simulate_dde(J, J, 1.15 * m.tau, x0, 150.0, dt=0.01)
    r_below = rightmost_roots(J, J, 0.85 * m.tau, count=1)[0].real
    r_above = rightmost_roots(J, J, 1.15 * m.tau, count=1)[0].real
    assert r_below < 0 < r_above
    # the simulated error decays below the margin and grows above it (second
    # half of the run: L+G of a chain is one Jordan block, so t^k e^{lambda t}
    # transients dominate early on)
    assert below.growth_rate(75.0) < 0 < above.growth_rate(75.0)
    k = np.searchsorted(below.t, 75.0)
    assert np.linalg.norm(below.x[-1]) < np.linalg.norm(below.x[k])
    assert np.linalg.norm(above.x[-1]) > 3 * np.linalg.norm(above.x[k])


def test_seed_delay_experiment_is_beyond_the_margin():
    """Section 2.4.3.3 flies (2.59) with a 2 s delay; the seed's own (2.48) loses
    stability at about 1.10 s (docs/seed-notes.md, D3)."""
    J = formation_matrix(GRAPHS["2.59"], BacksteppingGains())
    m = delay_margin(J, J)
    assert 1.0 < m.tau < 1.2
    assert rightmost_roots(J, J, 2.0, count=1)[0].real > 0
