"""formation.links against hand-derived oracles: DelaySpec / LossSpec validation bounds, the
Gilbert-Elliott chain (stationary start p_gb / (p_gb + p_bg), transition probabilities), packet 0
always delivered, LinkBuffer's held and interpolated values (mutation survivors, docs/mutation.md)."""

import numpy as np
import pytest

from uavgames.errors import LinkModelError, RateError, ShapeError
from uavgames.formation.links import DelaySpec, LinkBuffer, LinkDelays, LossSpec, link_delays


# ---------------------------------------------------------------- DelaySpec


def test_per_link_delays_are_stored_as_float_arrays():
    d = DelaySpec(kind="per-link", per_link=[[0, 1], [2, 0]], leader=[1, 3])
    assert isinstance(d.per_link, np.ndarray) and d.per_link.dtype == np.float64
    assert isinstance(d.leader, np.ndarray) and d.leader.dtype == np.float64
    np.testing.assert_array_equal(d.per_link, [[0.0, 1.0], [2.0, 0.0]])
    np.testing.assert_array_equal(d.leader, [1.0, 3.0])
    assert d.max_delay == 3.0


@pytest.mark.parametrize("kw, name", [
    (dict(tau=-1.0), "delay tau"),
    (dict(kind="per-link", per_link=[[0, -1.0], [0, 0]], leader=[0, 0]), "per-link delays"),
    (dict(kind="per-link", per_link=[[0, 0], [0, 0]], leader=[0, np.nan]), "leader-link delays"),
])
def test_bad_delay_is_named_in_the_error_and_its_cause(kw, name):
    with pytest.raises(LinkModelError, match=f"^{name} must be finite") as info:
        DelaySpec(**kw)
    assert str(info.value.__cause__).startswith(name)  # validate_tau got the same name


@pytest.mark.parametrize("kw", [dict(per_link=[[0.0]]), dict(leader=[0.0])])
def test_per_link_delay_needs_both_matrices(kw):
    with pytest.raises(LinkModelError, match="needs 'per_link'"):
        DelaySpec(kind="per-link", **kw)


def test_sinusoid_amplitude_bounds_are_closed_and_period_positive():
    DelaySpec(kind="sinusoid", tau=0.1, amplitude=0.0)  # 0 <= a
    assert DelaySpec(kind="sinusoid", tau=0.1, amplitude=0.1).max_delay == pytest.approx(0.2)  # a <= tau
    DelaySpec(kind="sinusoid", tau=0.1, amplitude=0.05, period=0.5)  # a period below 1 s
    for period in (0.0, -1.0, np.inf):
        with pytest.raises(LinkModelError, match="period must be > 0"):
            DelaySpec(kind="sinusoid", tau=0.1, amplitude=0.05, period=period)


# ---------------------------------------------------------------- LossSpec


def test_bad_probability_is_named():
    with pytest.raises(LinkModelError, match="^loss p_gb is a probability"):
        LossSpec(kind="gilbert-elliott", p_gb=1.5)


def test_gilbert_elliott_needs_a_moving_chain_but_other_kinds_do_not():
    with pytest.raises(LinkModelError, match="p_gb \\+ p_bg > 0"):
        LossSpec(kind="gilbert-elliott", p_gb=0.0, p_bg=0.0)
    LossSpec(kind="bernoulli", p=0.2, p_gb=0.0, p_bg=0.0)
    LossSpec(kind="none", p_gb=0.0, p_bg=0.0)


def test_no_loss_ignores_the_gilbert_elliott_parameters():
    spec = LossSpec(kind="none", p_gb=0.5, p_bg=0.5, loss_good=0.5, loss_bad=1.0)
    ok = spec.sample(50, 7, np.random.default_rng(1))
    assert ok.dtype == np.bool_ and ok.shape == (50, 7) and ok.all()


def test_packet_zero_is_delivered_even_when_every_packet_is_lost():
    ok = LossSpec(kind="bernoulli", p=1.0).sample(4, 3, np.random.default_rng(0))
    assert ok.dtype == np.bool_
    assert ok[0].all() and not ok[1:].any()


def test_gilbert_elliott_starts_stationary_and_moves_with_p_gb_p_bg():
    """loss_good = 0, loss_bad = 1: a packet is lost iff its link is in the bad state.  The bad
    state's stationary probability is p_gb / (p_gb + p_bg) = 0.1 / 0.4 = 0.25 by hand (balance
    pi_b p_bg = pi_g p_gb); started there, every packet k >= 1 is lost with probability 0.25
    (a start all good gives 0.1 at packet 1, a start shared by all links 0.7 or 0.1), and
    P(lost | previous lost) = 1 - p_bg = 0.7, P(lost | previous delivered) = p_gb = 0.1."""
    spec = LossSpec(kind="gilbert-elliott", p_gb=0.1, p_bg=0.3, loss_good=0.0, loss_bad=1.0)
    assert spec.stationary_loss == pytest.approx(0.25)
    ok = spec.sample(6, 40000, np.random.default_rng(7))
    lost = ~ok[1:]
    np.testing.assert_allclose(lost.mean(axis=1), 0.25, atol=0.012)  # 5 sigma = 0.011
    prev, nxt = lost[:-1].ravel(), lost[1:].ravel()
    assert nxt[prev].mean() == pytest.approx(0.7, abs=0.015)
    assert nxt[~prev].mean() == pytest.approx(0.1, abs=0.01)


# ---------------------------------------------------------------- link_delays


def test_constant_delay_has_no_phase_and_draws_nothing():
    rng = np.random.default_rng(3)
    d = link_delays(DelaySpec(tau=0.02), np.array([1, 2]), np.array([0, 1]), rng)
    assert d.phase is None
    np.testing.assert_array_equal(d(0.37), [0.02, 0.02])
    assert rng.random() == np.random.default_rng(3).random()  # generator untouched


def test_per_link_matrix_of_the_wrong_shape_is_rejected():
    spec = DelaySpec(kind="per-link", per_link=np.zeros((2, 3)), leader=np.zeros(2))
    with pytest.raises(ShapeError, match="per_link \\(N, N\\)"):
        link_delays(spec, np.array([1, 2]), np.array([0, 1]), np.random.default_rng(0))


# ---------------------------------------------------------------- LinkBuffer


def _buffer(delay, delivered=None, n_steps=10, Tp=0.01, interpolate=True, src=(0, 1)):
    n_packets = n_steps // round(Tp / 0.01) + 2
    if delivered is None:
        delivered = np.ones((n_packets, len(src)), bool)
    return LinkBuffer(np.asarray(src), delay, delivered, 0.01, Tp, n_steps, 2, 1, interpolate)


def _push(buf, upto):
    for k in range(upto + 1):  # node 0 holds 10 k, node 1 holds -k at step k
        buf.push(k, np.array([[10.0 * k], [-1.0 * k]]))


def test_packet_period_error_names_both_periods():
    with pytest.raises(RateError, match="packet_period = 0.015 s is not a whole multiple of control_dt = 0.01 s"):
        _buffer(LinkDelays(np.zeros(2)), Tp=0.015)


def test_sender_indices_are_cast_to_int():
    buf = _buffer(LinkDelays(np.zeros(2)), src=np.array([0.0, 1.0]))
    assert buf.src.dtype.kind == "i"
    _push(buf, 3)
    np.testing.assert_array_equal(buf.receive(0.03)[:, 0], [30.0, -3.0])


def test_lossy_link_holds_the_newest_delivered_packet_by_hand():
    """Link 0 loses packets 1, 2 and 5; link 1 loses 3.  Held = newest delivered packet
    <= floor((t - tau) / Tp), found here by a plain loop."""
    delivered = np.ones((12, 2), bool)
    delivered[[1, 2, 5], 0] = False
    delivered[3, 1] = False
    buf = _buffer(LinkDelays(np.zeros(2)), delivered, interpolate=False)
    for k in range(11):
        buf.push(k, np.array([[10.0 * k], [-1.0 * k]]))
        got = buf.receive(0.01 * k)[:, 0]
        held = [max(p for p in range(k + 1) if delivered[p, e]) for e in range(2)]
        np.testing.assert_array_equal(got, [10.0 * held[0], -1.0 * held[1]])


def test_interpolation_weights_and_the_snap_to_a_packet_time():
    buf = _buffer(LinkDelays(np.array([0.015, 0.025])))
    _push(buf, 5)
    # t - tau = 0.035 / 0.025 -> packets 3.5 / 2.5
    np.testing.assert_allclose(buf.receive(0.05)[:, 0], [35.0, -2.5], rtol=1e-12)
    # a wanted sample a hair (5e-10 packets) before packet 2 is packet 2 itself, exactly
    buf = _buffer(LinkDelays(np.array([0.03 + 5e-12, 0.03 + 5e-12])))
    _push(buf, 5)
    np.testing.assert_array_equal(buf.receive(0.05)[:, 0], [20.0, -2.0])


def test_receive_reads_a_time_varying_delay_at_t():
    d = LinkDelays(np.array([0.02, 0.02]), amplitude=0.01, period=0.08, phase=np.array([0.0, np.pi / 2]))
    buf = _buffer(d)
    _push(buf, 8)
    t = 0.08
    s = (t - (0.02 + 0.01 * np.sin(2 * np.pi * t / 0.08 + np.array([0.0, np.pi / 2])))) / 0.01  # 6, 5
    np.testing.assert_allclose(buf.receive(t)[:, 0], [10.0 * s[0], -s[1]], rtol=1e-12)
