"""The formation outer loop as a :class:`~uavgames.sim.quadsim.ForceLaw`.

Batch rows: row 0 is the leader, rows 1..N the followers -- every one the
full nonlinear quadrotor with its inner attitude loop.  The leader flies its
trajectory with the single-UAV backstepping law (2.22); each follower uses
(2.43) with its own state (undelayed) and what its in-links deliver
(:class:`~uavgames.formation.links.LinkBuffer`: delays, loss).

Leader acceleration ``V_0'`` in (2.43): the leader's *planned* trajectory
acceleration, known to every follower (``leader_accel="all"``, the seed's
(2.43) literally), only to the pinned ones (``"pinned"``), or to none
(``"none"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavgames.control.backstepping import desired_force
from uavgames.formation.consensus import Edges, Formation, consensus_errors, formation_force
from uavgames.formation.links import DelaySpec, LinkBuffer, LinkModelError, LossSpec, link_delays
from uavgames.models.layout import POS, POSVEL, VEL
from uavgames.models.quadrotor import QuadrotorParams


@dataclass
class FormationLaw:
    """Leader tracking + distributed follower forces, with communication links.

    Parameters
    ----------
    formation : Formation
    leader_traj : trajectory (``traj(t) -> (pos, vel, acc)``, ``yaw`` attribute)
    params : QuadrotorParams
    delay : DelaySpec
    loss : LossSpec
    packet_period : float or None
        Link packet period [s]; default the control period.
    rng : numpy.random.Generator
        For packet loss and time-varying delay phases.
    leader_accel : {"all", "pinned", "none"}
    """

    formation: Formation
    leader_traj: object
    params: QuadrotorParams
    delay: DelaySpec = field(default_factory=DelaySpec)
    loss: LossSpec = field(default_factory=LossSpec)
    packet_period: float | None = None
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    leader_accel: str = "all"

    def __post_init__(self) -> None:
        if self.leader_accel not in ("all", "pinned", "none"):
            raise LinkModelError(f"leader_accel must be 'all', 'pinned' or 'none'; got {self.leader_accel!r}")
        self.edges: Edges = self.formation.edges()
        self._scatter = self.edges.scatter()
        self._deg = self.edges.weighted_in_degree()
        g = np.asarray(self.formation.graph.pinning)
        knows = {"all": np.ones(self.formation.n), "pinned": (g > 0).astype(float),
                 "none": np.zeros(self.formation.n)}[self.leader_accel]
        self._acc_mask = knows[:, None]

    @property
    def leader_accel_mask(self) -> np.ndarray:
        """(N,): 1 for each follower that uses the leader's acceleration ``V_0'`` in (2.43), else 0."""
        return self._acc_mask[:, 0]

    @property
    def in_degree(self) -> np.ndarray:
        """(N+1,): ``d_i + g_i`` of every node (0 for the leader), the weight of its own state in (2.35)."""
        return self._deg

    def start(self, times: np.ndarray, batch: tuple[int, ...]) -> None:
        n_nodes = self.formation.n + 1
        if batch != (n_nodes,):
            raise LinkModelError(f"formation of {self.formation.n} followers needs {n_nodes} agents (leader first); "
                                 f"got batch {batch}")
        dt = float(times[1] - times[0]) if times.size > 1 else 1.0
        Tp = self.packet_period or dt
        n_steps = times.size - 1
        n_packets = n_steps // max(1, int(round(Tp / dt))) + 2
        delivered = self.loss.sample(n_packets, self.edges.size, self.rng)
        self.buffer = LinkBuffer(self.edges.src, link_delays(self.delay, self.edges.dst, self.edges.src, self.rng),
                                 delivered, dt, Tp, n_steps, n_nodes, 6, interpolate=self.loss.kind == "none")
        p, v, a = self.leader_traj(times)
        self._ref = (p, v, a)
        self.delivered = delivered

    def __call__(self, k: int, t: float, x: np.ndarray):
        pos, vel = x[:, POS], x[:, VEL]
        p_ref, v_ref, a_ref = (r[k] for r in self._ref)
        self.buffer.push(k, x[:, POSVEL])
        rx = self.buffer.receive(t)
        e_p, e_v = consensus_errors(self.formation, self.edges, self._scatter, self._deg, pos, vel,
                                    rx[:, POS], rx[:, VEL])
        gains, params = self.formation.gains, self.params
        f = np.empty_like(pos)
        f[0] = desired_force(p_ref - pos[0], v_ref - vel[0], a_ref, gains, params)  # leader: (2.22)
        f[1:] = formation_force(e_p, e_v, self._acc_mask * a_ref, gains, params)  # followers: (2.43)
        # targets for logging/metrics: leader its reference, follower i the leader's actual
        # position + Delta_i (the offset-corrected formation error)
        pos_ref = np.vstack([p_ref, pos[0] + self.formation.offsets])
        vel_ref = np.vstack([v_ref, np.broadcast_to(vel[0], (self.formation.n, 3))])
        yaw = np.full(self.formation.n + 1, float(getattr(self.leader_traj, "yaw", 0.0)))
        return f, pos_ref, vel_ref, yaw
