"""Result objects shared by every H-infinity design."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from uavgames.core.jsonio import to_jsonable
from uavgames.hinf.certificate import Certificate

__all__ = ["IterationRecord", "HinfDesign"]

FloatArray = NDArray[np.float64]




@dataclass(frozen=True, eq=False)
class IterationRecord:
    """One iteration of a design.

    Attributes
    ----------
    k : int
        Iteration index as in the seed (the policy ``F_k`` was evaluated, ``P_k`` is its value).
    F : ndarray (m, n)
        State-feedback gain after the update (``F_{k}`` of 4.34/4.37, ``F_{k+1}`` of 4.40).
    K : ndarray (m, q)
        ``F C+`` (the OPFB gain the iterate would give, 4.30); for Algorithm 4 ``F~`` (m x nu q).
    N : ndarray (p, q)
        OPFB disturbance gain ``G C+`` (4.31) of the iterate.
    cost : float
        ``J_k = tr(P_k X0)``.
    step : float
        ``||F_new - F_old||_F`` (``inf`` for the first iterate).
    extra : mapping
        Method-specific diagnostics (e.g. least-squares residual and condition number).
    """

    k: int
    F: FloatArray
    K: FloatArray
    N: FloatArray
    cost: float
    step: float
    extra: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))

    def to_dict(self) -> dict:
        return to_jsonable({"k": self.k, "F": self.F, "K": self.K, "N": self.N, "cost": self.cost,
                         "step": self.step, **dict(self.extra)})


@dataclass(frozen=True, eq=False)
class HinfDesign:
    """Result of any design in :mod:`uavgames.hinf`.

    Attributes
    ----------
    method : str
        ``nash``, ``suboptimal``, ``alg1``, ``alg2``, ``alg3`` or ``alg4``.
    K : ndarray
        Output-feedback gain: ``u = -K y`` (m x q) for all methods but ``alg4``, where
        ``u = -K Y`` with ``Y = [y; y'; ...]`` (m x nu q, the seed's ``F~``).
    N : ndarray
        Worst-case disturbance gain on the same signal (``d = N y`` or ``d = N Y``).
    F : ndarray (m, n)
        Equivalent state-feedback gain (``R^-1 B'P`` at convergence; ``F~ O`` for alg4).
    G : ndarray (p, n)
        Equivalent state disturbance gain (``gamma^-2 D'P`` at convergence).
    P : ndarray (n, n)
        Value matrix (GARE solution, last Lyapunov iterate, or learned).
    Kx, Nx : ndarray
        Gains actually applied on the state in the certificate (``K C``, ``N C`` or ``F~ O``, ``G~ O``).
    iterations : int
    converged : bool
    history : tuple of IterationRecord
    certificate : Certificate
    feedback : str
        ``"y"`` or ``"Y"`` (what K multiplies).
    extras : mapping
        Method-specific results (variant, data groups used, Theorem 5 residual, ...).
    """

    method: str
    K: FloatArray
    N: FloatArray
    F: FloatArray
    G: FloatArray
    P: FloatArray
    Kx: FloatArray
    Nx: FloatArray
    iterations: int
    converged: bool
    history: tuple[IterationRecord, ...]
    certificate: Certificate
    feedback: str = "y"
    extras: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def to_dict(self) -> dict:
        """The JSON object of ``uavgames hinf design --json``."""
        return to_jsonable({
            "method": self.method,
            "K": self.K,
            "N": self.N,
            "P": self.P,
            "F": self.F,
            "G": self.G,
            "feedback": self.feedback,
            "iterations": self.iterations,
            "converged": self.converged,
            "history": [h.to_dict() for h in self.history],
            "certificate": self.certificate.to_dict(),
            "extras": dict(self.extras),
        })
