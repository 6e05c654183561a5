"""100,000 hostile datagrams against a vehicle process: every one rejected and counted, no crash, no hang.

The vehicle runs as ``python -m uavgames.flight.vehicle`` (its own CPU, as in use).  The corpus mixes
random bytes (length 0-300) and mutations of valid MAVLink 2 frames: flipped bytes, truncated, extended,
wrong CRC, valid header with a random payload, and several valid frames in one datagram with one broken.
Each mutation keeps the CRC broken; the corpus is also checked against ``link.parse_datagram`` (the
vehicle's definition of "accepted") and any datagram that would pass is regenerated, so that exactly
100,000 must be rejected.

Flow control (so the kernel drops nothing and the counts are exact): after each burst the sender sends
one valid COMMAND_LONG (an unsupported command id) and keeps at most ``WINDOW`` bursts unanswered; the
vehicle reads its socket in order, so its COMMAND_ACK says the burst before it has been read.
"""

from __future__ import annotations

import os
import random
import re
import struct
import subprocess
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

from uavgames.flight.link import MavSocket, parse_datagram

N_BAD = 100_000
BURST = 200
WINDOW = 2
PING = 31010  # MAV_CMD_USER_1: the vehicle answers UNSUPPORTED
SYS = 9


def valid_frames(rng: random.Random) -> list[bytes]:
    mav = mavlink.MAVLink(None, srcSystem=200, srcComponent=1)
    q = [1.0, 0.0, 0.0, 0.0]
    msgs = [
        mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3),
        mavlink.MAVLink_command_long_message(SYS, 1, 400, 0, 1, 21196, 0, 0, 0, 0, 0),  # ARM, force
        mavlink.MAVLink_command_long_message(SYS, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0),  # NAV_LAND
        mavlink.MAVLink_set_attitude_target_message(0, SYS, 1, 7, q, 0, 0, 0, 0.9),
        mavlink.MAVLink_attitude_message(1, 0.1, 0.2, 0.3, 0, 0, 0),
        mavlink.MAVLink_local_position_ned_message(1, 1, 2, 3, 0, 0, 0),
        mavlink.MAVLink_named_value_int_message(1, b"rx_ok", 5),
        mavlink.MAVLink_att_pos_mocap_message(1, q, 0, 0, -1),
        mavlink.MAVLink_command_ack_message(400, 0),
        mavlink.MAVLink_statustext_message(6, b"fuzz " * 10),
    ]
    out = []
    for _ in range(8):
        for m in msgs:
            mav.seq = rng.randrange(256)
            out.append(bytes(m.pack(mav)))
    return out


def break_crc(frame: bytearray) -> bytearray:
    """Flip bits of the two CRC bytes of a MAVLink 2 frame (they sit at header + payload)."""
    n = 10 + frame[1]
    if len(frame) >= n + 2:
        frame[n] ^= 1 + (frame[0] & 0x7F)
        frame[n + 1] ^= 0x5A
    else:
        frame[-1] ^= 0xA5
    return frame


def mutate(rng: random.Random, pool: list[bytes]) -> bytes:
    kind = rng.randrange(7)
    if kind <= 1:  # random bytes, length 0-300
        return rng.randbytes(rng.randint(0, 300))
    f = bytearray(rng.choice(pool))
    if kind == 2:  # flipped bytes (and the CRC broken)
        for _ in range(rng.randint(1, 4)):
            f[rng.randrange(len(f))] ^= rng.randint(1, 255)
        return bytes(break_crc(f))
    if kind == 3:  # truncated
        return bytes(f[: rng.randrange(len(f))])
    if kind == 4:  # extended by random bytes (the frame's CRC broken too)
        return bytes(break_crc(f) + rng.randbytes(rng.randint(1, 40)))
    if kind == 5:  # valid header, random payload: the old CRC no longer fits
        body = rng.randbytes(f[1])
        g = f[:10] + body + f[10 + f[1]:]
        return bytes(break_crc(bytearray(g)) if g[10:10 + f[1]] == f[10:10 + f[1]] else g)
    frames = [bytearray(rng.choice(pool)) for _ in range(rng.randint(2, 5))]  # burst with one broken
    i = rng.randrange(len(frames))
    frames[i] = break_crc(frames[i]) if rng.random() < 0.5 else frames[i][: rng.randrange(1, len(frames[i]))]
    return b"".join(bytes(x) for x in frames)


def corpus(seed: int = 2024) -> tuple[list[bytes], int]:
    rng = random.Random(seed)
    pool = valid_frames(rng)
    out, regenerated = [], 0
    while len(out) < N_BAD:
        d = mutate(rng, pool)
        if d[:1] in (b"\xfd", b"\xfe") and parse_datagram(d) is not None:  # would be accepted: not a fuzz case
            regenerated += 1
            continue
        out.append(d)
    return out, regenerated


def test_random_bytes_never_accepted_without_a_start_byte():
    rng = random.Random(1)
    for _ in range(300):
        d = rng.randbytes(rng.randint(0, 300))
        if d[:1] not in (b"\xfd", b"\xfe"):
            assert parse_datagram(d) is None


def test_fuzz_100k_datagrams_all_rejected_and_counted():
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, "-m", "uavgames.flight.vehicle", "--system-id", str(SYS), "--port",
                             "0", "--orphan-timeout", "60", "--telemetry-rate", "10"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    client = MavSocket(system_id=255, component_id=190)
    try:
        line = proc.stdout.readline()
        assert "listening on" in line, (line, proc.poll())
        host, port = line.split()[-1].rsplit(":", 1)
        addr = (host, int(port))
        data, regenerated = corpus()
        assert regenerated < 10
        ping = client.pack(mavlink.MAVLink_command_long_message(SYS, 1, PING, 0, 0, 0, 0, 0, 0, 0, 0))
        hb = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
        names: dict[str, int] = {}
        acks = 0

        def pump(timeout: float) -> None:
            nonlocal acks
            client.wait(timeout)
            for msg, _ in client.receive():
                kind = msg.get_type()
                if kind == "COMMAND_ACK" and msg.command == PING:
                    assert msg.result == mavlink.MAV_RESULT_UNSUPPORTED
                    acks += 1
                elif kind == "NAMED_VALUE_INT":
                    names[msg.name] = msg.value

        client.send(hb, addr)  # valid 1: become a peer (for the counters)
        valid = 1
        t0 = time.monotonic()
        pings = 0
        for start in range(0, N_BAD, BURST):
            while pings - acks >= WINDOW:
                pump(0.05)
                assert time.monotonic() - t0 < 60, f"vehicle stalled: {acks} of {pings} bursts answered"
            for d in data[start:start + BURST]:
                client.sock.sendto(d, addr)
            client.send_bytes(ping, addr)
            pings += 1
        while acks < pings:
            pump(0.05)
            assert time.monotonic() - t0 < 60, f"vehicle stalled: {acks} of {pings} bursts answered"
        valid += pings
        elapsed = time.monotonic() - t0
        assert proc.poll() is None
        # the once-a-second counters reach the totals: exact, nothing dropped or miscounted
        end = time.monotonic() + 5.0
        while (names.get("rx_bad"), names.get("rx_ok")) != (N_BAD, valid) and time.monotonic() < end:
            pump(0.05)
        assert names.get("rx_bad") == N_BAD and names.get("rx_ok") == valid, names
        assert names.get("sp_rx") == 0
        # still answers a new peer's HEARTBEAT at once
        fresh = MavSocket(system_id=254, component_id=190)
        try:
            fresh.send(hb, addr)
            got = []
            end = time.monotonic() + 2.0
            while not got and time.monotonic() < end:
                fresh.wait(0.05)
                got = [m for m, _ in fresh.receive() if m.get_type() == "HEARTBEAT"]
            assert got and got[0].get_srcSystem() == SYS and got[0].custom_mode == 0  # and still disarmed
        finally:
            fresh.close()
        assert elapsed < 60
        print(f"fuzz: {N_BAD} datagrams in {elapsed:.2f} s ({N_BAD / elapsed:.0f}/s), {regenerated} regenerated")
        proc.terminate()
        assert proc.wait(5) == 0
        err = proc.stderr.read()
        m = re.search(r"rx_ok (\d+), rx_bad (\d+)", err)
        assert m and int(m.group(2)) == N_BAD and int(m.group(1)) == valid + 1, err
    finally:
        client.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)


def test_burst_layout_helpers():
    rng = random.Random(5)
    pool = valid_frames(rng)
    assert all(parse_datagram(f) is not None for f in pool)
    f = pool[0]
    assert parse_datagram(bytes(break_crc(bytearray(f)))) is None
    assert struct.unpack("<H", f[-2:]) != struct.unpack("<H", bytes(break_crc(bytearray(f)))[-2:])
