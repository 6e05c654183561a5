"""Linearised F-16 lateral dynamics of the seed's chapter 4 example (seed eqs. 4.56-4.60).

The seed takes the plant from Stevens & Lewis, *Aircraft Control and
Simulation*, example 5.3-1.  Everything here is copied from the seed, in one
place, and read-only:

* state ``x = [beta, phi, p, r, delta_a, delta_r]`` (side-slip, bank angle,
  roll rate, yaw rate, aileron and rudder actuator angles; rad, rad/s);
* input ``u = [u_a, u_r]`` (aileron and rudder servo commands);
* output ``y = [r, p, beta, phi]`` in degrees (the factor 57.2958 of C);
* disturbance ``d`` entering the two actuators through D (4.57);
* weights ``Q = diag(50, 100, 100, 50, 0, 0)``, ``R = rho diag(0.1, 0.7)``,
  ``rho = 0.3``, attenuation level ``gamma = 2.5``;
* the initial stabilising gain (4.60) ``F0 = K0 C``;
* the seed's printed Nash gains (4.58)-(4.59), kept only to compare with
  (never as an oracle; see docs/seed-notes.md);
* ``k = 0.05`` of ``Q = k C'C`` for Algorithm 4.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uavgames.core.arrays import readonly

__all__ = [
    "A",
    "B",
    "C",
    "D",
    "Q",
    "R_BASE",
    "RHO",
    "GAMMA",
    "K0_SEED",
    "F0_SEED",
    "K_NASH_SEED",
    "N_NASH_SEED",
    "K_ALG4",
    "ALG4_ERROR_SEED",
    "GAMMA_STAR_SEED",
    "GAMMA_STAR_KLEINMAN_SEED",
    "RAD2DEG",
    "STATE_NAMES",
    "OUTPUT_NAMES",
    "INPUT_NAMES",
    "weights",
]


#: Radians to degrees as printed in (4.56).
RAD2DEG = 57.2958

STATE_NAMES = ("beta", "phi", "p", "r", "delta_a", "delta_r")
OUTPUT_NAMES = ("r", "p", "beta", "phi")
INPUT_NAMES = ("u_a", "u_r")

#: (4.56) state matrix.
A = readonly([
    [-0.32, 0.064, 0.036, -0.992, 0.0, 0.001],
    [0.0, 0.0, 1.0, 0.004, 0.0, 0.0],
    [-30.65, 0.0, -3.68, 0.665, -0.733, 0.132],
    [8.54, 0.0, -0.025, -0.476, -0.032, -0.062],
    [0.0, 0.0, 0.0, 0.0, -20.2, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, -20.2],
])
#: (4.56) input matrix (the seed prints B').
B = readonly(np.array([[0, 0, 0, 0, 20.2, 0], [0, 0, 0, 0, 0, 20.2]], dtype=float).T)
#: (4.56) output matrix: y = [r, p, beta, phi] in degrees.
C = readonly([
    [0, 0, 0, RAD2DEG, 0, 0],
    [0, 0, RAD2DEG, 0, 0, 0],
    [RAD2DEG, 0, 0, 0, 0, 0],
    [0, RAD2DEG, 0, 0, 0, 0],
])
#: (4.57) disturbance matrix (the seed prints D').
D = readonly(np.array([[0, 0, 0, 0, 3, 0], [0, 0, 0, 0, 0, 2]], dtype=float).T)
#: State weight of section 4.4.
Q = readonly(np.diag([50.0, 100.0, 100.0, 50.0, 0.0, 0.0]))
#: R = rho * R_BASE.
R_BASE = readonly(np.diag([0.1, 0.7]))
RHO = 0.3
GAMMA = 2.5
#: (4.60): F0 = K0_SEED @ C.
K0_SEED = readonly([[-0.0888, -0.1875, 0.7076, -0.2328], [-0.1382, 0.0105, -0.0884, 0.0141]])
F0_SEED = readonly(K0_SEED @ C)
#: (4.58) and (4.59) as printed (4 decimals).
K_NASH_SEED = readonly([[-0.1395, -0.8714, 1.4785, -1.0000], [-0.1410, 0.0273, -0.1070, 0.0330]])
N_NASH_SEED = readonly([[-0.0001, -0.0006, 0.0011, -0.0007], [-0.0005, 0.0001, -0.0004, 0.0001]])
#: Q = K_ALG4 C'C for Algorithm 4 (section 4.4).
K_ALG4 = 0.05
#: "L2 norm difference" of K* and F~ O reported for Algorithm 4.
ALG4_ERROR_SEED = 0.84
#: The two critical attenuation levels stated at the end of section 4.4.
GAMMA_STAR_SEED = 0.05
GAMMA_STAR_KLEINMAN_SEED = 0.49


def weights(rho: float = RHO) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(Q, R)`` of section 4.4 with ``R = rho diag(0.1, 0.7)``."""
    return np.array(Q), float(rho) * np.array(R_BASE)
