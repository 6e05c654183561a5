r"""Verified solvers of the (game) algebraic Riccati equation.

The game algebraic Riccati equation (GARE) of the zero-sum linear-quadratic
differential game with control ``u`` (minimiser) and disturbance ``w``
(maximiser), ``xdot = A x + B u + D w``, cost
``int x'Qx + u'Ru - gamma^2 w'w dt``, is

.. math::

    P A + A' P - P B R^{-1} B' P + \gamma^{-2} P D D' P + Q = 0,

with saddle-point policies ``u = -K x``, ``K = R^{-1} B' P`` and ``w = L x``,
``L = gamma^{-2} D' P``.  Writing ``S = B R^{-1} B' - gamma^{-2} D D'`` it is
the Riccati equation ``A'P + PA - P S P + Q = 0`` with an *indefinite*
quadratic term; ``D = None`` gives the ordinary CARE (``S = B R^{-1} B'``).

We want the *stabilizing* solution (``A - S P = A - B K + D L`` Hurwitz) that
is also positive semidefinite.  It exists exactly when ``gamma`` exceeds the
critical attenuation level ``gamma*`` (for stabilizable ``(A, B)`` and
detectable ``(Q, A)``).  Every solver here verifies its answer -- residual,
symmetry, ``P >= 0``, closed loop Hurwitz -- and raises
:class:`~uavgames.errors.RiccatiError` instead of returning a wrong ``P``.

Numerical note: :func:`scipy.linalg.solve_continuous_are` on the stacked
indefinite form does *not* reliably raise below ``gamma*``.  For the scalar
game ``A = B = D = Q = R = 1`` (``gamma* = 1``, Hamiltonian eigenvalues on
the imaginary axis for ``gamma < 1/sqrt(2)``) SciPy 1.17 returns the negative
definite stabilizing solution for ``1/sqrt(2) < gamma < 1``, returns a
meaningless ``|P| ~ 1e16`` (of either sign) at ``gamma = 1`` and for most
``gamma`` in ``[0.5, 1/sqrt(2)]``, and raises ``LinAlgError`` only
sporadically there (e.g. at ``gamma = 0.5, 0.569, 0.664``).  The checks
below turn every one of these into a ``RiccatiError``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import NotStabilizableError, ParameterError, RiccatiError, ShapeError
from uavgames.linalg.checks import (
    as_matrix,
    as_positive_scalar,
    as_square,
    is_psd,
    require_pd,
    require_psd,
    symmetrize,
)
from uavgames.linalg.observability import uncontrollable_modes, unobservable_modes

__all__ = [
    "RiccatiSolution",
    "solve_gare",
    "solve_gare_hamiltonian",
    "gare_residual",
    "hamiltonian_matrix",
    "require_stabilizable",
]

FloatArray = NDArray[np.float64]

#: Relative asymmetry of a raw solver output above which it is rejected.
_ASYM_RTOL = 1e-8
#: Relative tolerance of the PSD test of P: min eig(P) >= -_PSD_RTOL * max(1, ||P||_2).
_PSD_RTOL = 1e-9
#: Closed loop must satisfy max Re eig < -_HURWITZ_RTOL * max(1, ||A_cl||_2).
_HURWITZ_RTOL = 1e-12


@dataclass(frozen=True, eq=False)
class RiccatiSolution:
    """A verified stabilizing, positive semidefinite solution of the (G)ARE.

    All arrays are read-only copies.

    Attributes
    ----------
    P : ndarray, shape (n, n)
        Symmetric PSD solution of ``PA + A'P - PBR^-1B'P + gamma^-2 PDD'P + Q = 0``.
    K : ndarray, shape (m, n)
        Control gain ``K = R^-1 B' P`` (policy ``u = -K x``).
    L : ndarray, shape (q, n) or None
        Worst-case disturbance gain ``L = gamma^-2 D' P`` (``w = L x``); None for the CARE.
    A_cl : ndarray, shape (n, n)
        Closed-loop matrix ``A - B K + D L`` (``A - B K`` for the CARE); Hurwitz.
    eigenvalues : ndarray, shape (n,), complex
        Eigenvalues of ``A_cl``, sorted by real part.
    residual : float
        Relative residual, see :func:`gare_residual`.
    gamma : float or None
        Attenuation level (None for the CARE).
    method : str
        ``"scipy"``, ``"hamiltonian"`` or ``"kleinman"``.
    """

    P: FloatArray
    K: FloatArray
    L: FloatArray | None
    A_cl: FloatArray
    eigenvalues: NDArray[np.complex128]
    residual: float
    gamma: float | None
    method: str

    @property
    def is_game(self) -> bool:
        """True for a GARE solution (a disturbance player is present)."""
        return self.L is not None


@dataclass(frozen=True)
class RiccatiProblem:
    """Validated (G)ARE data (internal to :mod:`uavgames.linalg`; :func:`~uavgames.linalg.kleinman` uses it)."""

    A: FloatArray
    B: FloatArray
    Q: FloatArray
    R: FloatArray
    D: FloatArray | None
    gamma: float | None
    Rinv_Bt: FloatArray  # R^-1 B', shape (m, n)
    S: FloatArray  # B R^-1 B' - gamma^-2 D D'

    @property
    def game(self) -> bool:
        return self.D is not None

    def gains(self, P: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        K = self.Rinv_Bt @ P
        L = None if self.D is None else (self.D.T @ P) / self.gamma**2  # type: ignore[operator]
        return K, L


def require_stabilizable(A: ArrayLike, B: ArrayLike) -> None:
    """Raise :class:`NotStabilizableError` unless ``(A, B)`` is stabilizable.

    Uses the PBH test on every eigenvalue of ``A`` with ``Re lambda >= ~0``;
    the message names each uncontrollable mode and its left eigenvector.
    """
    modes = uncontrollable_modes(A, B)
    if modes:
        desc = "; ".join(m.describe("left eigenvector w =") for m in modes)
        raise NotStabilizableError(
            f"(A, B) is not stabilizable: the unstable/imaginary-axis mode(s) {desc} "
            "cannot be influenced by B (w' B = 0 for the left eigenvector w, PBH rank "
            "[A - lambda I, B] < n); add an actuator (column of B) with w' B != 0 or "
            "stabilise that mode otherwise."
        )


def prepare_problem(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    D: ArrayLike | None,
    gamma: float | None,
) -> RiccatiProblem:
    """Check the inputs of every (G)ARE solver (shapes, definiteness, stabilizability) once."""
    A_ = as_square("A", A)
    n = A_.shape[0]
    if n == 0:
        raise ShapeError("A is 0x0; pass a system with at least one state.")
    B_ = as_matrix("B", B, (n, None))
    m = B_.shape[1]
    if m == 0:
        raise ShapeError("B has no columns; pass at least one input.")
    Q_ = require_psd("Q", as_square("Q", Q, n))
    R_ = as_matrix("R", R)
    if R_.shape != (m, m):
        raise ShapeError(
            f"R must be {m}x{m} (one row/column per input, B is {n}x{m}) but is {R_.shape[0]}x{R_.shape[1]}."
        )
    R_ = require_pd("R", R_)
    if D is None:
        if gamma is not None:
            raise RiccatiError(
                "gamma was given without a disturbance matrix D; pass D (n x q) for the game "
                "Riccati equation, or drop gamma for the plain CARE."
            )
        D_ = None
        g = None
    else:
        D_ = as_matrix("D", D, (n, None))
        if D_.shape[1] == 0:
            raise ShapeError("D has no columns; pass D=None for the plain CARE.")
        if gamma is None:
            raise RiccatiError(
                "D was given without gamma; pass the attenuation level gamma > 0 (above the "
                "critical level gamma*) or D=None for the plain CARE."
            )
        g = as_positive_scalar("gamma", gamma)
        if g > 1e150:
            raise ParameterError(f"gamma = {g:.6g} is too large to square in floating point; for no attenuation "
                                 "demand at all drop D and gamma (the plain CARE), else pass a smaller gamma.")
    require_stabilizable(A_, B_)
    Rinv_Bt = np.linalg.solve(R_, B_.T)
    S = B_ @ Rinv_Bt
    if D_ is not None:
        S = S - (D_ @ D_.T) / g**2  # type: ignore[operator]
    S = symmetrize(S)
    return RiccatiProblem(A_, B_, Q_, R_, D_, g, Rinv_Bt, S)


def problem_residual(prob: RiccatiProblem, P: FloatArray) -> float:
    """:func:`gare_residual` of ``P`` for already validated data."""
    PA = P @ prob.A
    BP = prob.B.T @ P
    T3 = BP.T @ (prob.Rinv_Bt @ P)
    res = PA + PA.T - T3 + prob.Q
    denom = 2.0 * np.linalg.norm(PA) + np.linalg.norm(T3) + np.linalg.norm(prob.Q)
    if prob.D is not None:
        DP = prob.D.T @ P
        T4 = (DP.T @ DP) / prob.gamma**2  # type: ignore[operator]
        res = res + T4
        denom += np.linalg.norm(T4)
    num = float(np.linalg.norm(res))
    return num / denom if denom > 0 else num


def gare_residual(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    P: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
) -> float:
    """Relative residual of a candidate (G)ARE solution ``P``.

    .. math::

        \\frac{\\|PA + A'P - PBR^{-1}B'P + \\gamma^{-2}PDD'P + Q\\|_F}
             {\\|PA\\|_F + \\|A'P\\|_F + \\|PBR^{-1}B'P\\|_F + \\gamma^{-2}\\|PDD'P\\|_F + \\|Q\\|_F}

    (the absolute residual when the denominator is zero).

    Raises
    ------
    ShapeError, NotFiniteError, NotPositiveDefiniteError, NotStabilizableError
        As for :func:`solve_gare`.
    """
    prob = prepare_problem(A, B, Q, R, D, gamma)
    P_ = as_square("P", P, prob.A.shape[0])
    return problem_residual(prob, P_)


def _gamma_hint(prob: RiccatiProblem) -> str:
    if prob.game:
        return (
            f" gamma = {prob.gamma:.6g} may be below the critical attenuation level gamma* "
            "(no stabilizing positive semidefinite solution exists there); increase gamma."
        )
    modes = unobservable_modes(prob.A, prob.Q, only_unstable=True)
    imag = [m for m in modes if abs(m.eigenvalue.real) <= 1e-8 * max(1.0, abs(m.eigenvalue))]
    if imag:
        desc = "; ".join(m.describe("eigenvector") for m in imag)
        return (
            f" (Q, A) has unobservable mode(s) on the imaginary axis: {desc}; make Q weight "
            "that mode (e.g. add a small multiple of the identity to Q)."
        )
    return " Check that (Q, A) is detectable and that A, B, Q, R are well scaled."


def verify_solution(prob: RiccatiProblem, P_raw: FloatArray, method: str, rtol: float) -> RiccatiSolution:
    """Run every check on a raw solver output and build the solution object."""
    who = {"scipy": "solve_gare", "hamiltonian": "solve_gare_hamiltonian", "kleinman": "kleinman"}[method]
    eq = "game Riccati equation" if prob.game else "Riccati equation (CARE)"
    P_raw = np.asarray(np.real_if_close(P_raw), dtype=np.float64)
    if P_raw.shape != prob.A.shape or not np.all(np.isfinite(P_raw)):
        raise RiccatiError(f"{who}: the solver returned a non-finite P for the {eq}." + _gamma_hint(prob))
    nrm = float(np.linalg.norm(P_raw))
    asym = float(np.linalg.norm(P_raw - P_raw.T)) / max(nrm, np.finfo(float).tiny)
    if asym > _ASYM_RTOL:
        raise RiccatiError(
            f"{who}: the solver returned a non-symmetric P (||P - P'||/||P|| = {asym:.3g}) for the {eq}; "
            "the problem is badly conditioned." + _gamma_hint(prob)
        )
    P = symmetrize(P_raw)
    res = problem_residual(prob, P)
    if not res <= rtol:
        raise RiccatiError(
            f"{who}: the solution of the {eq} has relative residual {res:.3g} > rtol = {rtol:.3g}, "
            "so the solver's answer is wrong." + _gamma_hint(prob)
        )
    if not is_psd(P, _PSD_RTOL):
        w = np.linalg.eigvalsh(P)
        raise RiccatiError(
            f"{who}: the solution of the {eq} is not positive semidefinite "
            f"(smallest eigenvalue {w[0]:.6g}, largest {w[-1]:.6g})." + _gamma_hint(prob)
        )
    K, L = prob.gains(P)
    A_cl = prob.A - prob.S @ P
    eig = np.linalg.eigvals(A_cl)
    eig = eig[np.lexsort((eig.imag, eig.real))]
    alpha = float(np.max(eig.real))
    if not alpha < -_HURWITZ_RTOL * max(1.0, float(np.linalg.norm(A_cl, 2))):
        cl = "A - B K + D L" if prob.game else "A - B K"
        raise RiccatiError(
            f"{who}: the solution of the {eq} is not stabilizing: {cl} has an eigenvalue with "
            f"real part {alpha:.6g} >= 0." + _gamma_hint(prob)
        )
    return RiccatiSolution(
        P=readonly(P, dtype=None),
        K=readonly(K, dtype=None),
        L=None if L is None else readonly(L, dtype=None),
        A_cl=readonly(A_cl, dtype=None),
        eigenvalues=readonly(eig, dtype=None),
        residual=res,
        gamma=prob.gamma,
        method=method,
    )


def solve_gare(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
    *,
    rtol: float = 1e-9,
) -> RiccatiSolution:
    """Stabilizing PSD solution of the game ARE (or of the CARE when ``D is None``).

    Solves ``P A + A'P - P B R^-1 B' P + gamma^-2 P D D' P + Q = 0`` with
    :func:`scipy.linalg.solve_continuous_are` applied to the stacked form
    ``B_aug = [B, D]``, ``R_aug = blkdiag(R, -gamma^2 I_q)`` (so that
    ``B_aug R_aug^-1 B_aug' = B R^-1 B' - gamma^-2 D D'``), then verifies it.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Control input matrix; ``(A, B)`` must be stabilizable.
    Q : array_like, shape (n, n)
        Symmetric PSD state weight.
    R : array_like, shape (m, m)
        Symmetric positive definite control weight.
    D : array_like, shape (n, q), optional
        Disturbance input matrix.  None gives the plain CARE.
    gamma : float, optional
        Attenuation level ``gamma > 0``; required with ``D``, forbidden without.
    rtol : float, default 1e-9
        Bound on the relative residual (:func:`gare_residual`).

    Returns
    -------
    RiccatiSolution
        ``P``, ``K = R^-1 B'P``, ``L = gamma^-2 D'P`` (None for CARE), the
        closed loop ``A - BK + DL`` and its eigenvalues, and the residual.

    Raises
    ------
    ShapeError, NotFiniteError
        Malformed or non-finite inputs.
    NotPositiveDefiniteError
        ``R`` not SPD, ``Q`` not symmetric PSD, or ``gamma <= 0``.
    NotStabilizableError
        ``(A, B)`` has an uncontrollable unstable/imaginary-axis mode.
    RiccatiError
        No stabilizing PSD solution was found (e.g. ``gamma <= gamma*``), or
        SciPy failed, or its answer fails the residual/symmetry/PSD/Hurwitz checks.
    """
    prob = prepare_problem(A, B, Q, R, D, gamma)
    if prob.D is None:
        B_aug, R_aug = prob.B, prob.R
    else:
        q = prob.D.shape[1]
        B_aug = np.hstack([prob.B, prob.D])
        R_aug = sla.block_diag(prob.R, -(prob.gamma**2) * np.eye(q))  # type: ignore[operator]
    try:
        P = sla.solve_continuous_are(prob.A, B_aug, prob.Q, R_aug)
    except (np.linalg.LinAlgError, ValueError) as exc:
        why = str(exc).strip()
        if prob.D is not None and "singular" in why and "r" in why.split():
            hint = (f" gamma = {prob.gamma:.6g} is so large that the stacked weight blkdiag(R, -gamma^2 I) is "
                    "numerically singular: pass a smaller gamma, or drop D and gamma for the plain CARE (the "
                    "limit gamma -> inf).")
        else:
            hint = _gamma_hint(prob)
        raise RiccatiError(f"solve_gare: scipy.linalg.solve_continuous_are failed ({why})." + hint) from exc
    return verify_solution(prob, P, "scipy", rtol)


def hamiltonian_matrix(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
) -> FloatArray:
    """Hamiltonian matrix ``H = [[A, -S], [-Q, -A']]`` of the (G)ARE, shape (2n, 2n).

    ``S = B R^-1 B' - gamma^-2 D D'``.  ``P`` solves the GARE iff the columns
    of ``[I; P]`` span an ``H``-invariant subspace; the stabilizing ``P``
    corresponds to the stable one.  ``gamma > gamma*`` requires (among other
    things) that ``H`` has no imaginary-axis eigenvalues.
    """
    prob = prepare_problem(A, B, Q, R, D, gamma)
    return _hamiltonian(prob)


def _hamiltonian(prob: RiccatiProblem) -> FloatArray:
    return np.block([[prob.A, -prob.S], [-prob.Q, -prob.A.T]])


def solve_gare_hamiltonian(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
    *,
    rtol: float = 1e-9,
    imag_tol: float = 1e-9,
) -> RiccatiSolution:
    """Independent (G)ARE solver via the stable invariant subspace of the Hamiltonian.

    Computes the ordered real Schur form ``H = Z T Z'`` of
    ``H = [[A, -S], [-Q, -A']]`` with the ``n`` left-half-plane eigenvalues
    first (:func:`scipy.linalg.schur`, ``sort='lhp'``), partitions the first
    ``n`` Schur vectors as ``[U1; U2]`` and returns ``P = U2 U1^-1``, verified
    exactly like :func:`solve_gare`.  It shares no code with SciPy's ARE
    solver and serves as an oracle in tests and for ``gamma*`` bisection.

    Parameters
    ----------
    A, B, Q, R, D, gamma, rtol :
        As for :func:`solve_gare`.
    imag_tol : float, default 1e-9
        Eigenvalues of ``H`` with ``|Re| <= imag_tol * max(1, ||H||_2)`` count
        as imaginary-axis eigenvalues (no stabilizing solution).

    Returns
    -------
    RiccatiSolution
        With ``method == "hamiltonian"``.

    Raises
    ------
    Same as :func:`solve_gare`; a ``RiccatiError`` in particular when ``H``
    has imaginary-axis eigenvalues or ``U1`` is singular.
    """
    prob = prepare_problem(A, B, Q, R, D, gamma)
    n = prob.A.shape[0]
    H = _hamiltonian(prob)
    hnorm = max(1.0, float(np.linalg.norm(H, 2)))
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"solve_gare_hamiltonian: Schur decomposition failed ({exc})." + _gamma_hint(prob)) from exc
    eig_h = np.linalg.eigvals(T)
    n_imag = int(np.sum(np.abs(eig_h.real) <= imag_tol * hnorm))
    if n_imag or sdim != n:
        raise RiccatiError(
            f"solve_gare_hamiltonian: the Hamiltonian matrix has {n_imag} eigenvalue(s) on the imaginary "
            f"axis and {sdim} (not {n}) in the open left half plane, so no stabilizing solution exists."
            + _gamma_hint(prob)
        )
    U1 = Z[:n, :n]
    U2 = Z[n:, :n]
    s = np.linalg.svd(U1, compute_uv=False)
    if s[-1] <= 1e3 * np.finfo(float).eps * s[0]:
        raise RiccatiError(
            "solve_gare_hamiltonian: the stable invariant subspace of the Hamiltonian is not a graph "
            f"[I; P] (U1 is singular, cond = {s[0] / max(s[-1], np.finfo(float).tiny):.3g})." + _gamma_hint(prob)
        )
    P = np.linalg.solve(U1.T, U2.T).T
    return verify_solution(prob, P, "hamiltonian", rtol)
