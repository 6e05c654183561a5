"""``link.parse_datagram`` cuts a datagram into frames by their headers before pymavlink decodes each one
(fast rejection of hostile datagrams).  Its verdict must equal that of pymavlink's own byte-by-byte robust
parser run over the whole datagram (the oracle below, which is what ``parse_datagram`` used to be): on
valid frames of many kinds, MAVLink 1, several frames in one datagram, and on every truncation, extension,
byte flip and splice of them.
"""

from __future__ import annotations

import random
import time

import pytest

from uavgames.flight.link import MavSocket, mavlink, parse_datagram


def _oracle(data: bytes) -> list | None:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    try:
        msgs = parser.parse_buffer(bytes(data)) or []
    except Exception:  # noqa: BLE001 - the oracle rejects whatever pymavlink raises on
        return None
    if not msgs or any(m.get_type() == "BAD_DATA" or m.get_type().startswith("UNKNOWN_") for m in msgs) \
            or parser.buf_len() != 0:
        return None
    return msgs


def _messages():
    return [
        mavlink.MAVLink_heartbeat_message(2, 0, 0, 0, 4, 3),
        mavlink.MAVLink_att_pos_mocap_message(123456789, [0.9, 0.1, -0.2, 0.3], 1.5, -2.25, -0.75),
        mavlink.MAVLink_set_attitude_target_message(4000, 3, 1, 0b111, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0.55),
        mavlink.MAVLink_named_value_int_message(10, b"sp_rx", 812),
        mavlink.MAVLink_command_long_message(4, 1, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_command_ack_message(mavlink.MAV_CMD_NAV_LAND, 0),
        mavlink.MAVLink_attitude_message(7, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0),
        mavlink.MAVLink_local_position_ned_message(7, 1.0, 2.0, -3.0, 0.1, 0.2, 0.3),
        mavlink.MAVLink_button_change_message(1000, 900, 3),  # id 257: the id's second byte
    ]


@pytest.fixture(scope="module")
def frames():
    s = MavSocket(system_id=42)
    v2 = [s.pack(m) for m in _messages()]
    s.close()
    signer = mavlink.MAVLink(None, srcSystem=4, srcComponent=1)  # a signed frame: 13 more bytes
    signer.signing.secret_key, signer.signing.sign_outgoing, signer.signing.timestamp = bytes(range(32)), True, 1
    signed = _messages()[1].pack(signer)
    v1_sender = mavlink.MAVLink(None, srcSystem=5, srcComponent=1)  # MAVLink 1 (ids below 256); its first
    v1 = [mavlink.MAVLink_heartbeat_message(2, 0, 0, 13, 4, 3).pack(v1_sender, force_mavlink1=True)]  # payload
    # byte (13) is no message id
    assert v1[0][0] == 0xFE and v1[0][6] == 13 and 13 not in mavlink.mavlink_map
    assert all(f[0] == 0xFD for f in v2) and signed[2] & mavlink.MAVLINK_IFLAG_SIGNED and v2[-1][8] == 1
    return v2 + [signed] + v1


def _same(data: bytes) -> None:
    got, want = parse_datagram(data), _oracle(data)
    assert (got is None) == (want is None), (data.hex(), got, want)
    if got is not None:
        assert [m.to_dict() for m in got] == [m.to_dict() for m in want]
        assert [(m.get_srcSystem(), m.get_srcComponent()) for m in got] == \
            [(m.get_srcSystem(), m.get_srcComponent()) for m in want]


def test_valid_frames_and_runs_of_them_are_accepted_with_the_same_fields(frames):
    for f in frames:
        _same(f)
        assert parse_datagram(f) is not None
    run = b"".join(frames)
    _same(run)
    assert len(parse_datagram(run)) == len(frames)
    msg = parse_datagram(frames[1])[0]
    assert msg.get_type() == "ATT_POS_MOCAP" and (msg.x, msg.y, msg.z) == (1.5, -2.25, -0.75)


def test_every_truncation_and_extension_agrees_with_pymavlink(frames):
    run = frames[1] + frames[0]
    for k in range(len(run) + 1):
        _same(run[:k])  # every prefix: a whole frame, a cut header, a cut payload, a cut CRC
        _same(run[k:])  # every suffix: leading garbage before (part of) a frame
    for f in frames:
        for tail in (b"\x00", b"\xfd", f[:5], f[:-1]):
            _same(f + tail)  # trailing bytes: rejected by both
            _same(tail + f)


def test_every_single_byte_change_agrees_with_pymavlink(frames):
    rng = random.Random(3)
    for f in frames:
        for i in range(len(f)):
            for v in {f[i] ^ 1, f[i] ^ 0x80, rng.randrange(256)} - {f[i]}:
                b = bytearray(f)
                b[i] = v  # the magic, the length, the flags, the id, the payload, the CRC
                _same(bytes(b))


def test_random_splices_and_bytes_agree_with_pymavlink(frames):
    rng = random.Random(11)
    accepted = 0
    for _ in range(3000):
        parts = [rng.choice(frames) for _ in range(rng.randint(1, 3))]
        data = bytearray(b"".join(parts))
        op = rng.randrange(4)
        if op == 0 and data:
            del data[rng.randrange(len(data))]
        elif op == 1:
            data.insert(rng.randrange(len(data) + 1), rng.randrange(256))
        elif op == 2:
            data = bytearray(rng.getrandbits(8) for _ in range(rng.randint(0, 80)))
        got = parse_datagram(bytes(data))
        accepted += got is not None
        _same(bytes(data))
    assert accepted > 500  # op 3 leaves valid runs: both sides of the verdict were exercised


def test_a_socket_keeps_one_decoder_and_a_bad_datagram_does_not_spoil_the_next(frames):
    rx, tx = MavSocket(system_id=1), MavSocket(system_id=2)
    try:
        assert not rx.wait(0.05) and not rx.wait(0.0)  # nothing waiting
        bad = bytearray(frames[0])
        bad[-1] ^= 0xFF
        for d in (bytes(bad), frames[1][:7], frames[1], b"\xfd" * 40, frames[0]):
            tx.send_bytes(d, rx.address)
        tx.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3), rx.address)  # packed as system 2
        assert tx.stats.sent == 6 and tx.stats.send_errors == 0
        # loopback queues a datagram within sendto: all six wait now
        assert rx.wait(0.5) and not rx.wait(0.0)  # waiting; a zero timeout never blocks and says False
        got = rx.receive()  # one call reads everything queued, past the rejected datagrams
        assert [m.get_type() for m, _ in got] == ["ATT_POS_MOCAP", "HEARTBEAT", "HEARTBEAT"]
        assert [(m.get_srcSystem(), m.get_srcComponent()) for m, _ in got] == [(42, 1), (42, 1), (2, 1)]
        assert (rx.stats.received, rx.stats.rejected, rx.stats.messages_received) == (3, 3, 3)
        tx.send_bytes(frames[0] + frames[1], rx.address)  # one datagram, two messages
        assert rx.wait(2.0) and len(rx.receive()) == 2 and rx.stats.messages_received == 5
        tx.send_bytes(b"x", ("127.0.0.1", 0))  # the kernel refuses port 0: counted, not raised
        tx.send_bytes(b"x", ("127.0.0.1", 0))
        assert tx.stats.send_errors == 2 and tx.stats.sent == 7
    finally:
        rx.close()
        tx.close()



def test_an_icmp_error_on_receive_is_skipped_not_an_end_of_the_queue(frames):
    """Linux reports an earlier datagram's ICMP port-unreachable on a later recvfrom (ConnectionRefusedError):
    that is no datagram, and what is queued behind it is still read in the same call."""
    import socket

    rx, tx = MavSocket(system_id=1), MavSocket(system_id=2)
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            closed = s.getsockname()
        rx.sock.connect(closed)  # a connected UDP socket gets the ICMP error of its own send ...
        rx.sock.send(b"x")
        time.sleep(0.02)
        rx.sock.connect(tx.address)  # ... and keeps it pending across a new connect, to the sender here
        tx.sock.sendto(frames[1], rx.address)
        got = rx.receive()
        assert [m.get_type() for m, _ in got] == ["ATT_POS_MOCAP"] and rx.stats.rejected == 0
    finally:
        rx.close()
        tx.close()
