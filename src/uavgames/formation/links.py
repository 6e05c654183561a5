"""Communication links: per-link delays and packet loss (seed sections 2.3.2, 2.4.1).

A link ``e`` carries the position and velocity of node ``src[e]`` to follower
``dst[e]``.  Packets are sent every ``packet_period`` (a whole multiple of the
control period; the seed's motion capture runs at 100 Hz and the commands at
500 Hz) and arrive ``tau_e(t)`` seconds later; each may be lost.

What the receiver holds at time ``t`` (its own state is never delayed):

* **no loss**: the sender's state at ``t - tau_e(t)``, **linearly interpolated**
  between the two packets around it when ``t - tau_e`` is not a packet time
  (delays need not be multiples of the step);
* **with loss**: the newest packet that was sent no later than
  ``t - tau_e(t)`` and not lost -- held, not interpolated (interpolating
  towards a lost packet would invent data).  The packet at ``t = 0`` is
  taken as delivered (the initial state is known, as the constant initial
  history of a delay equation).

Before ``t = 0`` the history is the initial state (constant initial function).

Delay models: constant (one tau for every link), per link (a matrix ``tau_ij``
for follower links and a vector for leader links), or time-varying bounded
``tau_e(t) = tau_0 + a sin(2 pi t / T + phi_e)`` with ``0 <= a <= tau_0`` and a
per-link phase drawn from the generator.  Loss models: i.i.d. Bernoulli and
Gilbert-Elliott (two-state Markov: good/bad, per link).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.delay import validate_tau
from uavgames.errors import DelayError, LinkModelError, ShapeError
from uavgames.sim.integrate import whole_multiple

__all__ = ["DelaySpec", "LossSpec", "LinkBuffer", "LinkDelays", "LinkModelError", "link_delays"]


def _prob(name: str, p: float) -> float:
    p = float(p)
    if not np.isfinite(p) or p < 0.0 or p > 1.0:
        raise LinkModelError(f"{name} is a probability and must lie in [0, 1]; got {p!r}")
    return p


def _delay(name: str, tau) -> np.ndarray:
    """``tau`` (a scalar or an array of link delays) as floats, each checked by
    :func:`uavgames.delay.validate_tau`; a bad one is a :class:`LinkModelError`."""
    tau = np.asarray(tau, dtype=float)
    try:
        for t in tau.ravel():
            validate_tau(t, name)
    except DelayError as exc:
        raise LinkModelError(f"{name} must be finite and >= 0 seconds; got {np.ravel(tau).tolist()}") from exc
    return tau


@dataclass(frozen=True)
class DelaySpec:
    """Communication delay of every link.

    Parameters
    ----------
    tau : float
        Constant delay of every link [s] (``kind="constant"``), or the mean
        ``tau_0`` of a time-varying one.
    per_link : (N, N) array, optional
        ``tau_ij`` for the link follower j -> follower i (only entries with
        ``a_ij > 0`` are used); with ``leader`` (N,) for leader -> follower i.
    kind : {"constant", "per-link", "sinusoid"}
    amplitude, period : float
        Time-varying delay ``tau_0 + amplitude sin(2 pi t / period + phase_e)``;
        requires ``0 <= amplitude <= tau``.
    """

    tau: float = 0.0
    kind: str = "constant"
    per_link: np.ndarray | None = None
    leader: np.ndarray | None = None
    amplitude: float = 0.0
    period: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("constant", "per-link", "sinusoid"):
            raise LinkModelError(f"delay kind must be 'constant', 'per-link' or 'sinusoid'; got {self.kind!r}")
        _delay("delay tau", self.tau)
        if self.kind == "per-link":
            if self.per_link is None or self.leader is None:
                raise LinkModelError("a per-link delay needs 'per_link' (N x N, tau_ij) and 'leader' (N,) delays")
            object.__setattr__(self, "per_link", _delay("per-link delays", self.per_link))
            object.__setattr__(self, "leader", _delay("leader-link delays", self.leader))
        if self.kind == "sinusoid":
            a = float(self.amplitude)
            if not (0.0 <= a <= float(self.tau)) or not np.isfinite(a):
                raise LinkModelError(f"time-varying delay needs 0 <= amplitude <= tau (so tau(t) >= 0); "
                                     f"got amplitude {a}, tau {self.tau}")
            if not (np.isfinite(self.period) and self.period > 0):
                raise LinkModelError(f"time-varying delay period must be > 0 s; got {self.period}")

    @property
    def max_delay(self) -> float:
        if self.kind == "per-link":
            return float(max(np.max(self.per_link, initial=0.0), np.max(self.leader, initial=0.0)))
        return float(self.tau + (self.amplitude if self.kind == "sinusoid" else 0.0))


@dataclass(frozen=True)
class LossSpec:
    """Packet loss of every link.

    ``kind="none"``; ``"bernoulli"`` with probability ``p`` (i.i.d.);
    ``"gilbert-elliott"``: per link a Markov chain with P(good -> bad) ``p_gb``,
    P(bad -> good) ``p_bg``, loss probability ``loss_good`` / ``loss_bad`` in each
    state (stationary loss rate ``(p_gb loss_bad + p_bg loss_good) / (p_gb + p_bg)``).
    """

    kind: str = "none"
    p: float = 0.0
    p_gb: float = 0.0
    p_bg: float = 1.0
    loss_good: float = 0.0
    loss_bad: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in ("none", "bernoulli", "gilbert-elliott"):
            raise LinkModelError(f"loss kind must be 'none', 'bernoulli' or 'gilbert-elliott'; got {self.kind!r}")
        for name in ("p", "p_gb", "p_bg", "loss_good", "loss_bad"):
            _prob(f"loss {name}", getattr(self, name))
        if self.kind == "gilbert-elliott" and self.p_gb + self.p_bg <= 0:
            raise LinkModelError("Gilbert-Elliott needs p_gb + p_bg > 0 (otherwise the chain never moves)")

    @property
    def stationary_loss(self) -> float:
        if self.kind == "none":
            return 0.0
        if self.kind == "bernoulli":
            return self.p
        pb = self.p_gb / (self.p_gb + self.p_bg)
        return pb * self.loss_bad + (1 - pb) * self.loss_good

    def sample(self, n_packets: int, n_links: int, rng: np.random.Generator) -> np.ndarray:
        """(n_packets, n_links) boolean mask of delivered packets; packet 0 always delivered."""
        if self.kind == "none":
            ok = np.ones((n_packets, n_links), dtype=bool)
        elif self.kind == "bernoulli":
            ok = rng.random((n_packets, n_links)) >= self.p
        else:
            ok = np.empty((n_packets, n_links), dtype=bool)
            pb = self.p_gb / (self.p_gb + self.p_bg)
            bad = rng.random(n_links) < pb  # start in the stationary distribution
            u_state = rng.random((n_packets, n_links))
            u_loss = rng.random((n_packets, n_links))
            for k in range(n_packets):  # a Markov chain: loop over packets, vectorised over links
                ok[k] = u_loss[k] >= np.where(bad, self.loss_bad, self.loss_good)
                bad = np.where(bad, u_state[k] >= self.p_bg, u_state[k] < self.p_gb)
        ok[0] = True
        return ok


class LinkBuffer:
    """History of node states and what each link delivers (see module docs).

    Parameters
    ----------
    src : (E,) int array -- sending node of each link
    link_delay : callable ``t -> (E,) delays`` [s]
    delivered : (P, E) bool array -- packet delivery mask (from :meth:`LossSpec.sample`)
    control_dt, packet_period : float
    n_steps : int -- control steps of the run (history size)
    interpolate : bool -- linear interpolation between packets (only without loss)
    """

    def __init__(self, src: np.ndarray, link_delay, delivered: np.ndarray, control_dt: float,
                 packet_period: float, n_steps: int, n_nodes: int, width: int, interpolate: bool) -> None:
        every = whole_multiple(packet_period, control_dt, "packet_period", "control_dt")
        self.src = np.asarray(src, int)
        self.every = every
        self.Tp = packet_period
        self.delay = link_delay
        self.delivered = delivered
        self.interpolate = interpolate
        n_packets = n_steps // self.every + 2
        if delivered.shape[0] < n_packets:
            raise ShapeError(f"delivery mask has {delivered.shape[0]} packets, need {n_packets}")
        self.hist = np.zeros((n_packets, n_nodes, width))
        self.last_packet = -1
        # newest delivered packet index <= p, per link (cumulative max of delivered indices)
        idx = np.where(delivered, np.arange(delivered.shape[0])[:, None], -1)
        self.newest_ok = np.maximum.accumulate(idx, axis=0)

    def push(self, k: int, values: np.ndarray) -> None:
        """Record node states at control step ``k`` (stored when a packet is sent)."""
        if k % self.every == 0:
            p = k // self.every
            self.hist[p] = values
            self.last_packet = p

    def receive(self, t: float) -> np.ndarray:
        """(E, width) values each link's receiver holds at time ``t``."""
        tau = self.delay(t)
        s = np.maximum(t - tau, 0.0) / self.Tp  # fractional packet index of the wanted sample
        p0 = np.minimum(np.floor(s + 1e-9).astype(int), self.last_packet)
        e = np.arange(self.src.size)
        if self.interpolate:
            frac = np.clip(s - p0, 0.0, 1.0)
            p1 = np.minimum(p0 + 1, self.last_packet)
            frac = np.where(p1 > p0, frac, 0.0)
            return (1.0 - frac)[:, None] * self.hist[p0, self.src] + frac[:, None] * self.hist[p1, self.src]
        p = self.newest_ok[p0, e]
        return self.hist[p, self.src]


@dataclass(frozen=True, eq=False)
class LinkDelays:
    """Delays of the links at time ``t``: ``tau0 + amplitude sin(2 pi t / period + phase)`` (a sinusoid
    delay) or ``tau0`` (``phase`` None: constant or per-link); callable ``t -> (E,)`` delays [s].
    Its fields are what the compiled fast path (:mod:`uavgames.sim.network`) reads."""

    tau0: np.ndarray
    amplitude: float = 0.0
    period: float = 1.0
    phase: np.ndarray | None = None

    def __call__(self, t: float) -> np.ndarray:
        if self.phase is None:
            return self.tau0
        return self.tau0 + self.amplitude * np.sin(2.0 * np.pi * t / self.period + self.phase)


def link_delays(spec: DelaySpec, dst: np.ndarray, src: np.ndarray, rng: np.random.Generator) -> LinkDelays:
    """Delays ``t -> (E,)`` of the links ``src -> dst`` (nodes: 0 leader, i follower i); a sinusoid
    delay draws one phase per link from ``rng``."""
    E = dst.size
    if spec.kind == "constant":
        return LinkDelays(np.full(E, float(spec.tau)))
    if spec.kind == "per-link":
        per, lead = np.asarray(spec.per_link), np.asarray(spec.leader)
        n = per.shape[0]
        if per.shape != (n, n) or lead.shape != (n,):
            raise ShapeError(f"per-link delays need per_link (N, N) and leader (N,); got {per.shape}, {lead.shape}")
        if np.max(dst) > n:
            raise ShapeError(f"per-link delays are for {n} followers but the graph has {int(np.max(dst))}")
        return LinkDelays(np.where(src == 0, lead[dst - 1], per[dst - 1, np.maximum(src - 1, 0)]).astype(float))
    phase = rng.uniform(0.0, 2.0 * np.pi, E)
    return LinkDelays(np.full(E, float(spec.tau)), float(spec.amplitude), float(spec.period), phase)
