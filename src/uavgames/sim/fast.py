"""Compiled (numba) fast path of the batched tracking simulation.

:func:`simulate_fast` takes the inputs of :func:`uavgames.sim.quadsim.simulate` for a
:class:`~uavgames.sim.laws.TrackingLaw` on an :class:`~uavgames.sim.laws.OffsetReference` and
returns the same :class:`~uavgames.sim.result.SimResult`.  The reference is sampled at all control
times with numpy first; then one compiled kernel loops over the control steps and, inside, over the
agents in parallel (``numba.prange``), running per agent the seed's cascade:

backstepping (2.22) -> inversion (2.10)-(2.13) -> attitude PID and mixing (2.14)-(2.18) ->
rotor wrench (2.19)-(2.20) -> ``substeps`` RK4 steps of the rigid body (2.1)-(2.6), commands held.

Every formula is written out in the floating-point operation order of the numpy code
(``fastmath`` off), so the states equal the reference to about 1e-12 (the tests check it).
Nothing is allocated inside the kernel: outputs and per-agent scratch are preallocated.

Supported: ``integrator="rk4"``, ``inner_loop="pid"``, a reference with ``sample(times)``
(an OffsetReference), runs in which no agent fails.  Both ``stop_on`` values are accepted since
they agree while no agent fails.  The kernel checks each agent at every step the way the reference
does (finite desired force with f_zd above the feasibility floor, finite commands, state within
the bounds); when any agent fails, the run is redone by the numpy reference :func:`simulate`, whose
exit handling (retired agents, exit reasons, messages) is then the answer.  Other integrators, the
ideal inner loop, formation (or any other :class:`ForceLaw`) outer loops, progress callbacks,
sinks and stop flags raise :class:`NotImplementedError`.

Not yet wired into ``uavgames run``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.inversion import MIN_FZ_FRACTION
from uavgames.models.layout import N_STATE
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.guard import check_budget
from uavgames.sim.quadsim import SimConfig, _check_offsets, _initial_states, _state_bounds, simulate
from uavgames.sim.result import ExitReason, SimResult

__all__ = ["check_supported", "compile_kernel", "simulate_fast"]

# indices into the constants vector handed to the kernel
_MASS, _G, _WEIGHT, _MIN_FZ, _K, _LK, _D, _IX, _IY, _IZ, _OMEGA_H, _OMEGA_MAX, _HOVER_DEN = range(13)
_N_CONST = 13
_PI = math.pi
_TWO_PI = 2.0 * math.pi

# rows of the per-agent scratch block (N, 6, 12): state, RK4 slopes, RK4 stage
_X, _K1, _K2, _K3, _K4, _XS = range(6)
_N_WORK = 6


def _constants(params: QuadrotorParams) -> np.ndarray:
    """The scalars of the cascade, each computed exactly as the numpy code computes it."""
    c = np.empty(_N_CONST)
    c[_MASS], c[_G], c[_WEIGHT] = params.mass, params.g, params.weight
    c[_MIN_FZ] = MIN_FZ_FRACTION * params.weight  # feasible_force
    c[_K], c[_LK], c[_D] = params.k_thrust, params.arm * params.k_thrust, params.d_drag  # rotor_wrench
    c[_IX], c[_IY], c[_IZ] = params.inertia
    c[_OMEGA_H], c[_OMEGA_MAX] = params.omega_hover, params.omega_max
    c[_HOVER_DEN] = 8.0 * params.k_thrust * params.omega_hover  # hover_delta (2.18)
    return c


@numba.njit(cache=True, fastmath=False, inline="always")
def _wrap(a):
    """``wrap_angle``: pi - mod(pi - a, 2 pi)."""
    return _PI - (_PI - a) % _TWO_PI  # numba's float % is CPython's, which is numpy's np.mod


@numba.njit(cache=True, fastmath=False, inline="always")
def _deriv(w, i, src, dst, mu, t0, t1, t2, c):
    """``dynamics`` of agent ``i`` at state ``w[i, src]`` into ``w[i, dst]`` (operation order of the numpy code)."""
    phi, theta, psi = w[i, src, 6], w[i, src, 7], w[i, src, 8]
    p, q, r = w[i, src, 9], w[i, src, 10], w[i, src, 11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    w[i, dst, 0], w[i, dst, 1], w[i, dst, 2] = w[i, src, 3], w[i, src, 4], w[i, src, 5]
    a = mu / c[_MASS]
    w[i, dst, 3] = a * (sf * sp + cf * st * cp)  # (2.6)
    w[i, dst, 4] = a * (-sf * cp + cf * st * sp)
    w[i, dst, 5] = a * (cf * ct) - c[_G]
    v = q * sf + r * cf  # inverse of (2.1)
    w[i, dst, 6] = p + v * (st / ct)
    w[i, dst, 7] = q * cf - r * sf
    w[i, dst, 8] = v / ct
    ix, iy, iz = c[_IX], c[_IY], c[_IZ]
    w[i, dst, 9] = (t0 - (iz - iy) * q * r) / ix  # Euler: I w' = tau - w x I w
    w[i, dst, 10] = (t1 - (ix - iz) * r * p) / iy
    w[i, dst, 11] = (t2 - (iy - ix) * p * q) / iz


@numba.njit(cache=True, fastmath=False, inline="always")
def _agent_step(i, k, n, ns, Tc, dt, pos, vel, acc, yaw, c, kp, kd, P, D, I, bounds,
                states, force_des, euler_des, thrust, torque, rotor_speed, integ, prev, work):
    """Control step ``k`` of agent ``i`` (and the plant steps to ``k + 1`` unless ``k == n``).

    Returns False when the agent fails (the reference then decides what happens)."""
    for j in range(N_STATE):
        states[k, i, j] = work[i, _X, j]
    # backstepping (2.22): m (acc + kd vel_err + kp pos_err), then + m g on z
    for j in range(3):
        pe = pos[k, i, j] - work[i, _X, j]
        ve = vel[k, i, j] - work[i, _X, 3 + j]
        force_des[k, i, j] = c[_MASS] * (acc[k, i, j] + kd[j] * ve + kp[j] * pe)
    force_des[k, i, 2] += c[_WEIGHT]
    fx, fy, fz = force_des[k, i, 0], force_des[k, i, 1], force_des[k, i, 2]
    if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)) or not fz > c[_MIN_FZ]:
        return False
    # inversion (2.10)-(2.13)
    psi = yaw[k, i]
    sp, cp = math.sin(psi), math.cos(psi)
    theta_d = math.atan((fx * cp + fy * sp) / fz)
    ct = math.cos(theta_d)
    phi_d = math.atan(ct * (fx * sp - fy * cp) / fz)
    cphi_ctheta = math.cos(phi_d) * ct
    mu_d = fz / cphi_ctheta
    wdot = mu_d / c[_MASS] - c[_G] * cphi_ctheta
    # attitude loop (2.14): Euler-rate backward differences, wrapped yaw difference
    if k > 0:
        e0 = (phi_d - prev[i, 0]) / Tc
        e1 = (theta_d - prev[i, 1]) / Tc
        e2 = _wrap(psi - prev[i, 2]) / Tc
    else:
        e0 = e1 = e2 = 0.0
    sfd, cfd, std, ctd = math.sin(phi_d), math.cos(phi_d), math.sin(theta_d), math.cos(theta_d)
    rd0 = e0 - std * e2
    rd1 = cfd * e1 + ctd * sfd * e2
    rd2 = -sfd * e1 + ctd * cfd * e2
    err0 = phi_d - work[i, _X, 6]
    err1 = theta_d - work[i, _X, 7]
    err2 = _wrap(psi - work[i, _X, 8])
    # PID (2.15), integral used before its update
    d0 = P[0] * err0 + D[0] * (rd0 - work[i, _X, 9]) + I[0] * integ[i, 0]
    d1 = P[1] * err1 + D[1] * (rd1 - work[i, _X, 10]) + I[1] * integ[i, 1]
    d2 = P[2] * err2 + D[2] * (rd2 - work[i, _X, 11]) + I[2] * integ[i, 2]
    base = c[_OMEGA_H] + c[_MASS] * wdot / c[_HOVER_DEN]  # (2.17)-(2.18)
    # MIXER (2.16), accumulated column by column as cmd @ MIXER.T; clipped to [0, omega_max]
    omax = c[_OMEGA_MAX]
    w1 = min(max(base - d1 + d2, 0.0), omax)
    w2 = min(max(base - d0 - d2, 0.0), omax)
    w3 = min(max(base + d1 + d2, 0.0), omax)
    w4 = min(max(base + d0 - d2, 0.0), omax)
    integ[i, 0] = integ[i, 0] + Tc * err0
    integ[i, 1] = integ[i, 1] + Tc * err1
    integ[i, 2] = integ[i, 2] + Tc * err2
    prev[i, 0], prev[i, 1], prev[i, 2] = phi_d, theta_d, psi
    # rotor wrench (2.19)-(2.20)
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    mu = c[_K] * (s1 + s2 + s3 + s4)
    t0 = c[_LK] * (s4 - s2)
    t1 = c[_LK] * (s3 - s1)
    t2 = c[_D] * (s1 + s3 - s2 - s4)
    euler_des[k, i, 0], euler_des[k, i, 1], euler_des[k, i, 2] = phi_d, theta_d, psi
    thrust[k, i] = mu
    torque[k, i, 0], torque[k, i, 1], torque[k, i, 2] = t0, t1, t2
    rotor_speed[k, i, 0], rotor_speed[k, i, 1] = w1, w2
    rotor_speed[k, i, 2], rotor_speed[k, i, 3] = w3, w4
    if not (math.isfinite(phi_d) and math.isfinite(theta_d) and math.isfinite(psi) and math.isfinite(mu)
            and math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2) and math.isfinite(w1)
            and math.isfinite(w2) and math.isfinite(w3) and math.isfinite(w4)):
        return False
    if k == n:
        return True
    # RK4 (integrate.rk4_step), mu and tau held over the control period
    h = 0.5 * dt
    h6 = dt / 6.0
    for _ in range(ns):
        _deriv(work, i, _X, _K1, mu, t0, t1, t2, c)
        for j in range(N_STATE):
            work[i, _XS, j] = work[i, _X, j] + h * work[i, _K1, j]
        _deriv(work, i, _XS, _K2, mu, t0, t1, t2, c)
        for j in range(N_STATE):
            work[i, _XS, j] = work[i, _X, j] + h * work[i, _K2, j]
        _deriv(work, i, _XS, _K3, mu, t0, t1, t2, c)
        for j in range(N_STATE):
            work[i, _XS, j] = work[i, _X, j] + dt * work[i, _K3, j]
        _deriv(work, i, _XS, _K4, mu, t0, t1, t2, c)
        for j in range(N_STATE):
            work[i, _X, j] = work[i, _X, j] + h6 * (work[i, _K1, j] + 2.0 * work[i, _K2, j] + 2.0 * work[i, _K3, j]
                                                   + work[i, _K4, j])
    ok = True
    for j in range(N_STATE):
        if not abs(work[i, _X, j]) <= bounds[j]:  # also False for NaN
            ok = False
    return ok


@numba.njit(parallel=True, fastmath=False, cache=True)
def _kernel(x0, pos, vel, acc, yaw, c, kp, kd, P, D, I, bounds, Tc, dt, ns,
            states, force_des, euler_des, thrust, torque, rotor_speed, integ, prev, work, failed):
    """All control steps ``0..n`` of all agents; returns the first step at which an agent failed, or -1."""
    n = states.shape[0] - 1
    na = x0.shape[0]
    for i in range(na):
        for j in range(N_STATE):
            work[i, _X, j] = x0[i, j]
        failed[i] = 0
    for k in range(n + 1):
        for i in numba.prange(na):
            if not _agent_step(i, k, n, ns, Tc, dt, pos, vel, acc, yaw, c, kp, kd, P, D, I, bounds,
                               states, force_des, euler_des, thrust, torque, rotor_speed, integ, prev, work):
                failed[i] = 1
        for i in range(na):
            if failed[i]:
                return k
    return -1


def check_supported(reference, cfg: SimConfig, progress=None, sink=None, stop=None) -> None:
    """Raise :class:`NotImplementedError` for what the fast path does not do (yet)."""
    if cfg.integrator != "rk4":
        raise NotImplementedError(f"the fast path integrates with rk4 only, not {cfg.integrator!r}; "
                                  "use uavgames.sim.quadsim.simulate")
    if cfg.inner_loop != "pid":
        raise NotImplementedError(f"the fast path runs the PID inner loop only, not {cfg.inner_loop!r}; "
                                  "use uavgames.sim.quadsim.simulate")
    if hasattr(reference, "start") or not hasattr(reference, "sample"):
        raise NotImplementedError(f"the fast path runs the tracking law on a reference with sample(times) (an "
                                  f"OffsetReference), not {type(reference).__name__}; formation and other ForceLaw "
                                  "outer loops need uavgames.sim.quadsim.simulate_law")
    for name, v in (("progress", progress), ("sink", sink), ("stop", stop)):
        if v is not None:
            raise NotImplementedError(f"the fast path takes no {name} (yet); use uavgames.sim.quadsim.simulate")


def simulate_fast(
    params: QuadrotorParams,
    gains: BacksteppingGains,
    pid: AttitudePID,
    reference,
    x0: np.ndarray,
    config: SimConfig | None = None,
    progress=None,
    *,
    sink=None,
    stop=None,
) -> SimResult:
    """Compiled equivalent of :func:`uavgames.sim.quadsim.simulate` (module doc for what is supported).

    Returns the :class:`SimResult` of ``simulate`` to ~1e-12 in every array.  A run in which an
    agent fails is redone by ``simulate`` and its result returned.
    """
    cfg = config or SimConfig()
    check_supported(reference, cfg, progress, sink, stop)
    x0 = _initial_states(x0)
    _check_offsets(reference, x0, "the reference")
    n, na = cfg.n_control, x0.shape[0]
    check_budget(n + 1, (na,), n * cfg.substeps, cfg.control_dt, cfg.dt)
    times = np.arange(n + 1) * cfg.control_dt
    pos, vel, acc, yaw = (np.ascontiguousarray(np.asarray(a, dtype=float)) for a in reference.sample(times))
    if pos.shape != (n + 1, na, 3) or yaw.shape != (n + 1, na):
        return simulate(params, gains, pid, reference, x0, cfg)  # the reference names the shape error
    k = n + 1

    def z(*tail):  # every entry is written by the kernel when no agent fails (else the reference answers)
        return np.empty((k, na) + tail)

    states, force_des, euler_des, thrust, torque, rotor_speed = z(N_STATE), z(3), z(3), z(), z(3), z(4)
    integ, prev = np.zeros((na, 3)), np.zeros((na, 3))
    work = np.zeros((na, _N_WORK, N_STATE))
    failed = np.zeros(na, dtype=np.int64)
    k_fail = _kernel(x0, pos, vel, acc, yaw, _constants(params), gains.kp, gains.kd, np.asarray(pid.P, dtype=float),
                     np.asarray(pid.D, dtype=float), np.asarray(pid.I, dtype=float), _state_bounds(cfg),
                     float(cfg.control_dt), float(cfg.dt), int(cfg.substeps), states, force_des, euler_des, thrust,
                     torque, rotor_speed, integ, prev, work, failed)
    if k_fail >= 0:  # an agent failed: the reference's exit handling decides the result
        return simulate(params, gains, pid, reference, x0, cfg)
    return SimResult(
        t=times, states=states, pos_ref=pos, vel_ref=vel, force_des=force_des, euler_des=euler_des, thrust=thrust,
        torque=torque, rotor_speed=rotor_speed, exit_reason=ExitReason.FINISHED,
        message=f"reached t_final = {cfg.t_final} s", dt=cfg.dt, control_dt=cfg.control_dt,
        agent_exit=np.full(na, ExitReason.FINISHED.value).astype(str), agent_t_end=np.full(na, float(n * cfg.control_dt)),
    )


def compile_kernel() -> float:
    """Compile (or load from the cache) the kernel with a one-agent, one-step run; returns the seconds it took."""
    import time

    from uavgames.control.trajectory import Hover
    from uavgames.sim.laws import OffsetReference

    t0 = time.perf_counter()
    x0 = np.zeros((1, N_STATE))
    x0[0, 2] = 1.0
    simulate_fast(QuadrotorParams(), BacksteppingGains(), AttitudePID(), OffsetReference(Hover(), np.zeros((1, 3))),
                  x0, SimConfig(t_final=0.002))
    return time.perf_counter() - t0
