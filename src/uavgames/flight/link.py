"""MAVLink 2 (pymavlink, ``common`` dialect) on a non-blocking UDP socket, one datagram at a time.

A datagram is *accepted* when pymavlink parses it into one or more messages with valid CRCs and
nothing left over; anything else (bad CRC, unknown message id, truncated, garbage, trailing bytes)
is *rejected* and counted -- never raised.  Each datagram is cut into frames by their headers and each
frame decoded on its own, so a bad datagram cannot corrupt the next one.  Counters live in :class:`LinkStats`.
"""

from __future__ import annotations

import select
import socket
from dataclasses import asdict, dataclass

from pymavlink.dialects.v20 import common as mavlink

__all__ = ["mavlink", "LinkStats", "MavSocket", "parse_datagram", "MAX_DATAGRAM"]

#: largest datagram read (a MAVLink 2 frame is at most 280 bytes; several may share a datagram)
MAX_DATAGRAM = 65535


@dataclass
class LinkStats:
    """Datagrams ``sent``, ``received`` (accepted), ``rejected``; ``messages_received`` counts the
    messages inside accepted datagrams; ``send_errors`` counts failed ``sendto`` calls."""

    sent: int = 0
    received: int = 0
    rejected: int = 0
    messages_received: int = 0
    send_errors: int = 0

    def to_dict(self) -> dict:
        return asdict(self)


def _frames(data: bytes) -> list[bytearray] | None:
    """``data`` cut into whole MAVLink frames with ids the dialect knows, back to back; None when it is not.

    Framing by the headers' lengths rejects a hostile datagram at once, without pymavlink's
    byte-by-byte robust parser (30-40 us a datagram, which a flood of 20,000 a second turns into most
    of a core).  Every datagram pymavlink would accept is such a run of frames; each frame's CRC (and
    signature) is then checked by pymavlink's own ``decode``.
    """
    out, i, n = [], 0, len(data)
    while i < n:
        magic = data[i]
        if magic == mavlink.PROTOCOL_MARKER_V2 and n - i >= 12:
            signed = data[i + 2] & mavlink.MAVLINK_IFLAG_SIGNED
            size = 12 + data[i + 1] + (mavlink.MAVLINK_SIGNATURE_BLOCK_LEN if signed else 0)
            msg_id = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
        elif magic == mavlink.PROTOCOL_MARKER_V1 and n - i >= 8:
            size, msg_id = 8 + data[i + 1], data[i + 5]
        else:
            return None
        if msg_id not in mavlink.mavlink_map or i + size > n:
            return None
        out.append(bytearray(data[i:i + size]))
        i += size
    return out or None


def parse_datagram(data: bytes, parser=None) -> list | None:
    """The MAVLink messages of one datagram, or None when it is rejected (see the module doc).

    ``parser``: a ``mavlink.MAVLink`` to decode with (a socket keeps one: ``decode`` keeps no bytes
    between calls, so one datagram cannot corrupt the next); a fresh one when None.
    """
    frames = _frames(data)
    if frames is None:
        return None
    parser = mavlink.MAVLink(None) if parser is None else parser
    try:  # (no UNKNOWN_nn can come back: _frames let only known ids through; BAD_DATA is parse_char's)
        return [parser.decode(f) for f in frames]
    except Exception:  # noqa: BLE001 - pymavlink raises assorted errors on hostile input: reject, never crash
        return None


class MavSocket:
    """A UDP socket that sends and receives MAVLink 2 messages as ``system_id`` / ``component_id``.

    ``bind``: (host, port); port 0 picks a free one (see :attr:`address`).
    """

    def __init__(self, bind: tuple[str, int] = ("127.0.0.1", 0), *, system_id: int, component_id: int = 1) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self._decoder = mavlink.MAVLink(None)
        self.stats = LinkStats()

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def pack(self, msg) -> bytes:
        return msg.pack(self.mav)

    def send(self, msg, addr: tuple[str, int]) -> None:
        """Pack and send one message (a failed send is counted, not raised: UDP is best effort)."""
        self.send_bytes(self.pack(msg), addr)

    def send_bytes(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            self.sock.sendto(data, addr)
            self.stats.sent += 1
        except OSError:
            self.stats.send_errors += 1

    def receive(self, max_datagrams: int = 10_000) -> list[tuple[object, tuple[str, int]]]:
        """Every message waiting now, as ``(message, sender address)``; rejected datagrams are counted."""
        out = []
        for _ in range(max_datagrams):
            try:
                data, addr = self.sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP port unreachable reported on a later recv (Linux): not a datagram
                continue
            msgs = parse_datagram(data, self._decoder)
            if msgs is None:
                self.stats.rejected += 1
                continue
            self.stats.received += 1
            self.stats.messages_received += len(msgs)
            out.extend((m, addr) for m in msgs)
        return out

    def wait(self, timeout: float) -> bool:
        """Block until a datagram is waiting or ``timeout`` seconds pass; True when one is waiting."""
        if timeout <= 0:
            return False
        r, _, _ = select.select([self.sock], [], [], timeout)
        return bool(r)

    def close(self) -> None:
        self.sock.close()
