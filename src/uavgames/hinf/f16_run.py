"""The computation behind scenario ``hinf-f16`` (seed Figs 20-25): designs and responses.

:func:`f16_run` computes everything (pure, no files); :mod:`uavgames.hinf.figures`
only draws the returned :class:`F16Run`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from uavgames.core.arrays import readonly
from uavgames.hinf.designs import alg1, alg2, nash
from uavgames.hinf.plant import f16_lateral
from uavgames.hinf.result import HinfDesign
from uavgames.hinf.schema import LearningConfig
from uavgames.hinf.workflow import design
from uavgames.linalg import observability_matrix, solve_gare
from uavgames.models import f16_lateral as f16

__all__ = ["F16Run", "f16_run", "simulate_linear", "X0_FIGURES"]

#: Initial state of the response figures (our choice; the seed does not print it):
#: beta = phi = 0.1 rad, p = r = 0.1 rad/s, actuators at rest.
X0_FIGURES = (0.1, 0.1, 0.1, 0.1, 0.0, 0.0)


def simulate_linear(A_cl: NDArray, x0: NDArray, t_final: float, dt: float) -> tuple[NDArray, NDArray]:
    """Exact samples of ``x' = A_cl x`` (matrix exponential): ``(t, x)`` with x of shape (N, n)."""
    N = int(round(t_final / dt)) + 1
    Phi = sla.expm(np.asarray(A_cl) * dt)
    X = np.empty((N, len(x0)))
    X[0] = x0
    for i in range(N - 1):
        X[i + 1] = Phi @ X[i]
    return dt * np.arange(N), X


@dataclass(frozen=True, eq=False)
class F16Run:
    """Results for the F-16 figures.

    Attributes
    ----------
    t : ndarray (N,)
    y_open, y_nash, y_alg4 : ndarray (N, 4)
        Outputs (degrees) with no control (Fig. 20), with the Nash OPFB gains and the worst-case
        disturbance d = N y (Fig. 21), and with Algorithm 4's u = -F~ Y and d = G~ Y (Fig. 25).
    nash, alg1, alg2, alg3, alg4 : HinfDesign
    alg4_error : ndarray (iterations,)
        ``||F~_k O - K*||_2`` per Algorithm 4 iteration.
    """

    t: NDArray
    y_open: NDArray
    y_nash: NDArray
    y_alg4: NDArray
    nash: HinfDesign
    alg1: HinfDesign
    alg2: HinfDesign
    alg3: HinfDesign
    alg4: HinfDesign
    alg4_error: NDArray


def f16_run(t_final: float = 10.0, dt: float = 0.01, seed: int = 0) -> F16Run:
    """Run every chapter-4 method on the F-16 and simulate the figure responses."""
    pl = f16_lateral()
    x0 = np.array(X0_FIGURES)
    dn = nash(pl)
    a1 = alg1(pl)
    a2 = alg2(pl)
    a3 = design(pl, "alg3", learning=LearningConfig(seed=seed))
    a4 = design(pl, "alg4", learning=LearningConfig(seed=seed, k=f16.K_ALG4))
    t, x_open = simulate_linear(pl.A, x0, t_final, dt)
    _, x_nash = simulate_linear(pl.A - pl.B @ dn.Kx + pl.D @ dn.Nx, x0, t_final, dt)
    _, x_alg4 = simulate_linear(pl.A - pl.B @ a4.Kx + pl.D @ a4.Nx, x0, t_final, dt)
    Kstar = solve_gare(pl.A, pl.B, f16.K_ALG4 * pl.C.T @ pl.C, pl.R, pl.D, pl.gamma).K
    O = observability_matrix(pl.A, pl.C)[: a4.K.shape[1]]
    err = np.array([np.linalg.norm(h.F @ O - Kstar, 2) for h in a4.history])
    C = pl.C
    return F16Run(t=readonly(t), y_open=readonly(x_open @ C.T), y_nash=readonly(x_nash @ C.T),
                  y_alg4=readonly(x_alg4 @ C.T), nash=dn, alg1=a1, alg2=a2, alg3=a3, alg4=a4,
                  alg4_error=readonly(err))
