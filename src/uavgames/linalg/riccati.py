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

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from uavgames.errors import (
    ConvergenceError,
    LyapunovError,
    NotStabilizableError,
    NotStabilizingError,
    RiccatiError,
    ShapeError,
)
from uavgames.linalg.checks import (
    as_matrix,
    as_positive_scalar,
    as_square,
    require_pd,
    require_psd,
    spectral_abscissa,
    symmetrize,
)
from uavgames.linalg.lyapunov import solve_lyapunov
from uavgames.linalg.observability import uncontrollable_modes, unobservable_modes

__all__ = [
    "RiccatiSolution",
    "KleinmanResult",
    "solve_gare",
    "solve_gare_hamiltonian",
    "kleinman",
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


def _frozen(X: NDArray) -> NDArray:
    X = np.array(X, copy=True)
    X.setflags(write=False)
    return X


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


@dataclass(frozen=True, eq=False)
class KleinmanResult:
    """Result of :func:`kleinman`.

    Attributes
    ----------
    P, K, L :
        Final iterate (verified like a :class:`RiccatiSolution`).
    solution : RiccatiSolution
        The verified final solution (``method == "kleinman"``).
    history : tuple of float
        ``history[k-1] = ||P_k - P_{k-1}||_F`` for ``k = 1..iterations-1``
        (``P_0`` is the cost of the initial gains).
    iterates : tuple of ndarray
        ``P_0, P_1, ...``: the solution of every Lyapunov equation.
    iterations : int
        Number of Lyapunov equations solved (``len(iterates)``).
    """

    P: FloatArray
    K: FloatArray
    L: FloatArray | None
    solution: RiccatiSolution
    history: tuple[float, ...]
    iterates: tuple[FloatArray, ...] = field(repr=False)
    iterations: int


@dataclass(frozen=True)
class _Problem:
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


def _prepare(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    D: ArrayLike | None,
    gamma: float | None,
) -> _Problem:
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
    require_stabilizable(A_, B_)
    Rinv_Bt = np.linalg.solve(R_, B_.T)
    S = B_ @ Rinv_Bt
    if D_ is not None:
        S = S - (D_ @ D_.T) / g**2  # type: ignore[operator]
    S = symmetrize(S)
    return _Problem(A_, B_, Q_, R_, D_, g, Rinv_Bt, S)


def _residual(prob: _Problem, P: FloatArray) -> float:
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
    prob = _prepare(A, B, Q, R, D, gamma)
    P_ = as_square("P", P, prob.A.shape[0])
    return _residual(prob, P_)


def _gamma_hint(prob: _Problem) -> str:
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


def _verify(prob: _Problem, P_raw: FloatArray, method: str, rtol: float) -> RiccatiSolution:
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
    res = _residual(prob, P)
    if not res <= rtol:
        raise RiccatiError(
            f"{who}: the solution of the {eq} has relative residual {res:.3g} > rtol = {rtol:.3g}, "
            "so the solver's answer is wrong." + _gamma_hint(prob)
        )
    w = np.linalg.eigvalsh(P)
    pscale = max(1.0, float(np.max(np.abs(w))))
    if w[0] < -_PSD_RTOL * pscale:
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
        P=_frozen(P),
        K=_frozen(K),
        L=None if L is None else _frozen(L),
        A_cl=_frozen(A_cl),
        eigenvalues=_frozen(eig),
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
    prob = _prepare(A, B, Q, R, D, gamma)
    if prob.D is None:
        B_aug, R_aug = prob.B, prob.R
    else:
        q = prob.D.shape[1]
        B_aug = np.hstack([prob.B, prob.D])
        R_aug = sla.block_diag(prob.R, -(prob.gamma**2) * np.eye(q))  # type: ignore[operator]
    try:
        P = sla.solve_continuous_are(prob.A, B_aug, prob.Q, R_aug)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(
            f"solve_gare: scipy.linalg.solve_continuous_are failed ({str(exc).strip()})." + _gamma_hint(prob)
        ) from exc
    return _verify(prob, P, "scipy", rtol)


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
    prob = _prepare(A, B, Q, R, D, gamma)
    return _hamiltonian(prob)


def _hamiltonian(prob: _Problem) -> FloatArray:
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
    prob = _prepare(A, B, Q, R, D, gamma)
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
    return _verify(prob, P, "hamiltonian", rtol)


def kleinman(
    A: ArrayLike,
    B: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    K0: ArrayLike,
    D: ArrayLike | None = None,
    gamma: float | None = None,
    tol: float = 1e-12,
    max_iter: int = 100,
    *,
    L0: ArrayLike | None = None,
    rtol: float = 1e-9,
) -> KleinmanResult:
    """Newton-Kleinman iteration for the CARE and the game ARE.

    Exactly what it does: set ``K_0 = K0`` and ``L_0 = L0`` (zeros when
    omitted; only with ``D``), and for ``k = 0, 1, ...``

    1. ``A_k = A - B K_k + D L_k`` (``A - B K_k`` for the CARE); require it Hurwitz;
    2. solve the Lyapunov equation (policy evaluation)
       ``A_k' P_k + P_k A_k + Q + K_k' R K_k - gamma^2 L_k' L_k = 0``
       with :func:`~uavgames.linalg.solve_lyapunov`;
    3. update both players simultaneously (policy improvement)
       ``K_{k+1} = R^-1 B' P_k``, ``L_{k+1} = gamma^-2 D' P_k``;
    4. stop when ``||P_k - P_{k-1}||_F <= tol * max(1, ||P_k||_F)`` or the
       relative GARE residual of ``P_k`` is ``<= tol``.

    Steps 1-3 are Newton's method on the Riccati operator
    ``Ric(P) = A'P + PA - P S P + Q`` (``S = BR^-1B' - gamma^-2 DD'``):
    ``P_k`` solves ``(A - S P_{k-1})' P + P (A - S P_{k-1}) + P_{k-1} S P_{k-1} + Q = 0``.
    For the CARE (``D is None``) this is Kleinman (1968): from any
    stabilizing ``K0`` every ``A_k`` is Hurwitz, ``P_0 >= P_1 >= ... >= P``
    and convergence is quadratic.  With a disturbance player (the
    simultaneous update used in Lanzon et al. 2008's setting / zero-sum game
    policy iteration) only local quadratic convergence holds; each ``A_k`` is
    therefore checked and loss of stability raises ``ConvergenceError``.  A
    good start is ``K0`` = the CARE gain and ``L0 = 0``.

    Parameters
    ----------
    A, B, Q, R, D, gamma :
        As for :func:`solve_gare`.
    K0 : array_like, shape (m, n)
        Initial control gain; ``A - B K0 + D L0`` must be Hurwitz.
    tol : float, default 1e-12
        Relative step (or residual) tolerance of the stopping rule.
    max_iter : int, default 100
        Maximum number of Lyapunov solves.
    L0 : array_like, shape (q, n), optional
        Initial disturbance gain (game only); zeros by default.
    rtol : float, default 1e-9
        Residual bound of the final verification (as in :func:`solve_gare`).

    Returns
    -------
    KleinmanResult
        Final ``P``, ``K``, ``L``, the verified ``solution``, the step norms
        ``history`` and the ``iterates``.

    Raises
    ------
    NotStabilizingError
        ``A - B K0 (+ D L0)`` is not Hurwitz.
    ConvergenceError
        Not converged within ``max_iter`` solves, or an iterate lost stability.
    RiccatiError
        The converged ``P`` fails the final checks (e.g. not PSD because
        ``gamma < gamma*``).
    ShapeError, NotFiniteError, NotPositiveDefiniteError, NotStabilizableError
        Invalid inputs, as for :func:`solve_gare`.
    """
    prob = _prepare(A, B, Q, R, D, gamma)
    n = prob.A.shape[0]
    m = prob.B.shape[1]
    if int(max_iter) < 1:
        raise ConvergenceError(f"max_iter must be >= 1, got {max_iter}; pass a positive iteration budget.")
    K = as_matrix("K0", K0, (m, n))
    if prob.D is None:
        if L0 is not None:
            raise ShapeError("L0 was given without D; pass D and gamma for the game, or drop L0.")
        L = None
    else:
        q = prob.D.shape[1]
        L = np.zeros((q, n)) if L0 is None else as_matrix("L0", L0, (q, n))

    def closed(Kk: FloatArray, Lk: FloatArray | None) -> FloatArray:
        Ak = prob.A - prob.B @ Kk
        if Lk is not None:
            Ak = Ak + prob.D @ Lk  # type: ignore[operator]
        return Ak

    Ak = closed(K, L)
    alpha = spectral_abscissa(Ak)
    if not alpha < 0:
        cl = "A - B K0 + D L0" if prob.game else "A - B K0"
        raise NotStabilizingError(
            f"kleinman: the initial gain does not stabilize the plant: {cl} has an eigenvalue with real "
            f"part {alpha:.6g} >= 0; pass a stabilizing K0 (e.g. from pole placement or from solve_gare "
            "with other weights)."
        )

    iterates: list[FloatArray] = []
    history: list[float] = []
    converged = False
    for k in range(int(max_iter)):
        Qk = prob.Q + K.T @ prob.R @ K
        if L is not None:
            Qk = Qk - prob.gamma**2 * (L.T @ L)  # type: ignore[operator]
        try:
            P = solve_lyapunov(Ak, symmetrize(Qk))
        except LyapunovError as exc:
            raise ConvergenceError(f"kleinman: the Lyapunov equation of iterate {k} failed: {exc}") from exc
        iterates.append(P)
        if k > 0:
            step = float(np.linalg.norm(P - iterates[-2]))
            history.append(step)
            if step <= tol * max(1.0, float(np.linalg.norm(P))) or _residual(prob, P) <= tol:
                converged = True
                break
        elif _residual(prob, P) <= tol:
            converged = True
            break
        K, L = prob.gains(P)
        Ak = closed(K, L)
        alpha = spectral_abscissa(Ak)
        if not alpha < 0:
            hint = (
                f" gamma = {prob.gamma:.6g} may be too close to or below gamma*: increase gamma or start "
                "from a better K0 (e.g. the CARE gain)."
                if prob.game
                else " This should not happen for the CARE; the problem is probably badly scaled."
            )
            raise ConvergenceError(
                f"kleinman: iterate {k + 1} lost closed-loop stability (spectral abscissa {alpha:.6g})." + hint
            )
    if not converged:
        last = history[-1] if history else float("nan")
        raise ConvergenceError(
            f"kleinman: not converged after {len(iterates)} iterations (last step ||P_k - P_(k-1)||_F = "
            f"{last:.3g}, tol = {tol:.3g}); increase max_iter, loosen tol or start closer to the solution."
        )
    sol = _verify(prob, iterates[-1], "kleinman", rtol)
    return KleinmanResult(
        P=sol.P,
        K=sol.K,
        L=sol.L,
        solution=sol,
        history=tuple(history),
        iterates=tuple(_frozen(X) for X in iterates),
        iterations=len(iterates),
    )
