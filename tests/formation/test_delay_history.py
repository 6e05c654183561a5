"""The constant link delay of a formation scenario, against the senders' own history at ``t - tau``.

The expected values are never read back from the :class:`~uavgames.formation.links.LinkBuffer`
under test: (1) the scenario's law is fed nodes on known analytic trajectories and what each
follower receives must be the sender's analytic state at ``max(t - tau, 0)``; (2) a short run of
the scenario on the quadrotor simulator, where what is received must be the simulator's own
recorded state ``tau`` seconds earlier.
"""

import numpy as np

import uavgames.formation.law as law_mod
from uavgames.core.registry import load_scenario, run
from uavgames.models.layout import N_STATE, POS, VEL

SCENARIO = "formation-directed-delay"  # chain (2.59): leader -> 1 -> 2 -> 3, tau = 2 s


def _spy(monkeypatch):
    """Record (t-free) what the law hands to consensus_errors as the received positions/velocities."""
    seen = []
    real = law_mod.consensus_errors

    def spy(formation, edges, scatter, deg, pos, vel, rx_pos, rx_vel):
        seen.append((np.array(rx_pos, copy=True), np.array(rx_vel, copy=True)))
        return real(formation, edges, scatter, deg, pos, vel, rx_pos, rx_vel)

    monkeypatch.setattr(law_mod, "consensus_errors", spy)
    return seen


def _analytic(t):
    """Node n (0 leader, 1..3 followers): p_n(t) = c_n + v_n t + a_n sin(w_n t); its velocity."""
    n = np.arange(4)[:, None]
    c = np.hstack([1.5 * n, 0.2 * n, np.ones((4, 1))])
    v = np.array([[0.3, -0.1, 0.05]]) * (1 + n)
    a = np.array([[0.5, 0.4, 0.1]])
    w = 0.7 + 0.3 * n
    return c + v * t + a * np.sin(w * t), v + a * w * np.cos(w * t)


def test_scenario_followers_receive_the_senders_analytic_state_tau_late(monkeypatch):
    scn = load_scenario(SCENARIO)
    tau = float(scn.links.delay.tau)
    assert scn.links.delay.kind == "constant" and tau == 2.0
    law = scn.to_domain().law
    dt = 0.01
    times = np.arange(int(round(3.5 / dt)) + 1) * dt
    law.start(times, (4,))
    src, dst = law.edges.src, law.edges.dst
    # the links are the graph's: leader -> 1 (pinning), 1 -> 2 and 2 -> 3 (adjacency of (2.59))
    assert sorted(zip(src.tolist(), dst.tolist())) == [(0, 1), (1, 2), (2, 3)]
    seen = _spy(monkeypatch)
    checked_late = 0
    for k, t in enumerate(times):
        x = np.zeros((4, N_STATE))
        x[:, POS], x[:, VEL] = _analytic(t)
        law(k, t, x)
        rx_pos, rx_vel = seen[-1]
        p_then, v_then = _analytic(max(t - tau, 0.0))
        # 100 Hz samples of a smooth signal, interpolated linearly: error <= h^2/8 max|p''| ~ 3e-5
        np.testing.assert_allclose(rx_pos, p_then[src], atol=5e-5, err_msg=f"t = {t}")
        np.testing.assert_allclose(rx_vel, v_then[src], atol=5e-5, err_msg=f"t = {t}")
        if t > tau + 0.5:
            # and not the present, nor half the delay
            assert np.min(np.abs(rx_pos - _analytic(t)[0][src]).max(axis=1)) > 0.1
            assert np.min(np.abs(rx_pos - _analytic(t - tau / 2)[0][src]).max(axis=1)) > 0.05
            checked_late += 1
    assert checked_late > 50


def test_scenario_run_received_states_are_the_simulated_states_tau_earlier(monkeypatch):
    """The scenario on the simulator (tau shortened to 0.3 s, 1.2 s run): at each control step what
    each link delivers is the simulator's recorded state of the sender 0.3 s before (a whole number
    of control steps, so no interpolation)."""
    scn = load_scenario(SCENARIO, ["links.delay.tau=0.3", "sim.t_final=1.2", "seed_form.enabled=false",
                                   "sim.engine=reference"])  # the spy watches the numpy LinkBuffer
    seen = _spy(monkeypatch)
    res = run(scn)
    sim = res.sim
    dt = sim.control_dt
    lag = int(round(0.3 / dt))
    src = res.built.law.edges.src
    assert len(seen) == sim.t.size - 1 or len(seen) == sim.t.size
    moved = 0
    for k, (rx_pos, rx_vel) in enumerate(seen):
        then = sim.states[max(k - lag, 0)]
        np.testing.assert_allclose(rx_pos, then[src][:, POS], rtol=0, atol=1e-12, err_msg=f"step {k}")
        np.testing.assert_allclose(rx_vel, then[src][:, VEL], rtol=0, atol=1e-12, err_msg=f"step {k}")
        if k > lag and np.abs(sim.states[k][src][:, POS] - then[src][:, POS]).max() > 1e-4:
            moved += 1
    assert moved > 100  # the senders move: a zero-delay link would not pass
