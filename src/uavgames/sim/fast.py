"""Compiled (numba) fast path of the batched tracking simulation.

:func:`simulate_fast` takes the inputs of :func:`uavgames.sim.quadsim.simulate` for a
:class:`~uavgames.sim.laws.TrackingLaw` on an :class:`~uavgames.sim.laws.OffsetReference` and
returns the same :class:`~uavgames.sim.result.SimResult`.  The reference is read once as contiguous
float64 arrays (an OffsetReference as its trajectory, (K, 3), plus its offsets); then one compiled kernel
runs the agents in parallel (``numba.prange``: each thread one block of agents, one parallel region per
run) and, inside, each agent through all control steps, running the seed's cascade:

backstepping (2.22) -> inversion (2.10)-(2.13) -> attitude PID and mixing (2.14)-(2.18) ->
rotor wrench (2.19)-(2.20) -> ``substeps`` RK4 steps of the rigid body (2.1)-(2.6), commands held.

Every formula is written out in the floating-point operation order of the numpy code
(``fastmath`` off), so the states equal the reference to about 1e-12 (the tests check it).
Nothing is allocated inside the kernel: each agent's state and memory are locals and the outputs are
preallocated (K, N, ...) arrays.

Supported: ``integrator="rk4"``, ``inner_loop="pid"``, a reference with ``sample(times)``
(an OffsetReference), runs in which no agent fails.  Both ``stop_on`` values are accepted since
they agree while no agent fails.  The kernel checks each agent at every step the way the reference
does (finite desired force with f_zd above the feasibility floor, finite commands, state within
the bounds); when any agent fails, the run is redone by the numpy reference :func:`simulate`, whose
exit handling (retired agents, exit reasons, messages) is then the answer.  Other integrators, the
ideal inner loop, formation (or any other :class:`ForceLaw`) outer loops, progress callbacks,
sinks and stop flags raise :class:`~uavgames.errors.UnsupportedError` (a ``NotImplementedError``).

Not yet wired into ``uavgames run``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.inversion import MIN_FZ_FRACTION
from uavgames.errors import UnsupportedError
from uavgames.models.layout import N_STATE
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.guard import check_budget
from uavgames.sim.laws import OffsetReference
from uavgames.sim.quadsim import SimConfig, _check_offsets, _initial_states, _state_bounds, simulate
from uavgames.sim.result import ExitReason, SimResult

__all__ = ["check_supported", "compile_kernel", "simulate_fast"]

# indices into the constants vector handed to the kernel
_MASS, _G, _WEIGHT, _MIN_FZ, _K, _LK, _D, _IX, _IY, _IZ, _OMEGA_H, _OMEGA_MAX, _HOVER_DEN = range(13)
_N_CONST = 13
_PI = math.pi
_TWO_PI = 2.0 * math.pi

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
def _deriv(x, mu, t0, t1, t2, c):
    """``dynamics`` at the state tuple ``x`` (operation order of the numpy code); returns the slope tuple."""
    phi, theta, psi = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    a = mu / c[_MASS]
    v = q * sf + r * cf  # inverse of (2.1)
    ix, iy, iz = c[_IX], c[_IY], c[_IZ]
    return (x[3], x[4], x[5],
            a * (sf * sp + cf * st * cp),  # (2.6)
            a * (-sf * cp + cf * st * sp),
            a * (cf * ct) - c[_G],
            p + v * (st / ct),
            q * cf - r * sf,
            v / ct,
            (t0 - (iz - iy) * q * r) / ix,  # Euler: I w' = tau - w x I w
            (t1 - (ix - iz) * r * p) / iy,
            (t2 - (iy - ix) * p * q) / iz)


@numba.njit(cache=True, fastmath=False, inline="always")
def _axpy(x, h, k):
    """``x + h * k`` entry by entry on 12-tuples."""
    return (x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2], x[3] + h * k[3], x[4] + h * k[4], x[5] + h * k[5],
            x[6] + h * k[6], x[7] + h * k[7], x[8] + h * k[8], x[9] + h * k[9], x[10] + h * k[10],
            x[11] + h * k[11])


@numba.njit(cache=True, fastmath=False, inline="always")
def _rk4_end(x, h6, k1, k2, k3, k4):
    """``x + h6 * (k1 + 2 k2 + 2 k3 + k4)`` entry by entry on 12-tuples (integrate.rk4_step)."""
    return (x[0] + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            x[2] + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            x[3] + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            x[4] + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            x[5] + h6 * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            x[6] + h6 * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            x[7] + h6 * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
            x[8] + h6 * (k1[8] + 2.0 * k2[8] + 2.0 * k3[8] + k4[8]),
            x[9] + h6 * (k1[9] + 2.0 * k2[9] + 2.0 * k3[9] + k4[9]),
            x[10] + h6 * (k1[10] + 2.0 * k2[10] + 2.0 * k3[10] + k4[10]),
            x[11] + h6 * (k1[11] + 2.0 * k2[11] + 2.0 * k3[11] + k4[11]))


@numba.njit(cache=True, fastmath=False, inline="always")
def _run_agent(i, x0, pos, vel, acc, yaw, off, c, kp, kd, P, D, I, bounds, Tc, dt, ns,
               states, pos_ref, vel_ref, force_des, euler_des, thrust, torque, rotor_speed):
    """Control steps ``0..n`` of agent ``i`` (plant steps between them), state and memory in locals.

    The reference of agent ``i`` is column ``col`` of ``pos``, ``vel``, ``acc``, ``yaw`` (``col = i``, or 0 when they
    hold one column for all agents) with ``off[i]`` added to the position; ``pos_ref``, ``vel_ref`` get what it used.
    Returns the step at which the agent failed (the reference then decides what happens), or -1."""
    n = states.shape[0] - 1
    col = i if pos.shape[1] > 1 else i - i  # (not 0: the prange index may be unsigned)
    o0, o1, o2 = off[i, 0], off[i, 1], off[i, 2]
    x = (x0[i, 0], x0[i, 1], x0[i, 2], x0[i, 3], x0[i, 4], x0[i, 5],
         x0[i, 6], x0[i, 7], x0[i, 8], x0[i, 9], x0[i, 10], x0[i, 11])
    integ0 = integ1 = integ2 = 0.0
    prev0 = prev1 = prev2 = 0.0
    h = 0.5 * dt
    h6 = dt / 6.0
    mass, omax = c[_MASS], c[_OMEGA_MAX]
    for k in range(n + 1):
        for j in range(N_STATE):
            states[k, i, j] = x[j]
        px, py, pz = pos[k, col, 0] + o0, pos[k, col, 1] + o1, pos[k, col, 2] + o2  # OffsetReference.sample
        vx, vy, vz = vel[k, col, 0], vel[k, col, 1], vel[k, col, 2]
        pos_ref[k, i, 0], pos_ref[k, i, 1], pos_ref[k, i, 2] = px, py, pz
        vel_ref[k, i, 0], vel_ref[k, i, 1], vel_ref[k, i, 2] = vx, vy, vz
        # backstepping (2.22): m (acc + kd vel_err + kp pos_err), then + m g on z
        fx = mass * (acc[k, col, 0] + kd[0] * (vx - x[3]) + kp[0] * (px - x[0]))
        fy = mass * (acc[k, col, 1] + kd[1] * (vy - x[4]) + kp[1] * (py - x[1]))
        fz = mass * (acc[k, col, 2] + kd[2] * (vz - x[5]) + kp[2] * (pz - x[2]))
        fz += c[_WEIGHT]
        force_des[k, i, 0], force_des[k, i, 1], force_des[k, i, 2] = fx, fy, fz
        if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)) or not fz > c[_MIN_FZ]:
            return k
        # inversion (2.10)-(2.13)
        psi = yaw[k, col]
        sp, cp = math.sin(psi), math.cos(psi)
        theta_d = math.atan((fx * cp + fy * sp) / fz)
        ct = math.cos(theta_d)
        phi_d = math.atan(ct * (fx * sp - fy * cp) / fz)
        cphi_ctheta = math.cos(phi_d) * ct
        mu_d = fz / cphi_ctheta
        wdot = mu_d / mass - c[_G] * cphi_ctheta
        # attitude loop (2.14): Euler-rate backward differences, wrapped yaw difference
        if k > 0:
            e0 = (phi_d - prev0) / Tc
            e1 = (theta_d - prev1) / Tc
            e2 = _wrap(psi - prev2) / Tc
        else:
            e0 = e1 = e2 = 0.0
        sfd, cfd, std, ctd = math.sin(phi_d), math.cos(phi_d), math.sin(theta_d), math.cos(theta_d)
        rd0 = e0 - std * e2
        rd1 = cfd * e1 + ctd * sfd * e2
        rd2 = -sfd * e1 + ctd * cfd * e2
        err0 = phi_d - x[6]
        err1 = theta_d - x[7]
        err2 = _wrap(psi - x[8])
        # PID (2.15), integral used before its update
        d0 = P[0] * err0 + D[0] * (rd0 - x[9]) + I[0] * integ0
        d1 = P[1] * err1 + D[1] * (rd1 - x[10]) + I[1] * integ1
        d2 = P[2] * err2 + D[2] * (rd2 - x[11]) + I[2] * integ2
        base = c[_OMEGA_H] + mass * wdot / c[_HOVER_DEN]  # (2.17)-(2.18)
        # MIXER (2.16), accumulated column by column as cmd @ MIXER.T; clipped to [0, omega_max]
        w1 = min(max(base - d1 + d2, 0.0), omax)
        w2 = min(max(base - d0 - d2, 0.0), omax)
        w3 = min(max(base + d1 + d2, 0.0), omax)
        w4 = min(max(base + d0 - d2, 0.0), omax)
        integ0 = integ0 + Tc * err0
        integ1 = integ1 + Tc * err1
        integ2 = integ2 + Tc * err2
        prev0, prev1, prev2 = phi_d, theta_d, psi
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
            return k
        if k == n:
            break
        # RK4 (integrate.rk4_step), mu and tau held over the control period
        for _ in range(ns):
            k1 = _deriv(x, mu, t0, t1, t2, c)
            k2 = _deriv(_axpy(x, h, k1), mu, t0, t1, t2, c)
            k3 = _deriv(_axpy(x, h, k2), mu, t0, t1, t2, c)
            k4 = _deriv(_axpy(x, dt, k3), mu, t0, t1, t2, c)
            x = _rk4_end(x, h6, k1, k2, k3, k4)
        for j in range(N_STATE):
            if not abs(x[j]) <= bounds[j]:  # also False for NaN
                return k
    return -1


@numba.njit(parallel=True, fastmath=False, cache=True)
def _kernel(x0, pos, vel, acc, yaw, off, c, kp, kd, P, D, I, bounds, Tc, dt, ns,
            states, pos_ref, vel_ref, force_des, euler_des, thrust, torque, rotor_speed, fail_step):
    """All agents (``numba.prange``: each thread one block of agents), each through all control steps ``0..n``.

    ``fail_step[i]`` is the step at which agent ``i`` failed (it is not run further), or -1."""
    for i in numba.prange(x0.shape[0]):
        fail_step[i] = _run_agent(i, x0, pos, vel, acc, yaw, off, c, kp, kd, P, D, I, bounds, Tc, dt, ns,
                                  states, pos_ref, vel_ref, force_des, euler_des, thrust, torque, rotor_speed)


def check_supported(reference, cfg: SimConfig, progress=None, sink=None, stop=None) -> None:
    """Raise :class:`~uavgames.errors.UnsupportedError` for what the fast path does not do (yet)."""
    if cfg.integrator != "rk4":
        raise UnsupportedError(f"the fast path integrates with rk4 only, not {cfg.integrator!r}; "
                                  "use uavgames.sim.quadsim.simulate")
    if cfg.inner_loop != "pid":
        raise UnsupportedError(f"the fast path runs the PID inner loop only, not {cfg.inner_loop!r}; "
                                  "use uavgames.sim.quadsim.simulate")
    if hasattr(reference, "start") or not hasattr(reference, "sample"):
        raise UnsupportedError(f"the fast path runs the tracking law on a reference with sample(times) (an "
                                  f"OffsetReference), not {type(reference).__name__}; formation and other ForceLaw "
                                  "outer loops need uavgames.sim.quadsim.simulate_law")
    for name, v in (("progress", progress), ("sink", sink), ("stop", stop)):
        if v is not None:
            raise UnsupportedError(f"the fast path takes no {name} (yet); use uavgames.sim.quadsim.simulate")


def _reference_columns(reference, times: np.ndarray, na: int):
    """The reference as contiguous float64 ``pos, vel, acc`` (K, M, 3), ``yaw`` (K, M) and offsets ``off`` (na, 3).

    An :class:`OffsetReference` gives its trajectory once (M = 1) and its offsets, the kernel adding them as
    ``OffsetReference.sample`` does (so no (K, na, 3) copies are built); any other reference is sampled per agent
    (M = na) with zero offsets.  ``pos`` is None when the shapes do not fit ``na`` agents."""
    if type(reference) is OffsetReference:
        cols = tuple(np.ascontiguousarray(np.asarray(a, dtype=float))[:, None, :] for a in reference.traj(times))
        yaw = np.full((times.shape[0], 1), float(getattr(reference.traj, "yaw", 0.0)))
        off = np.ascontiguousarray(reference.offsets, dtype=float)
    else:
        *cols, yaw = (np.ascontiguousarray(np.asarray(a, dtype=float)) for a in reference.sample(times))
        off = np.zeros((na, 3))
    pos, vel, acc = cols
    k = times.shape[0]
    if pos.shape != (k, pos.shape[1], 3) or pos.shape[1] not in (1, na) or yaw.shape != (k, pos.shape[1]) \
            or vel.shape != pos.shape or acc.shape != pos.shape or off.shape != (na, 3):
        return None, None, None, None, None
    return pos, vel, acc, yaw, off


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
    pos, vel, acc, yaw, off = _reference_columns(reference, times, na)
    if pos is None:
        return simulate(params, gains, pid, reference, x0, cfg)  # the reference names the shape error
    k = n + 1

    def z(*tail):  # every entry is written by the kernel when no agent fails (else the reference answers)
        return np.empty((k, na) + tail)

    states, pos_ref, vel_ref = z(N_STATE), z(3), z(3)
    force_des, euler_des, thrust, torque, rotor_speed = z(3), z(3), z(), z(3), z(4)
    fail_step = np.empty(na, dtype=np.int64)
    _kernel(x0, pos, vel, acc, yaw, off, _constants(params), gains.kp, gains.kd, np.asarray(pid.P, dtype=float),
            np.asarray(pid.D, dtype=float), np.asarray(pid.I, dtype=float), _state_bounds(cfg),
            float(cfg.control_dt), float(cfg.dt), int(cfg.substeps), states, pos_ref, vel_ref, force_des,
            euler_des, thrust,
            torque, rotor_speed, fail_step)
    if np.any(fail_step >= 0):  # an agent failed: the reference's exit handling decides the result
        return simulate(params, gains, pid, reference, x0, cfg)
    return SimResult(
        t=times, states=states, pos_ref=pos_ref, vel_ref=vel_ref, force_des=force_des, euler_des=euler_des, thrust=thrust,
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
