"""The seeded lossy loopback relay: loss (Bernoulli, Gilbert-Elliott), delay, jitter, reordering,
duplication, corruption, replies, counters and parameter errors -- between two MavSockets."""

from __future__ import annotations

import math
import socket
import statistics
import time
from contextlib import contextmanager

import numpy as np
import pytest

from uavgames.errors import LinkModelError, ParameterError
from uavgames.flight.link import MavSocket, mavlink
from uavgames.flight.relay import LinkImpairment, LossyRelay, RelayStats
from uavgames.formation.links import LossSpec

N = 2000


def _hb(i: int):
    """A HEARTBEAT carrying its index in custom_mode."""
    return mavlink.MAVLink_heartbeat_message(
        type=mavlink.MAV_TYPE_QUADROTOR, autopilot=mavlink.MAV_AUTOPILOT_GENERIC, base_mode=0,
        custom_mode=i, system_status=mavlink.MAV_STATE_ACTIVE, mavlink_version=3)


@contextmanager
def _rig(impairment=None, seed=0, **kw):
    master, vehicle = MavSocket(system_id=255), MavSocket(system_id=1)
    relay = LossyRelay(vehicle.address, impairment, seed, **kw)
    try:
        with relay:
            yield master, vehicle, relay
    finally:
        master.close()
        vehicle.close()


def _pump(master, vehicle, relay, n=N, chunk=100, budget_s=2.5, base=0):
    """Send n heartbeats (index i in custom_mode) through the relay in paced chunks; returns the frames
    sent and what the vehicle got: [(index, arrival time, frame bytes)] of its HEARTBEATs in arrival
    order, and how many other messages it accepted.  ``base``: datagrams the relay had already
    received from the client before."""
    frames = [master.pack(_hb(i)) for i in range(n)]
    got, other = [], []

    def drain():
        for msg, _addr in vehicle.receive():
            if msg.get_type() == "HEARTBEAT":
                got.append((msg.custom_mode, time.monotonic(), bytes(msg.get_msgbuf())))
            else:
                other.append(msg)

    deadline = time.monotonic() + budget_s
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        for i in range(start, stop):
            master.send_bytes(frames[i], relay.address)
        while relay.down.received < base + stop and time.monotonic() < deadline:  # don't overrun the relay's buffer
            vehicle.wait(0.001)
            drain()
    d = relay.down
    while time.monotonic() < deadline:
        expected = d.received - d.dropped - d.overflow + d.duplicated - d.send_errors  # final once all received
        arrived = vehicle.stats.received + vehicle.stats.rejected
        if d.received == base + n and relay.pending == 0 and arrived >= expected:
            break
        vehicle.wait(0.005)
        drain()
    drain()
    assert relay.down.received == base + n, "the relay did not read every datagram in time"
    return frames, got, len(other)


def _sigma(p, n):
    return math.sqrt(p * (1 - p) / n)


def _bursts(delivered: set[int], n: int) -> list[int]:
    """Lengths of the runs of consecutive lost indices."""
    runs, run = [], 0
    for i in range(n):
        if i in delivered:
            if run:
                runs.append(run)
            run = 0
        else:
            run += 1
    if run:
        runs.append(run)
    return runs


def _late(indices) -> int:
    """Datagrams that arrived after one with a larger index (the receiver's view of 'reordered')."""
    late, newest = 0, -1
    for i in indices:
        if i < newest:
            late += 1
        else:
            newest = i
    return late


def test_no_impairment_delivers_everything_in_order_unchanged():
    with _rig(LinkImpairment()) as (master, vehicle, relay):
        frames, got, other = _pump(master, vehicle, relay)
        assert relay.client == master.address
    assert other == 0
    assert [g[0] for g in got] == list(range(N))
    assert [g[2] for g in got] == frames
    assert vehicle.stats.rejected == 0
    s = relay.down
    assert (s.received, s.forwarded, s.dropped, s.duplicated, s.corrupted, s.reordered) == (N, N, 0, 0, 0, 0)


def test_bernoulli_loss_rate_and_counters():
    p = 0.1
    with _rig(LinkImpairment.bernoulli(p), seed=3) as (master, vehicle, relay):
        _, got, other = _pump(master, vehicle, relay)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    idx = [g[0] for g in got]
    lost = N - len(idx)
    assert abs(lost / N - p) <= 4 * _sigma(p, N), lost
    assert idx == sorted(set(idx))  # no delay: survivors stay in order, no copies
    assert relay.down.dropped == lost
    assert relay.down.forwarded == vehicle.stats.received == len(idx)
    assert relay.down.received == N


def _delivered(seed, impairment):
    with _rig(impairment, seed=seed) as (master, vehicle, relay):
        _, got, other = _pump(master, vehicle, relay)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    return {g[0] for g in got}


def test_same_seed_same_delivered_set_other_seed_differs():
    imp = LinkImpairment.bernoulli(0.1)
    a, b, c = _delivered(11, imp), _delivered(11, imp), _delivered(12, imp)
    assert a == b
    assert a != c


def test_gilbert_elliott_stationary_rate_and_longer_bursts_than_bernoulli():
    p_gb, p_bg = 0.02, 0.2
    ge = LinkImpairment.gilbert_elliott(p_gb, p_bg)
    rate = ge.loss.stationary_loss  # 0.0909
    got_ge = _delivered(5, ge)
    got_b = _delivered(5, LinkImpairment.bernoulli(rate))
    lost = 1 - len(got_ge) / N
    # loss indicator = chain state (loss_good 0, loss_bad 1): var of the mean ~ pi(1-pi)(1+lam)/(1-lam)/N
    lam = 1 - p_gb - p_bg
    sd = math.sqrt(rate * (1 - rate) * (1 + lam) / (1 - lam) / N)
    assert abs(lost - rate) <= 4 * sd, (lost, rate, sd)
    burst_ge, burst_b = statistics.mean(_bursts(got_ge, N)), statistics.mean(_bursts(got_b, N))
    assert burst_ge > 2.5 * burst_b, (burst_ge, burst_b)  # theory: 1/p_bg = 5 vs 1/(1-rate) = 1.1
    assert burst_b < 1.5


def _latencies(master, vehicle, relay, n=20, gap_s=0.01):
    out = []
    for i in range(n):
        t0 = time.monotonic()
        master.send(_hb(i), relay.address)
        deadline = t0 + 0.5
        while time.monotonic() < deadline:
            vehicle.wait(0.002)
            if vehicle.receive():
                out.append(time.monotonic() - t0)
                break
        while time.monotonic() < t0 + gap_s:
            time.sleep(0.001)
    assert len(out) == n
    return out


def test_constant_delay_shifts_arrival():
    delay = 0.05
    with _rig(LinkImpairment()) as (master, vehicle, relay):
        base = _latencies(master, vehicle, relay, n=10, gap_s=0.0)
    with _rig(LinkImpairment(delay_s=delay)) as (master, vehicle, relay):
        lat = _latencies(master, vehicle, relay, n=10)
    assert min(lat) >= delay - 1e-3
    shift = statistics.median(lat) - statistics.median(base)
    assert delay - 2e-3 <= shift <= delay + 0.03, (shift, lat)


def test_jitter_reorders_and_relay_count_matches_receiver():
    with _rig(LinkImpairment(jitter_s=0.005), seed=1) as (master, vehicle, relay):
        _, got, other = _pump(master, vehicle, relay)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    idx = [g[0] for g in got]
    assert sorted(idx) == list(range(N))  # nothing lost or copied
    late = _late(idx)
    assert late > 0
    assert relay.down.reordered == late  # loopback keeps the relay's send order


def test_reorder_probability_holds_datagrams_back():
    q = 0.1
    with _rig(LinkImpairment(reorder=q, reorder_delay_s=0.02), seed=2) as (master, vehicle, relay):
        _, got, other = _pump(master, vehicle, relay)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    idx = [g[0] for g in got]
    assert sorted(idx) == list(range(N))
    late = _late(idx)
    assert relay.down.reordered == late
    # each held datagram is overtaken unless its extra delay is shorter than the gap to the next one
    assert q - 4 * _sigma(q, N) - 0.02 <= late / N <= q + 4 * _sigma(q, N), late


def test_duplicates():
    p = 0.2
    with _rig(LinkImpairment(duplicate=p), seed=4) as (master, vehicle, relay):
        _, got, other = _pump(master, vehicle, relay)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    idx = [g[0] for g in got]
    dups = len(idx) - len(set(idx))
    assert set(idx) == set(range(N))
    assert abs(dups / N - p) <= 4 * _sigma(p, N), dups
    assert relay.down.duplicated == dups
    assert relay.down.forwarded == N + dups == vehicle.stats.received
    assert relay.down.reordered == 0


def test_corruption_is_rejected_by_the_crc():
    p = 0.2
    with _rig(LinkImpairment(corrupt=p), seed=6) as (master, vehicle, relay):
        frames, got, other = _pump(master, vehicle, relay)
    rej = vehicle.stats.rejected
    # A flipped byte fails MAVLink 2's CRC -- except one that turns the message id into an id the
    # dialect lacks: pymavlink cannot check those (no CRC_EXTRA) and returns MAVLink_unknown, which
    # MavSocket currently accepts (~12% of single-byte flips of a HEARTBEAT: the 3 msgid bytes).
    assert rej + other == relay.down.corrupted
    assert abs((rej + other) / N - p) <= 4 * _sigma(p, N), (rej, other)
    assert other <= 0.2 * relay.down.corrupted
    assert abs(rej / N - p * (1 - 0.12)) <= 4 * _sigma(p, N), rej
    assert vehicle.stats.received == N - rej == len(got) + other
    assert all(frames[i] == buf for i, _t, buf in got)  # every HEARTBEAT that passes is unchanged


def test_replies_from_target_go_back_to_the_client():
    n = 200
    with _rig(LinkImpairment(), up=LinkImpairment.bernoulli(0.3), seed=9) as (master, vehicle, relay):
        replies, senders_v = [], set()
        for i in range(n):
            master.send(_hb(i), relay.address)
            deadline = time.monotonic() + 0.5
            while time.monotonic() < deadline:
                vehicle.wait(0.005)
                msgs = vehicle.receive()
                if msgs:
                    for msg, addr in msgs:
                        senders_v.add(addr)
                        vehicle.send(_hb(10_000 + msg.custom_mode), addr)  # answer whoever sent
                    break
        deadline = time.monotonic() + 0.5
        while relay.up.received < n and time.monotonic() < deadline:
            master.wait(0.005)
            replies.extend(master.receive())
        time.sleep(0.02)
        replies.extend(master.receive())
        up = relay.up
    senders_m = {addr for _m, addr in replies}
    assert senders_v == {relay.target_side_address}  # the vehicle sees the relay, not the master
    assert senders_m == {relay.address}  # the master sees the relay as the vehicle
    assert all(m.get_srcSystem() == 1 and m.custom_mode >= 10_000 for m, _a in replies)
    assert up.received == n and up.forwarded == len(replies) and up.dropped == n - len(replies)
    assert abs(up.dropped / n - 0.3) <= 4 * _sigma(0.3, n)
    assert relay.down.forwarded == n and relay.down.dropped == 0


def test_foreign_and_unroutable_datagrams_are_counted():
    with _rig() as (_master, vehicle, relay):
        vehicle.send(_hb(0), relay.target_side_address)  # no client has sent yet: nowhere to go
        stranger = MavSocket(system_id=7)
        try:
            stranger.send(_hb(1), relay.target_side_address)  # not the target
            deadline = time.monotonic() + 1.0
            while relay.up.unroutable + relay.up.ignored < 2 and time.monotonic() < deadline:
                time.sleep(0.002)
        finally:
            stranger.close()
        assert relay.up.unroutable == 1 and relay.up.ignored == 1
        assert relay.up.received == 1 and relay.up.forwarded == 0


def test_pending_queue_is_bounded():
    with _rig(LinkImpairment(delay_s=5.0), max_pending=10) as (master, _vehicle, relay):
        for i in range(50):
            master.send(_hb(i), relay.address)
        deadline = time.monotonic() + 1.0
        while relay.down.received < 50 and time.monotonic() < deadline:
            time.sleep(0.002)
        assert relay.pending == 10
        assert relay.down.overflow == 40 and relay.down.forwarded == 0
    assert not relay.running  # stop() does not wait for the 5 s delay


def test_stats_lifecycle_and_identity():
    s = RelayStats(received=3)
    assert s.to_dict()["received"] == 3 and set(s.to_dict()) >= {
        "received", "forwarded", "dropped", "duplicated", "corrupted", "reordered"}
    assert LinkImpairment().is_identity and not LinkImpairment(jitter_s=0.001).is_identity
    assert LinkImpairment(loss=0.1).loss == LossSpec("bernoulli", p=0.1)
    assert LinkImpairment.bernoulli(0.25).loss.stationary_loss == 0.25
    relay = LossyRelay(("127.0.0.1", 9))
    assert relay.impairments[0] is relay.impairments[1]  # up defaults to the same impairment
    relay.start()
    relay.start()  # idempotent
    assert relay.running
    relay.stop()
    assert not relay.running
    relay.stop()  # idempotent
    with pytest.raises(ParameterError, match="create a new one"):
        relay.start()
    assert set(relay.to_dict()) == {"down", "up"}


@pytest.mark.parametrize("kwargs, match", [
    ({"delay_s": -0.1}, "delay_s must be a finite number of seconds"),
    ({"jitter_s": float("nan")}, "jitter_s must be a finite"),
    ({"delay_s": 1e3}, r"in \[0, 60\]"),
    ({"duplicate": 1.5}, r"duplicate is a probability and must lie in \[0, 1\]"),
    ({"corrupt": "0.1"}, "corrupt is a probability: give a number"),
    ({"reorder": True}, "reorder is a probability"),
    ({"reorder": 0.2, "reorder_delay_s": 0.0}, "raise reorder_delay_s or set reorder = 0"),
    ({"loss": "bernoulli"}, "loss must be a uavgames.formation.links.LossSpec"),
    ({"loss": 1.2}, r"loss is a probability and must lie in \[0, 1\]"),
])
def test_bad_impairment_raises_link_model_error(kwargs, match):
    with pytest.raises(LinkModelError, match=match):
        LinkImpairment(**kwargs)


def test_bad_loss_parameters_raise_link_model_error():
    with pytest.raises(LinkModelError, match="probability"):
        LinkImpairment.bernoulli(-0.1)
    with pytest.raises(LinkModelError, match="p_gb"):
        LinkImpairment.gilbert_elliott(1.5, 0.2)
    with pytest.raises(LinkModelError, match="p_gb \\+ p_bg > 0"):
        LinkImpairment.gilbert_elliott(0.0, 0.0)


@pytest.mark.parametrize("args, kwargs, match", [
    ((("10.1.2.3", 5000),), {}, "loopback"),
    ((("127.0.0.1", 0),), {}, "port must be in 1..65535"),
    (("127.0.0.1:5000",), {}, r"\(host, port\) pair"),
    ((("127.0.0.1", 5000), 0.1), {}, "impairment must be a LinkImpairment"),
    ((("127.0.0.1", 5000),), {"up": LossSpec()}, "up must be a LinkImpairment"),
    ((("127.0.0.1", 5000), None, -1), {}, "seed must be an integer >= 0"),
    ((("127.0.0.1", 5000), None, 1.5), {}, "seed must be an integer"),
    ((("127.0.0.1", 5000),), {"max_pending": 0}, "max_pending must be an integer >= 1"),
])
def test_bad_relay_arguments_raise_parameter_error(args, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        LossyRelay(*args, **kwargs)


def test_relay_sockets_are_loopback_and_distinct():
    with _rig() as (_master, vehicle, relay):
        assert relay.address[0] == "127.0.0.1" and relay.target_side_address[0] == "127.0.0.1"
        assert relay.address != relay.target_side_address
        assert relay.target == vehicle.address
    with pytest.raises(OSError):  # closed on stop
        socket.socket.getsockname(relay._client_sock)


def test_same_seed_same_fates_regardless_of_other_direction():
    """Each direction draws from its own generator: traffic upstream does not change downstream fates."""
    imp = LinkImpairment.bernoulli(0.2)
    a = _delivered(21, imp)
    with _rig(imp, seed=21) as (master, vehicle, relay):
        master.send(_hb(N + 7), relay.address)  # open the route (takes downstream fate 0), then push replies up
        deadline = time.monotonic() + 1.0
        while relay.client is None and time.monotonic() < deadline:
            time.sleep(0.002)
        for i in range(50):
            vehicle.send(_hb(i), relay.target_side_address)
        _, got, other = _pump(master, vehicle, relay, n=N, base=1)
        assert other == 0  # nothing but HEARTBEATs arrives without corruption
    b = {g[0] for g in got if g[0] < N}
    fates_a = np.array([i in a for i in range(N)])
    fates_b = np.array([i in b for i in range(N)])
    # relay down-stream fate k now belongs to datagram k-1 of this pump (one datagram was sent before it)
    assert np.array_equal(fates_a[1:], fates_b[:-1])
