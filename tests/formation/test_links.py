"""Link delays (interpolated) and packet loss (Bernoulli, Gilbert-Elliott)."""

import numpy as np
import pytest

from uavgames.errors import RateError
from uavgames.formation.links import DelaySpec, LinkBuffer, LinkModelError, LossSpec, link_delays


def _buffer(tau_fn, delivered, dt=0.01, Tp=None, steps=500, interpolate=True):
    return LinkBuffer(np.array([0, 1]), tau_fn, delivered, dt, Tp or dt, steps, 2, 1, interpolate)


def test_delay_not_multiple_of_step_is_interpolated_exactly_for_linear_signals():
    dt, steps = 0.01, 400
    tau = np.array([0.0333, 0.5071])
    buf = _buffer(lambda t: tau, np.ones((steps + 2, 2), bool), dt, steps=steps)
    for k in range(steps + 1):
        t = k * dt
        buf.push(k, np.array([[2.0 * t + 1.0], [-t]]))  # node 0: 2t+1, node 1: -t
        got = buf.receive(t)[:, 0]
        s = np.maximum(t - tau, 0.0)
        np.testing.assert_allclose(got, [2.0 * s[0] + 1.0, -s[1]], atol=1e-12)


def test_packet_period_and_zero_delay():
    dt, steps = 0.002, 100
    buf = LinkBuffer(np.array([0]), lambda t: np.zeros(1), np.ones((60, 1), bool), dt, 0.01, steps, 1, 1, True)
    seen = []
    for k in range(steps + 1):
        buf.push(k, np.array([[float(k)]]))
        seen.append(buf.receive(k * dt)[0, 0])
    # 100 Hz packets with 500 Hz control: the receiver holds the newest packet (0, 5, 10, ...)
    np.testing.assert_array_equal(seen[:12], [0, 0, 0, 0, 0, 5, 5, 5, 5, 5, 10, 10])
    with pytest.raises(RateError, match="whole multiple"):
        LinkBuffer(np.array([0]), lambda t: np.zeros(1), np.ones((60, 1), bool), dt, 0.003, steps, 1, 1, True)


def test_lost_packets_are_held_not_interpolated():
    dt, steps = 0.01, 20
    delivered = np.ones((steps + 2, 1), bool)
    delivered[5:9] = False
    buf = LinkBuffer(np.array([0]), lambda t: np.zeros(1), delivered, dt, dt, steps, 1, 1, False)
    seen = []
    for k in range(steps + 1):
        buf.push(k, np.array([[float(k)]]))
        seen.append(buf.receive(k * dt)[0, 0])
    np.testing.assert_array_equal(seen[:11], [0, 1, 2, 3, 4, 4, 4, 4, 4, 9, 10])


def test_bernoulli_loss_rate():
    rng = np.random.default_rng(1)
    ok = LossSpec(kind="bernoulli", p=0.1).sample(200_000, 3, rng)
    assert ok[0].all()
    rate = 1 - ok[1:].mean()
    # binomial standard error sqrt(p(1-p)/n) ~ 4e-4 for 6e5 draws: 5 sigma
    assert abs(rate - 0.1) < 5 * np.sqrt(0.09 / 6e5)


def test_gilbert_elliott_rate_and_bursts():
    spec = LossSpec(kind="gilbert-elliott", p_gb=0.02, p_bg=0.2, loss_good=0.0, loss_bad=1.0)
    assert spec.stationary_loss == pytest.approx(0.02 / 0.22)
    ok = spec.sample(300_000, 1, np.random.default_rng(2))[:, 0]
    lost = ~ok[1:]
    assert abs(lost.mean() - spec.stationary_loss) < 0.01
    # bursts: run lengths of losses are geometric with mean 1 / p_bg = 5
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    runs = edges[1::2] - edges[::2]
    assert runs.mean() == pytest.approx(5.0, rel=0.08)
    # i.i.d. loss at the same rate has much shorter bursts
    iid = LossSpec(kind="bernoulli", p=spec.stationary_loss).sample(300_000, 1, np.random.default_rng(3))[1:, 0]
    e2 = np.flatnonzero(np.diff(np.concatenate([[0], (~iid).astype(int), [0]])))
    assert (e2[1::2] - e2[::2]).mean() < 1.2


def test_time_varying_delay_is_bounded_and_per_link():
    spec = DelaySpec(tau=0.5, kind="sinusoid", amplitude=0.2, period=3.0)
    fn = link_delays(spec, np.array([1, 2, 2]), np.array([0, 1, 0]), np.random.default_rng(0))
    vals = np.array([fn(t) for t in np.linspace(0, 10, 2001)])
    assert vals.min() >= 0.3 - 1e-12 and vals.max() <= 0.7 + 1e-12
    assert np.ptp(vals[0]) > 0  # different phases per link
    per = DelaySpec(kind="per-link", per_link=np.array([[0, 0], [0.3, 0]]), leader=np.array([0.1, 0.2]))
    fn = link_delays(per, np.array([1, 2, 2]), np.array([0, 1, 0]), np.random.default_rng(0))
    np.testing.assert_allclose(fn(0.0), [0.1, 0.3, 0.2])


@pytest.mark.parametrize("kw, msg", [
    (dict(tau=-1.0), ">= 0"),
    (dict(tau=float("nan")), ">= 0"),
    (dict(kind="sinusoid", tau=0.1, amplitude=0.2), "amplitude <= tau"),
    (dict(kind="per-link"), "needs 'per_link'"),
    (dict(kind="bogus"), "delay kind"),
])
def test_bad_delays(kw, msg):
    with pytest.raises(LinkModelError, match=msg):
        DelaySpec(**kw)


@pytest.mark.parametrize("kw", [dict(kind="bernoulli", p=1.5), dict(kind="bernoulli", p=-0.1),
                                dict(kind="gilbert-elliott", p_gb=float("nan"))])
def test_bad_loss(kw):
    with pytest.raises(LinkModelError, match=r"\[0, 1\]"):
        LossSpec(**kw)
