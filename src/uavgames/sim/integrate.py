"""Fixed-step integrators for ``x' = f(x)`` with the input held constant
(zero-order hold) over the step.  ``x`` may carry any leading batch axes."""

from __future__ import annotations

from typing import Callable

import numpy as np

Deriv = Callable[[np.ndarray], np.ndarray]


def rk4_step(f: Deriv, x: np.ndarray, dt: float) -> np.ndarray:
    """Classical fourth-order Runge-Kutta step."""
    k1 = f(x)
    k2 = f(x + (0.5 * dt) * k1)
    k3 = f(x + (0.5 * dt) * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Deriv, x: np.ndarray, dt: float) -> np.ndarray:
    """Forward Euler step (first order; for comparison only)."""
    return x + dt * f(x)


INTEGRATORS: dict[str, Callable[[Deriv, np.ndarray, float], np.ndarray]] = {
    "rk4": rk4_step,
    "euler": euler_step,
}
