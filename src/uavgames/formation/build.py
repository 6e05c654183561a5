"""Kind ``formation``: validated scenario -> domain objects (leader row 0, followers rows 1..N)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.formation.consensus import Formation
from uavgames.formation.law import FormationLaw
from uavgames.formation.links import DelaySpec, LossSpec
from uavgames.graphs import Digraph
from uavgames.models.layout import N_STATE, POS
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import SimConfig
from uavgames.single.build import build_trajectory, vehicle_stack

__all__ = ["BuiltFormation", "build_formation"]


@dataclass(frozen=True)
class BuiltFormation:
    """Everything a formation scenario needs to run."""

    params: QuadrotorParams
    gains: BacksteppingGains
    pid: AttitudePID
    trajectory: object
    formation: Formation
    law: FormationLaw
    x0: np.ndarray
    config: SimConfig
    names: tuple[str, ...]


def build_formation(scn) -> BuiltFormation:
    """Objects of a formation scenario: leader (row 0) and followers (rows 1..N)."""
    params, gains, pid, cfg = vehicle_stack(scn)
    traj = build_trajectory(scn.leader)
    form = Formation(Digraph(scn.graph.adjacency, scn.graph.pinning), np.asarray(scn.offsets, float), gains)
    d, lo, li = scn.links.delay, scn.links.loss, scn.links
    delay = DelaySpec(tau=d.tau, kind=d.kind, per_link=None if d.per_link is None else np.asarray(d.per_link),
                      leader=None if d.leader is None else np.asarray(d.leader), amplitude=d.amplitude,
                      period=d.period)
    loss = LossSpec(kind=lo.kind, p=lo.p, p_gb=lo.p_gb, p_bg=lo.p_bg, loss_good=lo.loss_good, loss_bad=lo.loss_bad)
    law = FormationLaw(form, traj, params, delay=delay, loss=loss, packet_period=li.packet_period,
                       rng=np.random.default_rng(li.seed), leader_accel=li.leader_accel)
    n = form.n
    x0 = np.zeros((n + 1, N_STATE))
    x0[:, POS] = np.asarray(scn.initial.leader_position) + form.node_offsets
    if scn.initial.follower_error is not None:
        x0[1:, POS] += np.asarray(scn.initial.follower_error)
    names = ("leader",) + tuple(f"follower{i}" for i in range(1, n + 1))
    return BuiltFormation(params, gains, pid, traj, form, law, x0, cfg, names)
