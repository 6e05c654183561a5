"""Simulation of the containment game on quadrotors (seed section 5.4).

Leaders are static (the linear model is taken at hover).  Every control period ``T`` each follower
measures its output and its neighbours', forms ``xi_i`` (5.4), and applies ``u_i = c_i K_i xi_i``
(the sign that stabilizes, seed-notes C4).  The well-informed followers may carry the seed's
worst-case disturbance ``w_i = -N_i xi_i`` (or the local game's (5.21), ``worst_case_form="game"``); an
external ``w(t)`` can be added on every follower.

``dynamics``:

* ``lti``: the hover model (5.55) ``x' = Ax + Bu + Dw`` itself (RK4 at ``dt``, ``u`` and ``w``
  held over the control period);
* ``nonlinear``: the chapter-2 rigid-body quadrotor (:func:`uavgames.models.quadrotor.dynamics`)
  with its rotors and inner PID attitude loop (:func:`uavgames.control.attitude.attitude_control`)
  tracking the set points of section 5.4: ``theta_d = u_theta``, ``phi_d = u_phi`` (rotated into the
  measured heading ``psi``, since (5.55) is linearised at ``psi = 0``, then each kept within
  ``+-tilt_limit``), ``psi_d = c_psi + u_psi``, thrust ``mu_d = m g + u_mu`` (the inner loop's
  (2.18) with ``w_d' = u_mu / m``, so the rotors give ``mu_d`` to first order at any tilt); the
  disturbance enters as the acceleration ``D w`` on the position/velocity states, as in (5.55).
  The inner loop and the RK4 step run compiled (:mod:`uavgames.sim.compiled`, the same formulas).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from uavgames.containment.certificate import worst_case_gains
from uavgames.containment.game import ContainmentDesign
from uavgames.containment.hull import containment_target, local_errors
from uavgames.control.attitude import AttitudePID
from uavgames.core.arrays import readonly
from uavgames.models.layout import EULER, N_STATE, PHI, PSI, THETA
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.compiled import constants, inner_loop, pid_gains, rigid_body_rk4
from uavgames.sim.guard import StopSignal
from uavgames.sim.integrate import rk4_step, whole_multiple
from uavgames.sim.result import ExitReason

__all__ = ["SimSettings", "ContainmentTrajectory", "simulate", "hover_plant_matrices"]

FloatArray = NDArray[np.float64]


def hover_plant_matrices(mass: float, g: float) -> tuple[FloatArray, FloatArray]:
    """``A``, ``B`` of (5.55): position/velocity, inputs ``(theta, phi, psi, mu)`` about hover."""
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    B = np.zeros((6, 4))
    B[3, 0], B[4, 1], B[5, 3] = g, -g, 1.0 / mass
    return A, B


@dataclass(frozen=True)
class SimSettings:
    t_final: float = 30.0
    dt: float = 0.002  #: integration step [s] (the scenario default)
    control_dt: float = 0.002  #: outer and inner loop period [s] (500 Hz, as the chapter-2 flights)
    sample_dt: float = 0.02  #: stored samples [s]
    dynamics: str = "nonlinear"  #: ``nonlinear`` or ``lti``
    tilt_limit: float = float(np.pi / 6)
    yaw: float = 0.0  #: c_psi [rad]
    worst_case: bool = True  #: a worst-case disturbance on the well-informed followers
    worst_case_form: str = "seed"  #: see :func:`uavgames.containment.certificate.worst_case_gains`
    position_bound: float = 1e4

    @property
    def substeps(self) -> int:
        return whole_multiple(self.control_dt, self.dt, "sim.control_dt", "sim.dt")

    @property
    def store_every(self) -> int:
        return whole_multiple(self.sample_dt, self.control_dt, "sim.sample_dt", "sim.control_dt")

    @property
    def n_control(self) -> int:
        return int(round(self.t_final / self.control_dt))


@dataclass(frozen=True, eq=False)
class ContainmentTrajectory:
    """Samples every ``sample_dt`` (K samples, N followers).  ``euler`` is (phi, theta, psi)."""

    t: FloatArray  #: (K,)
    state: FloatArray  #: (K, N, 6) positions and velocities
    euler: FloatArray  #: (K, N, 3) measured attitude (``lti``: the commanded angles)
    euler_des: FloatArray  #: (K, N, 3) set points
    thrust: FloatArray  #: (K, N) total rotor thrust [N] (``lti``: m g + u_mu)
    xi: FloatArray  #: (K, N, q) local containment errors (5.4)
    w: FloatArray  #: (K, N, p) disturbance applied
    u: FloatArray  #: (K, N, m) outer-loop input (5.55)
    leaders: FloatArray  #: (M, 6) leader states
    exit_reason: ExitReason
    message: str
    t_end: float

    @property
    def positions(self) -> FloatArray:
        return self.state[..., :3]


def simulate(d: ContainmentDesign, leader_pos: FloatArray, follower_pos: FloatArray, cfg: SimSettings,
             params: QuadrotorParams, *, pid: AttitudePID = AttitudePID(),
             w_ext: Callable[[float], FloatArray] | None = None, stop: StopSignal | None = None,
             progress: Callable[[float], None] | None = None) -> ContainmentTrajectory:
    """Run the followers from rest at ``follower_pos`` (N, 3) towards the static leaders (M, 3)."""
    p, g = d.plant, d.graph
    N = g.n_followers
    xl = np.zeros((leader_pos.shape[0], 6))
    xl[:, :3] = leader_pos
    y_l = xl @ p.C.T
    CK = np.stack([f.c * f.K for f in d.followers])  # (N, m, q)
    pw = p.D.shape[1]
    S, Gx = worst_case_gains(d, cfg.worst_case_form if cfg.worst_case else "seed")
    if not cfg.worst_case:
        S[:] = 0.0
    S_i = np.stack([S[i * pw:(i + 1) * pw, i * p.q:(i + 1) * p.q] for i in range(N)])  # (N, p, q)
    G_i = np.stack([Gx[i * pw:(i + 1) * pw, i * 6:(i + 1) * 6] for i in range(N)])  # (N, p, 6)
    x_target = containment_target(g, xl)  # (N, 6): Lemma 3's target of the states, for (5.21)
    nonlinear = cfg.dynamics == "nonlinear"
    x = np.zeros((N, N_STATE if nonlinear else 6))
    x[:, :3] = follower_pos
    # the quadrotors' inner loop and RK4 run compiled (equal to attitude_control / rotor_wrench /
    # rk4_step(dynamics): tests/flight/test_vehicle_compiled.py)
    consts, gains = constants(params), pid_gains(pid)
    att_mem = np.zeros((N, 6))
    ns, every, n = cfg.substeps, cfg.store_every, cfg.n_control
    K = n // every + 1
    buf = {k: np.zeros((K, N) + s) for k, s in (("state", (6,)), ("euler", (3,)), ("euler_des", (3,)), ("thrust", ()),
                                               ("xi", (p.q,)), ("w", (p.D.shape[1],)), ("u", (p.B.shape[1],)))}
    t_s = np.zeros(K)
    mass, grav, lim = params.mass, params.g, cfg.tilt_limit
    reason, message, kk = ExitReason.FINISHED, f"finished at t = {cfg.t_final:g} s", 0
    for k in range(n + 1):
        t = k * cfg.control_dt
        xi = local_errors(g, x[:, :6] @ p.C.T, y_l)
        u = np.einsum("imq,iq->im", CK, xi)
        w = np.einsum("ipk,ik->ip", G_i, x[:, :6] - x_target) - np.einsum("ipq,iq->ip", S_i, xi)
        if w_ext is not None:
            w = w + np.asarray(w_ext(t), float).reshape(w.shape)
        if nonlinear:
            # (5.55) is linearised at psi = 0: rotate the horizontal inputs into the measured heading
            sp, cp = np.sin(x[:, PSI]), np.cos(x[:, PSI])
            theta_d = np.clip(u[:, 0] * cp - u[:, 1] * sp, -lim, lim)
            phi_d = np.clip(u[:, 0] * sp + u[:, 1] * cp, -lim, lim)
            eta_d = np.column_stack([phi_d, theta_d, cfg.yaw + u[:, 2]])
            wdot_d = u[:, 3] / mass  # (2.18) then makes the thrust m g + u_mu
            _, mu, tau = inner_loop(x, eta_d, wdot_d, att_mem, k == 0, *gains, cfg.control_dt, consts)
            euler = x[:, EULER]
        else:
            eta_d = np.column_stack([u[:, 1], u[:, 0], cfg.yaw + u[:, 2]])
            mu = mass * grav + u[:, 3]
            euler = eta_d
        if k % every == 0:
            kk = k // every
            t_s[kk] = t
            for name, val in (("state", x[:, :6]), ("euler", euler), ("euler_des", eta_d), ("thrust", mu),
                              ("xi", xi), ("w", w), ("u", u)):
                buf[name][kk] = val
            if progress is not None and kk % 50 == 0:
                progress(k / n)
        if k == n:
            break
        if stop is not None and stop.is_set():
            reason, message = ExitReason.INTERRUPTED, f"{stop.reason} at t = {t:.4g} s"
            break
        dw = w @ p.D.T  # (N, 6) disturbance on position/velocity

        x_prev = x
        if nonlinear:  # dynamics, with dw added to the slope's position and velocity entries
            x = rigid_body_rk4(x, mu, tau, np.ascontiguousarray(dw), cfg.dt, ns, consts)
        else:
            du = u @ p.B.T + dw

            def f(xx, du=du):
                return xx @ p.A.T + du
            for _ in range(ns):
                x = rk4_step(f, x, cfg.dt)
        bad = ~np.all(np.isfinite(x), axis=1) | np.any(np.abs(x[:, :3]) > cfg.position_bound, axis=1)
        if nonlinear:
            bad |= np.any(np.abs(x[:, [PHI, THETA]]) >= np.pi / 2 - 1e-3, axis=1)
        if np.any(bad):
            x = x_prev
            who = ", ".join(str(i + 1) for i in np.flatnonzero(bad))
            reason = ExitReason.DIVERGED
            message = f"follower(s) {who} left the bounded region or reached |roll|/|pitch| = pi/2 at t = {t:.4g} s"
            break
    keep = kk + 1
    arrays = {name: readonly(b[:keep]) for name, b in buf.items()}
    return ContainmentTrajectory(t=readonly(t_s[:keep]), leaders=readonly(xl), exit_reason=reason, message=message,
                                 t_end=float(t_s[kk]), **arrays)
