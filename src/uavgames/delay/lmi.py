"""Theorem 4: the seed's LMI (2.57) as printed, and the corrected Lyapunov-Krasovskii LMI.

* :func:`lmi_seed` - (2.57) for a matrix ``J`` (never feasible);
* :func:`lmi_corrected`, :func:`lmi_corrected_tau_max` - the delay-dependent
  LMI for the distributed delay ``x' = A0 x + A1 int_{-tau}^0 x(t+s) ds``.

Solved by cvxpy + Clarabel (minimum trace P + S); every returned
``P, S`` is re-checked by eigenvalues.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike

from uavgames.delay._common import FloatArray, _as_real_scalar, _pair, validate_tau
from uavgames.errors import DelayError, ParameterError
from uavgames.linalg.checks import as_square

__all__ = ["lmi_seed", "lmi_corrected", "lmi_corrected_tau_max", "LmiResult"]


@dataclass(frozen=True)
class LmiResult:
    """Outcome of an LMI feasibility problem solved by cvxpy + Clarabel.

    ``feasible`` is True only if the solver reports optimal *and* the returned
    ``P, S`` pass an independent eigenvalue check of every constraint;
    ``status`` is cvxpy's status string (``'optimal'``, ``'infeasible'``, ...).
    """

    feasible: bool
    status: str
    form: str
    tau: float | None
    beta: float | None
    verified: bool
    min_margin: float | None
    note: str
    P: FloatArray | None = field(default=None, repr=False)
    S: FloatArray | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        return {"feasible": self.feasible, "status": self.status, "form": self.form, "tau": self.tau,
                "beta": self.beta, "verified": self.verified, "note": self.note}


def _solve_lmi(build, n: int) -> tuple[str, FloatArray | None, FloatArray | None]:
    P = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    cons = build(P, S)
    prob = cp.Problem(cp.Minimize(cp.trace(P) + cp.trace(S)), cons)
    try:
        with warnings.catch_warnings():
            # "Solution may be inaccurate": the status string says so, and the
            # returned P, S are re-checked by eigenvalues anyway.
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:  # pragma: no cover - solver breakdown
        return f"solver_error: {exc}", None, None
    Pv = None if P.value is None else np.array(P.value)
    Sv = None if S.value is None else np.array(S.value)
    return str(prob.status), Pv, Sv


def _sym(M):
    return 0.5 * (M + M.T)


def lmi_seed(J: ArrayLike, beta: float = 1.0) -> LmiResult:
    """Theorem 4's LMI (2.57) exactly as printed, solved with Clarabel.

    Find ``P = P' > 0``, ``S = S' > 0`` with ``P J + J' P < 0`` and
    ``[[beta S, P J], [J' P, -beta S]] < 0``.  Strict inequalities are posed
    as ``P >= I``, ``S >= I``, ``(.) <= -I`` (the conditions are homogeneous
    in ``(P, S)``, so this loses nothing).

    This LMI is infeasible for every ``J`` and every ``beta``: a negative
    definite block matrix has negative definite diagonal blocks, and
    ``beta S`` and ``-beta S`` cannot both be (for ``beta = 0`` both are 0).
    The solver status confirms it.
    """
    A = as_square("J", J)
    beta = _as_real_scalar("beta", beta)
    n = A.shape[0]
    I1, I2 = np.eye(n), np.eye(2 * n)

    def build(P, S):
        F1 = P @ A + A.T @ P
        F2 = cp.bmat([[beta * S, P @ A], [A.T @ P, -beta * S]])
        return [P >> I1, S >> I1, _sym(F1) << -I1, _sym(F2) << -I2]

    status, P, S = _solve_lmi(build, n)
    verified, margin = False, None
    if P is not None and S is not None:
        F2 = np.block([[beta * S, P @ A], [A.T @ P, -beta * S]])
        margin = float(min(np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(),
                           -np.linalg.eigvalsh(P @ A + A.T @ P).max(), -np.linalg.eigvalsh(0.5 * (F2 + F2.T)).max()))
        verified = margin > 0
    feasible = status in ("optimal", "optimal_inaccurate") and verified
    return LmiResult(
        feasible=bool(feasible), status=status, form="seed (2.57)", tau=None, beta=beta, verified=verified,
        min_margin=margin,
        note="never feasible: the diagonal blocks beta S and -beta S of (2.57) cannot both be negative definite",
        P=P, S=S,
    )


def lmi_corrected(A0: ArrayLike, A1: ArrayLike, tau: float) -> LmiResult:
    """Delay-dependent Lyapunov-Krasovskii LMI for ``x' = A0 x + A1 int_{-tau}^0 x(t+s) ds``.

    With ``V = x'Px + int_{-tau}^0 int_{t+s}^t x(l)' S x(l) dl ds`` one gets
    ``V' = x'(P A0 + A0'P + tau S) x + 2 x'P A1 w - int_{-tau}^0 x(t+s)'S x(t+s) ds``
    with ``w = int_{-tau}^0 x(t+s) ds``, and Jensen's inequality
    ``int x'Sx >= w'S w / tau`` gives ``V' <= [x; w]' F [x; w]`` with

    ``F = [[P A0 + A0'P + tau S, P A1], [A1'P, -S / tau]] < 0``,  ``P > 0``, ``S > 0``.

    Feasibility at ``tau`` proves asymptotic stability for every delay in
    ``[0, tau]`` (``F`` is monotone in ``tau`` by its Schur complement).
    ``tau = 0`` reduces to the Lyapunov LMI ``P A0 + A0'P < 0``.  For the
    seed's (2.52) pass ``A0 = J^c`` and ``A1 = beta J^c``.
    """
    A0m, A1m = _pair(A0, A1)
    tau = validate_tau(tau)
    n = A0m.shape[0]
    I1, I2 = np.eye(n), np.eye(2 * n)

    def build(P, S):
        cons = [P >> I1, S >> I1]
        if tau == 0.0:
            cons.append(_sym(P @ A0m + A0m.T @ P) << -I1)
        else:
            F = cp.bmat([[P @ A0m + A0m.T @ P + tau * S, P @ A1m], [A1m.T @ P, -S / tau]])
            cons.append(_sym(F) << -I2)
        return cons

    status, P, S = _solve_lmi(build, n)
    verified, margin = False, None
    if P is not None and S is not None:
        if tau == 0.0:
            F = P @ A0m + A0m.T @ P
        else:
            F = np.block([[P @ A0m + A0m.T @ P + tau * S, P @ A1m], [A1m.T @ P, -S / tau]])
        margin = float(min(np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(),
                           -np.linalg.eigvalsh(0.5 * (F + F.T)).max()))
        verified = margin > 0
    feasible = status in ("optimal", "optimal_inaccurate") and verified
    return LmiResult(
        feasible=bool(feasible), status=status, form="corrected (Jensen)", tau=tau, beta=None, verified=verified,
        min_margin=margin, note="feasible => asymptotically stable for every delay in [0, tau]", P=P, S=S,
    )


def lmi_corrected_tau_max(
    A0: ArrayLike, A1: ArrayLike, tau_hi: float, *, rtol: float = 1e-2, max_iter: int = 30
) -> float:
    """Largest ``tau`` in ``[0, tau_hi]`` at which :func:`lmi_corrected` is feasible (bisection).

    Returns 0.0 if it is infeasible already for a tiny delay (``1e-6 tau_hi``)
    and ``tau_hi`` if feasible there; else the feasible end of the last bracket, once it is narrower
    than ``rtol`` times its upper end or after ``max_iter`` halvings.  A lower bound on the
    distributed-delay margin.
    """
    A0m, A1m = _pair(A0, A1)
    tau_hi = validate_tau(tau_hi, "tau_hi")
    if tau_hi == 0.0:
        raise DelayError("tau_hi must be > 0; pass the upper end of the delay range to search.")
    if not 0.0 < rtol < 1.0:  # NaN too
        raise ParameterError(f"rtol must be in (0, 1), got {rtol!r}; it is the relative width of the last bracket.")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ParameterError(f"max_iter must be an integer >= 1, got {max_iter!r}.")
    if lmi_corrected(A0m, A1m, tau_hi).feasible:
        return tau_hi
    lo, hi = 1e-6 * tau_hi, tau_hi
    if not lmi_corrected(A0m, A1m, lo).feasible:
        return 0.0
    for _ in range(max_iter):
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi)
        if lmi_corrected(A0m, A1m, mid).feasible:
            lo = mid
        else:
            hi = mid
    return float(lo)
