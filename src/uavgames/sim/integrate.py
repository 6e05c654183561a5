"""Fixed-step integrators for ``x' = f(x)`` with the input held constant
(zero-order hold) over the step.  ``x`` may carry any leading batch axes."""

from __future__ import annotations

from typing import Callable

import numpy as np

from uavgames.errors import RateError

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


def whole_multiple(period: float, base: float, what: str, base_name: str) -> int:
    """``period / base`` as an integer >= 1, or :class:`~uavgames.errors.RateError`.

    Used for every rate that must fit another: the control period on the
    integration step, a link's packet period on the control period.
    """
    ratio = period / base
    n = round(ratio)
    if abs(ratio - n) > 1e-9 * max(1.0, ratio) or n < 1:
        raise RateError(f"{what} = {period} s is not a whole multiple of {base_name} = {base} s (ratio "
                        f"{ratio:.6g}); choose {what} = n * {base_name} for an integer n >= 1, e.g. "
                        f"{max(1, n) * base:.6g} s")
    return int(n)
