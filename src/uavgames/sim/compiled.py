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

__all__ = ["constants", "wrap", "deriv", "axpy", "rk4_end", "still", "C_MASS", "C_G", "C_WEIGHT", "C_MIN_FZ", "C_K",
           "C_LK", "C_D", "C_IX", "C_IY", "C_IZ", "C_OMEGA_H", "C_OMEGA_MAX", "C_HOVER_DEN"]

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
