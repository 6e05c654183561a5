"""A seeded, lossy loopback UDP relay for testing links (loss, delay, jitter, reorder, duplicate, corrupt).

A :class:`LossyRelay` sits between a *client* (e.g. the master) and a *target* (e.g. a virtual
vehicle) on 127.0.0.1::

    client --> relay.address [client-side socket] --impairment--> [target-side socket] --> target
    client <-- relay.address [client-side socket] <-----up------- [target-side socket] <-- target

The client sends to :attr:`LossyRelay.address` as if it were the target; the relay forwards from a
second socket, so the target answers the relay, and each reply goes back to the client address that
sent last.  Each direction has its own :class:`LinkImpairment` and its own counters
(:class:`RelayStats`): ``relay.down`` (client -> target) and ``relay.up`` (target -> client).

What happens to the k-th datagram of a direction is decided when it arrives, by a fixed number of
draws from that direction's generator (seeded from ``(seed, direction)``), in this order:

1. loss (:class:`~uavgames.formation.links.LossSpec`; Gilbert-Elliott keeps its Markov state from
   datagram to datagram, started in the stationary distribution, so the long-run loss rate is
   ``LossSpec.stationary_loss``; unlike ``LossSpec.sample`` the first datagram may be lost too);
2. duplication (probability ``duplicate``: the datagram is sent twice, back to back);
3. corruption (probability ``corrupt``: one byte at a uniform position is XORed with a uniform
   non-zero value, so it always changes; a duplicate carries the same corrupted bytes);
4. delay: ``delay_s + U(0, jitter_s)``, plus, with probability ``reorder``, an extra
   ``U(0, reorder_delay_s)``.

Every datagram consumes the same draws whether or not it is lost, so the fate of datagram k depends
only on the seed and k: the same seed and the same packet order give the same delivered set.
Datagrams wait in a heap keyed by their due time (``time.monotonic``) and are sent in due order
(ties in arrival order).  Reordering is therefore *derived* from the delays: jitter larger than the
gap between datagrams reorders them, and ``reorder`` holds single datagrams back so later ones
overtake them.  ``reordered`` counts datagrams forwarded after one that arrived later.

The relay thread blocks in ``select`` until a datagram arrives or the next one is due (never spins);
each pass reads and sends a bounded batch.  At most ``max_pending`` datagrams wait; beyond that a
datagram is dropped and counted in ``overflow`` (not in ``dropped``, which is the loss model's).
Everything is loopback only.
"""

from __future__ import annotations

import heapq
import ipaddress
import math
import select
import socket
import threading
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Self

import numpy as np

from uavgames.errors import LinkModelError, ParameterError
from uavgames.flight.link import MAX_DATAGRAM
from uavgames.formation.links import LossSpec

__all__ = ["MAX_DELAY_S", "MAX_PENDING", "LinkImpairment", "LossyRelay", "RelayStats"]

#: longest delay, jitter or extra reorder delay accepted [s] (a test relay, not a deep-space link)
MAX_DELAY_S = 60.0
#: default bound on datagrams waiting in the relay
MAX_PENDING = 100_000

_BATCH = 512  # datagrams read per socket, and sent, per pass of the loop (keeps each pass bounded)
_SELECT_CAP_S = 0.25  # longest select() wait: the stop flag is also seen without the wake socket
_DRAWS = 9  # uniforms drawn per datagram (see the module doc), whatever happens to it
_DOWN, _UP = 0, 1


def _probability(name: str, p) -> float:
    if isinstance(p, bool) or not isinstance(p, (int, float, np.integer, np.floating)):
        raise LinkModelError(f"{name} is a probability: give a number in [0, 1]; got {p!r}")
    p = float(p)
    if not math.isfinite(p) or p < 0.0 or p > 1.0:
        raise LinkModelError(f"{name} is a probability and must lie in [0, 1]; got {p!r}")
    return p


def _duration(name: str, t) -> float:
    if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)):
        raise LinkModelError(f"{name} is a duration in seconds: give a number in [0, {MAX_DELAY_S:g}]; got {t!r}")
    t = float(t)
    if not math.isfinite(t) or t < 0.0 or t > MAX_DELAY_S:
        raise LinkModelError(f"{name} must be a finite number of seconds in [0, {MAX_DELAY_S:g}]; got {t!r}")
    return t


@dataclass(frozen=True)
class LinkImpairment:
    """What one direction of a :class:`LossyRelay` does to its datagrams (see the module doc).

    ``loss``: a :class:`~uavgames.formation.links.LossSpec` (a bare float ``p`` is taken as Bernoulli
    loss ``p``); ``delay_s``: constant one-way delay; ``jitter_s``: extra delay uniform in
    ``[0, jitter_s]``; ``reorder``: probability that a datagram is held back a further
    ``U(0, reorder_delay_s)`` seconds (so later ones overtake it); ``duplicate``: probability that it
    is sent twice; ``corrupt``: probability that one of its bytes is flipped.  Invalid values raise
    :class:`~uavgames.errors.LinkModelError`.
    """

    loss: LossSpec = field(default_factory=LossSpec)
    delay_s: float = 0.0
    jitter_s: float = 0.0
    reorder: float = 0.0
    reorder_delay_s: float = 0.01
    duplicate: float = 0.0
    corrupt: float = 0.0

    def __post_init__(self) -> None:
        loss = self.loss
        if isinstance(loss, (int, float, np.integer, np.floating)) and not isinstance(loss, bool):
            loss = LossSpec("bernoulli", p=_probability("loss", loss))
        if not isinstance(loss, LossSpec):
            raise LinkModelError(
                f"loss must be a uavgames.formation.links.LossSpec or a Bernoulli loss probability; got {loss!r}"
            )
        object.__setattr__(self, "loss", loss)
        for name in ("delay_s", "jitter_s", "reorder_delay_s"):
            object.__setattr__(self, name, _duration(name, getattr(self, name)))
        for name in ("reorder", "duplicate", "corrupt"):
            object.__setattr__(self, name, _probability(name, getattr(self, name)))
        if self.reorder > 0.0 and self.reorder_delay_s <= 0.0:
            raise LinkModelError(
                f"reorder = {self.reorder} needs reorder_delay_s > 0 (the extra delay that lets later "
                "datagrams overtake); raise reorder_delay_s or set reorder = 0"
            )

    @classmethod
    def bernoulli(cls, p: float, **kwargs) -> LinkImpairment:
        """I.i.d. loss with probability ``p`` (other fields as keywords)."""
        return cls(loss=LossSpec("bernoulli", p=_probability("loss p", p)), **kwargs)

    @classmethod
    def gilbert_elliott(cls, p_gb: float, p_bg: float, loss_good: float = 0.0, loss_bad: float = 1.0,
                        **kwargs) -> LinkImpairment:
        """Bursty loss: a good/bad Markov chain (see :class:`~uavgames.formation.links.LossSpec`)."""
        spec = LossSpec("gilbert-elliott", p_gb=p_gb, p_bg=p_bg, loss_good=loss_good, loss_bad=loss_bad)
        return cls(loss=spec, **kwargs)

    @property
    def is_identity(self) -> bool:
        """True when datagrams pass unchanged, in order, at once."""
        return (self.loss.stationary_loss == 0.0 and self.delay_s == 0.0 and self.jitter_s == 0.0
                and self.reorder == 0.0 and self.duplicate == 0.0 and self.corrupt == 0.0)


@dataclass
class RelayStats:
    """Counters of one direction of a :class:`LossyRelay`.

    ``received``: datagrams read; ``forwarded``: datagrams sent on (duplicates included);
    ``dropped``: lost by the loss model; ``duplicated``: extra copies made; ``corrupted``: datagrams
    with a flipped byte (counted once even when duplicated); ``reordered``: datagrams forwarded after
    one that arrived later; ``overflow``: dropped because ``max_pending`` datagrams were waiting;
    ``send_errors``: failed ``sendto``; ``unroutable``: replies that arrived before any client had
    sent (nowhere to send them; ``up`` only); ``ignored``: datagrams on the target-side socket from
    an address other than the target (``up`` only).  Once nothing is pending,
    ``forwarded + send_errors == received - dropped - overflow - unroutable - ignored + duplicated``.
    """

    received: int = 0
    forwarded: int = 0
    dropped: int = 0
    duplicated: int = 0
    corrupted: int = 0
    reordered: int = 0
    overflow: int = 0
    send_errors: int = 0
    unroutable: int = 0
    ignored: int = 0

    def to_dict(self) -> dict:
        return asdict(self)


class _Channel:
    """One direction: its impairment, generator, loss-chain state and counters."""

    def __init__(self, impairment: LinkImpairment, rng: np.random.Generator) -> None:
        self.imp = impairment
        self.rng = rng
        self.stats = RelayStats()
        self.arrivals = 0  # arrival index of the next datagram
        self.newest_forwarded = -1  # largest arrival index forwarded so far
        spec = impairment.loss
        self.bad = False
        if spec.kind == "gilbert-elliott":  # start in the stationary distribution, as LossSpec.sample does
            self.bad = bool(rng.random() < spec.p_gb / (spec.p_gb + spec.p_bg))

    def _lost(self, u_loss: float, u_state: float) -> bool:
        spec = self.imp.loss
        if spec.kind == "none":
            return False
        if spec.kind == "bernoulli":
            return u_loss < spec.p
        lost = u_loss < (spec.loss_bad if self.bad else spec.loss_good)
        self.bad = (u_state >= spec.p_bg) if self.bad else (u_state < spec.p_gb)
        return lost

    def fate(self, data: bytes) -> tuple[int, float, bytes, int] | None:
        """(arrival index, delay, bytes to send, copies), or None when lost; counts drops and changes."""
        u = self.rng.random(_DRAWS)
        index = self.arrivals
        self.arrivals += 1
        imp = self.imp
        if self._lost(u[0], u[1]):
            self.stats.dropped += 1
            return None
        copies = 2 if u[2] < imp.duplicate else 1
        if u[3] < imp.corrupt and data:
            buf = bytearray(data)
            pos = min(int(u[4] * len(buf)), len(buf) - 1)
            buf[pos] ^= min(1 + int(u[5] * 255), 255)
            data = bytes(buf)
            self.stats.corrupted += 1
        delay = imp.delay_s + imp.jitter_s * u[6]
        if u[7] < imp.reorder:
            delay += imp.reorder_delay_s * u[8]
        return index, delay, data, copies


def _loopback(addr, what: str) -> tuple[str, int]:
    try:
        host, port = addr
        port = int(port)
        ip = ipaddress.ip_address(socket.gethostbyname(host))
    except (TypeError, ValueError, OSError) as exc:
        raise ParameterError(f"{what} must be a (host, port) pair on 127.0.0.1; got {addr!r} ({exc})") from None
    if not ip.is_loopback:
        raise ParameterError(f"{what} must be a loopback address (the relay is for tests); got {addr!r}: use 127.0.0.1")
    if not 0 < port < 65536:
        raise ParameterError(f"{what} port must be in 1..65535; got {port}")
    return str(ip), port


def _udp_socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    return s


class LossyRelay:
    """Seeded lossy UDP relay between a client and ``target`` on loopback (see the module doc).

    ``LossyRelay(target, impairment=LinkImpairment(), seed=0, *, up=None, max_pending=MAX_PENDING)``:
    ``impairment`` applies client -> target (counters ``down``), ``up`` target -> client (counters
    ``up``; default: the same impairment, with its own generator).  Use as a context manager, or call
    :meth:`start` and :meth:`stop`.
    """

    def __init__(self, target: tuple[str, int], impairment: LinkImpairment | None = None, seed: int = 0, *,
                 up: LinkImpairment | None = None, max_pending: int = MAX_PENDING) -> None:
        impairment = LinkImpairment() if impairment is None else impairment
        up = impairment if up is None else up
        for name, imp in (("impairment", impairment), ("up", up)):
            if not isinstance(imp, LinkImpairment):
                raise ParameterError(f"{name} must be a LinkImpairment (or None); got {type(imp).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed must be an integer >= 0; got {seed!r}")
        if isinstance(max_pending, bool) or not isinstance(max_pending, (int, np.integer)) or max_pending < 1:
            raise ParameterError(f"max_pending must be an integer >= 1; got {max_pending!r}")
        self.target = _loopback(target, "target")
        self.seed = int(seed)
        self.max_pending = int(max_pending)
        self.impairments = (impairment, up)
        self._channels = tuple(
            _Channel(imp, np.random.default_rng(np.random.SeedSequence([self.seed, d])))
            for d, imp in ((_DOWN, impairment), (_UP, up))
        )
        self._client_sock = _udp_socket()
        self._target_sock = _udp_socket()
        self._address = self._client_sock.getsockname()
        self._target_side_address = self._target_sock.getsockname()
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._client: tuple[str, int] | None = None
        self._heap: list[tuple[float, int, int, int, bytes]] = []  # (due, order, direction, arrival index, data)
        self._order = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = False
        #: the exception that ended the relay thread, if one did (it is re-raised by :meth:`stop`)
        self.error: BaseException | None = None

    # -- public -------------------------------------------------------------------------------------

    @property
    def address(self) -> tuple[str, int]:
        """Where clients send (the relay's client-side socket)."""
        return self._address

    @property
    def target_side_address(self) -> tuple[str, int]:
        """The address the target sees datagrams come from (and answers to)."""
        return self._target_side_address

    @property
    def client(self) -> tuple[str, int] | None:
        """The client address that sent last (where replies go), or None before any."""
        return self._client

    @property
    def down(self) -> RelayStats:
        """Counters client -> target (live; see :meth:`snapshot` for a consistent copy)."""
        return self._channels[_DOWN].stats

    @property
    def up(self) -> RelayStats:
        """Counters target -> client (live)."""
        return self._channels[_UP].stats

    @property
    def pending(self) -> int:
        """Datagrams waiting for their due time."""
        return len(self._heap)

    def snapshot(self) -> dict[str, RelayStats]:
        """A consistent copy of both directions' counters: ``{"down": ..., "up": ...}``."""
        with self._lock:
            return {"down": replace(self.down), "up": replace(self.up)}

    def to_dict(self) -> dict:
        snap = self.snapshot()
        return {k: v.to_dict() for k, v in snap.items()}

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> Self:
        """Start the relay thread (a daemon); a no-op when it runs already."""
        if self._closed:
            raise ParameterError("this LossyRelay was stopped and its sockets closed; create a new one")
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name=f"LossyRelay{self.address}", daemon=True)
            self._thread.start()
        return self

    def stop(self, timeout: float = 2.0) -> None:
        """Stop the thread and close the sockets (datagrams still pending are discarded).

        Re-raises the exception that ended the relay thread early, if any."""
        if self._closed:
            return
        self._stop.set()
        try:
            self._wake_w.send(b"x")
        except OSError:
            pass
        if self._thread is not None:
            self._thread.join(timeout)
        self._closed = True
        for s in (self._client_sock, self._target_sock, self._wake_r, self._wake_w):
            s.close()
        if self.error is not None:
            raise self.error

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def __del__(self) -> None:  # best effort: never leave sockets open
        if not getattr(self, "_closed", True) and not self.running:
            for name in ("_client_sock", "_target_sock", "_wake_r", "_wake_w"):
                s = getattr(self, name, None)
                if s is not None:
                    s.close()

    # -- relay thread -------------------------------------------------------------------------------

    def _run(self) -> None:
        readable = [self._client_sock, self._target_sock, self._wake_r]
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                self._send_due(now)
                timeout = _SELECT_CAP_S
                if self._heap:
                    timeout = min(timeout, max(0.0, self._heap[0][0] - time.monotonic()))
                ready, _, _ = select.select(readable, [], [], timeout)
                for sock in ready:
                    if sock is self._wake_r:
                        try:
                            self._wake_r.recv(64)
                        except OSError:
                            pass
                    else:
                        self._read(sock, _DOWN if sock is self._client_sock else _UP)
        except BaseException as exc:  # noqa: BLE001 - kept for stop() to re-raise in the caller's thread
            self.error = exc

    def _read(self, sock: socket.socket, direction: int) -> None:
        chan = self._channels[direction]
        for _ in range(_BATCH):
            try:
                data, addr = sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ICMP port unreachable from an earlier send (Linux): not a datagram
                continue
            now = time.monotonic()
            with self._lock:
                if direction == _DOWN:
                    self._client = addr
                elif addr != self.target:
                    chan.stats.ignored += 1
                    continue
                chan.stats.received += 1
                if direction == _UP and self._client is None:
                    chan.stats.unroutable += 1  # before any draw: the fates start at the first routable reply
                    continue
                fate = chan.fate(data)
                if fate is None:
                    continue
                index, delay, out, copies = fate
                if len(self._heap) + copies > self.max_pending:
                    chan.stats.overflow += 1
                    continue
                chan.stats.duplicated += copies - 1
                for _c in range(copies):
                    heapq.heappush(self._heap, (now + delay, self._order, direction, index, out))
                    self._order += 1

    def _send_due(self, now: float) -> None:
        heap = self._heap
        for _ in range(_BATCH):
            if not heap or heap[0][0] > now:
                return
            _due, _order, direction, index, data = heapq.heappop(heap)
            chan = self._channels[direction]
            if direction == _DOWN:
                sock, addr = self._target_sock, self.target
            else:
                sock, addr = self._client_sock, self._client
            try:
                sock.sendto(data, addr)
                ok = True
            except OSError:
                ok = False
            with self._lock:
                if ok:
                    chan.stats.forwarded += 1
                else:
                    chan.stats.send_errors += 1
                if index < chan.newest_forwarded:
                    chan.stats.reordered += 1
                else:
                    chan.newest_forwarded = index
