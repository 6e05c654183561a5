"""MAVLink 2 (pymavlink, ``common`` dialect) on a non-blocking UDP socket, one datagram at a time.

A datagram is *accepted* when pymavlink parses it into one or more messages with valid CRCs and
nothing left over; anything else (bad CRC, unknown message id, truncated, garbage, trailing bytes)
is *rejected* and counted -- never raised.  Each datagram gets a fresh parser, so a bad datagram
cannot corrupt the next one.  Counters live in :class:`LinkStats`.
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


def parse_datagram(data: bytes) -> list | None:
    """The MAVLink messages of one datagram, or None when it is rejected (see the module doc)."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    try:
        msgs = parser.parse_buffer(bytes(data)) or []
    except Exception:  # noqa: BLE001 - pymavlink raises assorted errors on hostile input: reject, never crash
        return None
    # an id the dialect does not know comes back as UNKNOWN_nn with its CRC unchecked: reject it too
    if not msgs or any(m.get_type() == "BAD_DATA" or m.get_type().startswith("UNKNOWN_") for m in msgs) \
            or parser.buf_len() != 0:
        return None
    return msgs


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
            msgs = parse_datagram(data)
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
