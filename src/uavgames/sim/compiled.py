"""Compiled (numba) formulas of the seed's quadrotor cascade, shared by the kernels of :mod:`uavgames.sim.network`.

Each is written in the floating-point operation order of the numpy code (``fastmath`` off), so the compiled
states equal the numpy reference to about 1e-12: the constants of the cascade (:func:`constants`), the yaw
wrap, the rigid-body slope (2.1)-(2.6) on 12-tuples (:func:`deriv`) and the two RK4 combinations.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from uavgames.control.inversion import MIN_FZ_FRACTION
from uavgames.models.quadrotor import QuadrotorParams

__all__ = ["constants", "pid_gains", "wrap", "deriv", "axpy", "rk4_end", "still", "attitude_rotors", "wrench",
           "inner_loop", "rigid_body_rk4", "C_MASS", "C_G", "C_WEIGHT", "C_MIN_FZ", "C_K", "C_LK", "C_D", "C_IX",
           "C_IY", "C_IZ", "C_OMEGA_H", "C_OMEGA_MAX", "C_HOVER_DEN"]

# indices into the constants vector handed to the kernel
C_MASS, C_G, C_WEIGHT, C_MIN_FZ, C_K, C_LK, C_D, C_IX, C_IY, C_IZ, C_OMEGA_H, C_OMEGA_MAX, C_HOVER_DEN = range(13)
C_N_CONST = 13
_PI = math.pi
_TWO_PI = 2.0 * math.pi

def constants(params: QuadrotorParams) -> np.ndarray:
    """The scalars of the cascade, each computed exactly as the numpy code computes it."""
    c = np.empty(C_N_CONST)
    c[C_MASS], c[C_G], c[C_WEIGHT] = params.mass, params.g, params.weight
    c[C_MIN_FZ] = MIN_FZ_FRACTION * params.weight  # feasible_force
    c[C_K], c[C_LK], c[C_D] = params.k_thrust, params.arm * params.k_thrust, params.d_drag  # rotor_wrench
    c[C_IX], c[C_IY], c[C_IZ] = params.inertia
    c[C_OMEGA_H], c[C_OMEGA_MAX] = params.omega_hover, params.omega_max
    c[C_HOVER_DEN] = 8.0 * params.k_thrust * params.omega_hover  # hover_delta (2.18)
    return c


def pid_gains(pid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The attitude PID's ``(P, D, I)`` as float arrays, the gain arguments of the compiled inner loop."""
    return np.asarray(pid.P, float), np.asarray(pid.D, float), np.asarray(pid.I, float)


@numba.njit(cache=True, fastmath=False, inline="always")
def wrap(a):
    """``wrap_angle``: pi - mod(pi - a, 2 pi).  ``mod(x, 2 pi)`` is ``x`` itself for ``0 <= x < 2 pi`` (the
    usual case: ``a`` a small angle difference), so only other values pay for the modulo."""
    x = _PI - a
    if 0.0 <= x < _TWO_PI:
        return _PI - x
    return _PI - x % _TWO_PI  # numba's float % is CPython's, which is numpy's np.mod


@numba.njit(cache=True, fastmath=False, inline="always")
def deriv(x, mu, t0, t1, t2, c):
    """``dynamics`` at the state tuple ``x`` (operation order of the numpy code); returns the slope tuple."""
    phi, theta, psi = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    sf, cf = math.sin(phi), math.cos(phi)
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(psi), math.cos(psi)
    a = mu / c[C_MASS]
    v = q * sf + r * cf  # inverse of (2.1)
    ix, iy, iz = c[C_IX], c[C_IY], c[C_IZ]
    return (x[3], x[4], x[5],
            a * (sf * sp + cf * st * cp),  # (2.6)
            a * (-sf * cp + cf * st * sp),
            a * (cf * ct) - c[C_G],
            p + v * (st / ct),
            q * cf - r * sf,
            v / ct,
            (t0 - (iz - iy) * q * r) / ix,  # Euler: I w' = tau - w x I w
            (t1 - (ix - iz) * r * p) / iy,
            (t2 - (iy - ix) * p * q) / iz)


@numba.njit(cache=True, fastmath=False, inline="always")
def axpy(x, h, k):
    """``x + h * k`` entry by entry on 12-tuples."""
    return (x[0] + h * k[0], x[1] + h * k[1], x[2] + h * k[2], x[3] + h * k[3], x[4] + h * k[4], x[5] + h * k[5],
            x[6] + h * k[6], x[7] + h * k[7], x[8] + h * k[8], x[9] + h * k[9], x[10] + h * k[10],
            x[11] + h * k[11])


@numba.njit(cache=True, fastmath=False, inline="always")
def rk4_end(x, h6, k1, k2, k3, k4):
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
def still(k):
    """A slope with the attitude and body-rate entries zeroed (the ideal inner loop's ``_ideal_dynamics``)."""
    return (k[0], k[1], k[2], k[3], k[4], k[5], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)



@numba.njit(cache=True, fastmath=False, inline="always")
def attitude_rotors(phi_d, theta_d, psi_d, wdot, phi, theta, psi, p, q, r, mem, first, P, D, Ig, Tc, c):
    """One sample of ``attitude.attitude_control`` (2.14)-(2.18): the four clipped rotor speeds.

    ``mem`` (6: PID integrals, previous commanded angles) is updated in place; ``first``: no previous
    command (zero Euler-rate differences)."""
    if first:
        e0 = e1 = e2 = 0.0
    else:  # (2.14): Euler-rate backward differences, wrapped yaw difference
        e0 = (phi_d - mem[3]) / Tc
        e1 = (theta_d - mem[4]) / Tc
        e2 = wrap(psi_d - mem[5]) / Tc
    sfd, cfd, std, ctd = math.sin(phi_d), math.cos(phi_d), math.sin(theta_d), math.cos(theta_d)
    rd0 = e0 - std * e2
    rd1 = cfd * e1 + ctd * sfd * e2
    rd2 = -sfd * e1 + ctd * cfd * e2
    err0 = phi_d - phi
    err1 = theta_d - theta
    err2 = wrap(psi_d - psi)
    # PID (2.15), integral used before its update
    d0 = P[0] * err0 + D[0] * (rd0 - p) + Ig[0] * mem[0]
    d1 = P[1] * err1 + D[1] * (rd1 - q) + Ig[1] * mem[1]
    d2 = P[2] * err2 + D[2] * (rd2 - r) + Ig[2] * mem[2]
    base = c[C_OMEGA_H] + c[C_MASS] * wdot / c[C_HOVER_DEN]  # (2.17)-(2.18)
    omax = c[C_OMEGA_MAX]
    w1 = min(max(base - d1 + d2, 0.0), omax)  # MIXER (2.16), clipped to [0, omega_max]
    w2 = min(max(base - d0 - d2, 0.0), omax)
    w3 = min(max(base + d1 + d2, 0.0), omax)
    w4 = min(max(base + d0 - d2, 0.0), omax)
    mem[0] = mem[0] + Tc * err0
    mem[1] = mem[1] + Tc * err1
    mem[2] = mem[2] + Tc * err2
    mem[3], mem[4], mem[5] = phi_d, theta_d, psi_d
    return w1, w2, w3, w4


@numba.njit(cache=True, fastmath=False, inline="always")
def wrench(w1, w2, w3, w4, c):
    """``quadrotor.rotor_wrench`` (2.19)-(2.20): thrust and the three body torques."""
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    return c[C_K] * (s1 + s2 + s3 + s4), c[C_LK] * (s4 - s2), c[C_LK] * (s3 - s1), c[C_D] * (s1 + s3 - s2 - s4)


@numba.njit(cache=True, fastmath=False)
def inner_loop(x, eta_d, wdot, mem, first, P, D, Ig, Tc, c):
    """:func:`attitude_rotors` then :func:`wrench` for each of N vehicles: states ``x`` (N, 12), commanded
    angles ``eta_d`` (N, 3), ``wdot`` (N,); ``mem`` (N, 6) is updated in place.  Returns (rotor speeds
    (N, 4), thrusts (N,), torques (N, 3)) -- ``attitude.attitude_control`` then ``quadrotor.rotor_wrench``."""
    n = x.shape[0]
    rotor, mu, tau = np.empty((n, 4)), np.empty(n), np.empty((n, 3))
    for i in range(n):
        w1, w2, w3, w4 = attitude_rotors(eta_d[i, 0], eta_d[i, 1], eta_d[i, 2], wdot[i], x[i, 6], x[i, 7], x[i, 8],
                                         x[i, 9], x[i, 10], x[i, 11], mem[i], first, P, D, Ig, Tc, c)
        mu[i], tau[i, 0], tau[i, 1], tau[i, 2] = wrench(w1, w2, w3, w4, c)
        rotor[i, 0], rotor[i, 1], rotor[i, 2], rotor[i, 3] = w1, w2, w3, w4
    return rotor, mu, tau


@numba.njit(cache=True, fastmath=False, inline="always")
def _plus6(k, d, i):
    """The slope ``k`` with row ``i`` of ``d`` (N, 6) added to its position and velocity entries."""
    return (k[0] + d[i, 0], k[1] + d[i, 1], k[2] + d[i, 2], k[3] + d[i, 3], k[4] + d[i, 4], k[5] + d[i, 5],
            k[6], k[7], k[8], k[9], k[10], k[11])


@numba.njit(cache=True, fastmath=False)
def rigid_body_rk4(x, mu, tau, dw, dt, ns, c):
    """``ns`` steps of ``integrate.rk4_step`` of ``dynamics`` (plus ``dw`` (N, 6) added to the slope's position
    and velocity entries) for N vehicles, ``x`` (N, 12), thrusts ``mu`` (N,) and torques ``tau`` (N, 3) held;
    a new (N, 12) array.  (The virtual vehicle's physics step, :mod:`uavgames.flight.vehicle`, and the
    containment game's quadrotors, :mod:`uavgames.containment.simulate`.)"""
    h, h6 = 0.5 * dt, dt / 6.0
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        m, t0, t1, t2 = mu[i], tau[i, 0], tau[i, 1], tau[i, 2]
        xs = (x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5], x[i, 6], x[i, 7], x[i, 8], x[i, 9], x[i, 10],
              x[i, 11])
        for _ in range(ns):
            q1 = _plus6(deriv(xs, m, t0, t1, t2, c), dw, i)
            q2 = _plus6(deriv(axpy(xs, h, q1), m, t0, t1, t2, c), dw, i)
            q3 = _plus6(deriv(axpy(xs, h, q2), m, t0, t1, t2, c), dw, i)
            q4 = _plus6(deriv(axpy(xs, dt, q3), m, t0, t1, t2, c), dw, i)
            xs = rk4_end(xs, h6, q1, q2, q3, q4)
        for j in range(12):
            out[i, j] = xs[j]
    return out
