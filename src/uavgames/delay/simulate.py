"""Time-domain simulation of linear delay equations, as the seed writes them:

* retarded (2.48):      x'(t) = A0 x(t) + A1 x(t - tau)
* distributed (2.52):   x'(t) = A0 x(t) + A1 int_{-tau}^0 x(t + s) ds

with a constant initial history ``x(s) = x0`` for ``s <= 0``.

Method: classical RK4 with step ``dt <= tau / 2``; the delayed values at the
stage times are cubic-Hermite interpolants of the stored solution and its
derivative (fourth-order accurate between nodes, so the delay need not be a
multiple of the step).  The distributed form is integrated exactly through
``z(t) = int_{t-tau}^t x``, ``z' = x(t) - x(t - tau)``, ``z(0) = tau x0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.delay._common import validate_tau
from uavgames.errors import DelayError, ParameterError
from uavgames.linalg.checks import as_matrix, as_square, as_vector

__all__ = ["simulate_dde", "DDEResult", "MAX_STEPS"]

#: Largest number of steps :func:`simulate_dde` takes before refusing.
MAX_STEPS = 2_000_000


@dataclass(frozen=True)
class DDEResult:
    t: np.ndarray  #: (K,) times
    x: np.ndarray  #: (K, n) states
    diverged: bool  #: stopped early because |x| exceeded the bound

    def growth_rate(self, t_from: float | None = None) -> float:
        """Least-squares slope of log |x(t)| over ``t >= t_from`` (default: the second half)."""
        t_from = self.t[-1] / 2 if t_from is None else t_from
        m = (self.t >= t_from)
        nrm = np.linalg.norm(self.x[m], axis=1)
        m2 = nrm > 0
        if m2.sum() < 2:
            return float("-inf")
        return float(np.polyfit(self.t[m][m2], np.log(nrm[m2]), 1)[0])


def simulate_dde(A0, A1, tau: float, x0, t_final: float, dt: float = 0.01, distributed: bool = False,
                 bound: float = 1e12) -> DDEResult:
    """Integrate a linear retarded or distributed-delay equation (see module doc).

    Parameters
    ----------
    A0, A1 : (n, n) arrays
    tau : float, >= 0 (checked by :func:`~uavgames.delay.validate_tau`)
    x0 : (n,) array -- initial state and constant history
    t_final, dt : float -- horizon and (maximum) step; the step is reduced to
        ``tau / 2`` when larger, and adjusted to divide ``t_final``.
    distributed : bool
    bound : float -- stop (``diverged=True``) once ``|x|`` exceeds it or a state is not finite
        (``inf``: only the latter); also without delay.
    """
    A0 = as_square("A0", A0)
    n = A0.shape[0]
    A1 = as_matrix("A1", A1, shape=(n, n))
    x0 = as_vector("x0", x0, n)
    tau = validate_tau(tau)
    for name, v in (("t_final", t_final), ("dt", dt)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive finite time, got {v!r}")
    if not bound > 0:  # NaN too: a NaN bound would never stop a run
        raise ParameterError(f"bound must be a positive number (inf for no bound), got {bound!r}")
    if tau > 0:
        dt = min(dt, tau / 2)
    if t_final / dt > MAX_STEPS:
        raise DelayError(f"tau = {tau:g} s needs steps <= tau/2: {t_final / dt:.3g} steps over {t_final} s exceed "
                         f"{MAX_STEPS}; use tau = 0 (no delay) or a delay >= {2 * t_final / MAX_STEPS:.2g} s")
    steps = max(1, int(np.ceil(t_final / dt - 1e-9)))
    h = t_final / steps
    if tau == 0:
        return _rk4_undelayed(A0 if distributed else A0 + A1, x0, h, steps, bound)
    return _rk4_delayed(A0, A1, tau, x0, h, steps, distributed, bound)


def _stops(x: np.ndarray, bound: float) -> bool:
    """The divergence stop: a non-finite state, or one beyond the bound."""
    return bool(not np.all(np.isfinite(x)) or np.max(np.abs(x)) > bound)


def _rk4_undelayed(A: np.ndarray, x0: np.ndarray, h: float, steps: int, bound: float) -> DDEResult:
    """RK4 for ``x' = A x`` (``tau = 0``), with the same divergence stop as the delayed case."""
    xs = [x0]
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is the stop below, not a warning
        for _ in range(steps):
            x = xs[-1]
            k1 = A @ x; k2 = A @ (x + h / 2 * k1); k3 = A @ (x + h / 2 * k2); k4 = A @ (x + h * k3)  # noqa: E702
            xs.append(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            if _stops(xs[-1], bound):
                break
    return DDEResult(np.arange(len(xs)) * h, np.array(xs), _stops(xs[-1], bound))


def _rk4_delayed(A0: np.ndarray, A1: np.ndarray, tau: float, x0: np.ndarray, h: float, steps: int,
                 distributed: bool, bound: float) -> DDEResult:
    """RK4 with Hermite-interpolated history for ``tau > 0`` (see module doc)."""
    n = A0.shape[0]
    X = np.empty((steps + 1, n))
    F = np.empty((steps + 1, n))
    X[0] = x0
    z0 = tau * x0
    A0x0 = A0 @ x0
    F[0] = A0x0 + A1 @ (z0 if distributed else x0)

    def delayed(s: float, k_now: int) -> np.ndarray:
        """x(s) for s <= t_k_now, from history (constant before 0)."""
        if s <= 0:
            return x0
        i = min(int(s // h), k_now - 1)
        th = (s - i * h) / h
        h00, h10 = 2 * th**3 - 3 * th**2 + 1, th**3 - 2 * th**2 + th
        h01, h11 = -2 * th**3 + 3 * th**2, th**3 - th**2
        return h00 * X[i] + h10 * h * F[i] + h01 * X[i + 1] + h11 * h * F[i + 1]

    z = z0.copy()
    diverged = False
    k_end = steps
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is the stop below, not a warning
        for k in range(steps):
            t = k * h

            def rhs(s, x, zz):
                xd = delayed(s - tau, k)  # s - tau <= t_k - h: h <= tau / 2 (up to the 1e-9 of the step count)
                if distributed:
                    return A0 @ x + A1 @ zz, x - xd
                return A0 @ x + A1 @ xd, None

            x = X[k]
            k1, l1 = rhs(t, x, z)
            k2, l2 = rhs(t + h / 2, x + h / 2 * k1, z + h / 2 * l1 if distributed else None)
            k3, l3 = rhs(t + h / 2, x + h / 2 * k2, z + h / 2 * l2 if distributed else None)
            k4, l4 = rhs(t + h, x + h * k3, z + h * l3 if distributed else None)
            X[k + 1] = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if distributed:
                z = z + h / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
                F[k + 1] = A0 @ X[k + 1] + A1 @ z
            else:
                F[k + 1] = A0 @ X[k + 1] + A1 @ delayed((k + 1) * h - tau, k + 1)
            if _stops(X[k + 1], bound):
                diverged, k_end = True, k + 1
                break
    return DDEResult(np.arange(k_end + 1) * h, X[: k_end + 1].copy(), diverged)
