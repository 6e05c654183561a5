"""Model-based H-infinity static OPFB designs: Theorem 5, Nash gains, Algorithms 1-2.

* :func:`suboptimal` -- Theorem 5: ``K = R^-1 (B'P + L) C+`` (4.9) with P from (4.10).
* :func:`nash` -- the Nash OPFB gains ``K = R^-1 B'P C+``, ``N = gamma^-2 D'P C+``
  (4.30)-(4.31) with P the stabilizing PSD solution of the GARE (4.14).
* :func:`alg1` -- Algorithm 1, Kleinman iteration with a disturbance gain (4.33)-(4.35).
* :func:`alg2` -- Algorithm 2, modified Kleinman iteration on the control gain only (4.36)-(4.37).

Index convention (see docs/seed-notes.md, H1): the seed writes the
closed loop of step k as ``A_k = A - B F_k (+ 1/2 D N_k)`` while ``F_k`` is
computed *from* ``P_k``; a Lyapunov iteration needs the previous iterate, so
``A_k = A - B F_{k-1} (+ 1/2 D N_{k-1})``, which matches the cost term
``F_{k-1}' R F_{k-1}`` of the same equations.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike

from uavgames.core.arrays import readonly
from uavgames.errors import ConvergenceError, LyapunovError, NotStabilizingError, ParameterError, RiccatiError
from uavgames.hinf.certificate import certify
from uavgames.hinf.gamma_star import gamma_star_gare
from uavgames.hinf.plant import HinfPlant
from uavgames.hinf.result import HinfDesign, IterationRecord
from uavgames.linalg import (
    as_matrix,
    gare_residual,
    is_psd,
    policy_iteration,
    solve_gare,
    solve_gare_hamiltonian,
    solve_lyapunov,
)

__all__ = ["nash", "suboptimal", "alg1", "alg2", "initial_gain", "solve_gare_checked", "ALG1_VARIANTS"]

#: Algorithm 1 variants: the seed's (4.33) with 1/2 D N and no -gamma^2 N'N term, and the
#: standard Newton/Kleinman game iteration with D N and -gamma^2 N'N.
ALG1_VARIANTS = ("seed", "newton")


def _gamma_message(plant: HinfPlant, Q=None) -> str:
    try:
        _, hi = gamma_star_gare(plant.A, plant.B, plant.Q if Q is None else Q, plant.R, plant.D, rtol=1e-6)
    except RiccatiError:
        return ""
    if plant.gamma <= hi:
        return (f" gamma = {plant.gamma:.6g} is at or below the critical attenuation level gamma* = {hi:.6g} "
                f"(the smallest gamma with a stabilizing PSD solution of the GARE 4.14); pass gamma > {hi:.6g}.")
    return ""


def solve_gare_checked(plant: HinfPlant, Q=None):
    """:func:`~uavgames.linalg.solve_gare` for the plant (``Q`` replaces ``plant.Q``); a
    ``RiccatiError`` names gamma* when ``gamma`` is at or below it."""
    Q = plant.Q if Q is None else Q
    try:
        return solve_gare(plant.A, plant.B, Q, plant.R, plant.D, plant.gamma)
    except RiccatiError as exc:
        raise RiccatiError(f"{exc}{_gamma_message(plant, Q)}") from None


def initial_gain(plant: HinfPlant) -> np.ndarray:
    """A stabilizing state-feedback gain for model-based methods without F0.

    ``F0 = plant.F0`` if given, else the LQR gain of the CARE with weights ``(I, R)``
    (``(A, B)`` stabilizable and ``(A, I)`` observable, so ``A - B F0`` is Hurwitz).
    """
    if plant.F0 is not None:
        return np.array(plant.F0)
    return np.array(solve_gare(plant.A, plant.B, np.eye(plant.n), plant.R).K)


def _design(plant: HinfPlant, method: str, F, P, history, iterations, converged, extras, *, Q=None,
            L=None) -> HinfDesign:
    """Assemble the OPFB result: K = F C+ (4.30), N = gamma^-2 D'P C+ (4.31), certificate."""
    G = plant.D.T @ P / plant.gamma**2
    K = F @ plant.Cplus
    N = G @ plant.Cplus
    Kx = K @ plant.C
    Nx = N @ plant.C
    cert = certify(plant, Kx, Nx, P, Q=Q)
    return HinfDesign(method=method, K=readonly(K), N=readonly(N), F=readonly(F), G=readonly(G), P=readonly(P),
                      Kx=readonly(Kx), Nx=readonly(Nx), iterations=int(iterations), converged=bool(converged),
                      history=tuple(history), certificate=cert, feedback="y",
                      extras=MappingProxyType(dict(extras)))


def _record(plant: HinfPlant, k: int, F, P, step: float, **extra) -> IterationRecord:
    G = plant.D.T @ P / plant.gamma**2
    return IterationRecord(k=k, F=readonly(F), K=readonly(F @ plant.Cplus), N=readonly(G @ plant.Cplus),
                           cost=float(np.trace(P @ plant.X0)), step=float(step),
                           extra=MappingProxyType({k_: float(v) for k_, v in extra.items()}))


def nash(plant: HinfPlant) -> HinfDesign:
    """Nash OPFB gains (4.30)-(4.31) from the stabilizing PSD solution of the GARE (4.14).

    ``P`` comes from :func:`uavgames.linalg.solve_gare` (SciPy, verified); the
    independent Hamiltonian solver is run too and their relative difference is
    stored in ``extras["hamiltonian_difference"]``.

    Raises
    ------
    RiccatiError
        ``gamma <= gamma*`` (no stabilizing PSD GARE solution); the message gives gamma*.
    """
    sol = solve_gare_checked(plant)
    P = np.array(sol.P)
    ham = solve_gare_hamiltonian(plant.A, plant.B, plant.Q, plant.R, plant.D, plant.gamma)
    diff = float(np.linalg.norm(ham.P - P) / np.linalg.norm(P))
    F = np.array(sol.K)
    rec = _record(plant, 0, F, P, float("inf"), gare_residual=sol.residual)
    return _design(plant, "nash", F, P, [rec], 1, True,
                   {"gare_residual": sol.residual, "hamiltonian_difference": diff})


def suboptimal(plant: HinfPlant, L: ArrayLike | None = None) -> HinfDesign:
    """Theorem 5: ``K = R^-1 (B'P + L) C+`` (4.9) with P the stabilizing solution of (4.10).

    (4.10) is the GARE with ``Q`` replaced by ``Q + L' R^-1 L``.  ``L = None``
    uses ``plant.L`` or zero (then P is the GARE solution and K the Nash gain).
    Theorem 5 needs ``K C = R^-1 (B'P + L)`` exactly (otherwise ``u = -K y`` is not
    the gain of (4.9)); the relative error of that identity is
    ``extras["theorem5_residual"]`` -- the seed's Remark 8 warning that with
    ``L = 0`` "there may not be a stabilizing solution" is this residual being nonzero.

    Raises
    ------
    RiccatiError
        (4.10) has no stabilizing PSD solution (gamma too small for this L).
    """
    L_ = plant.L if L is None else as_matrix("L", L, (plant.m, plant.n))
    L_ = np.zeros((plant.m, plant.n)) if L_ is None else np.array(L_)
    QL = plant.Q + L_.T @ np.linalg.solve(plant.R, L_)
    QL = 0.5 * (QL + QL.T)
    sol = solve_gare_checked(plant, QL)
    P = np.array(sol.P)
    Fe = np.linalg.solve(plant.R, plant.B.T @ P + L_)  # R^-1 (B'P + L), the state gain of (4.9)
    K = Fe @ plant.Cplus
    res5 = float(np.linalg.norm(K @ plant.C - Fe) / max(np.linalg.norm(Fe), np.finfo(float).tiny))
    rec = _record(plant, 0, Fe, P, float("inf"), gare_residual=sol.residual)
    # certified with the plant's Q: with K = R^-1 (B'P + L), the closed-loop form of (4.10) is (4.26) with Q,
    # not with Q + L'R^-1 L (the latter overstated the certificate's residual and cost)
    return _design(plant, "suboptimal", Fe, P, [rec], 1, True,
                   {"gare_residual": sol.residual, "theorem5_residual": res5,
                    "L_norm": float(np.linalg.norm(L_))})


def _iterate(plant: HinfPlant, F0, step_fn, who: str, tol: float, max_iter: int):
    """Algorithms 1-2 on :func:`~uavgames.linalg.policy_iteration`: the gains of iterate k are
    ``(F_{k-1}, P_{k-1})`` (``P_0 = None``), ``step_fn`` gives its ``(A_k, Q_k)``."""
    F0 = as_matrix("F0", F0, (plant.m, plant.n))

    def closed_loop(gains):
        return step_fn(*gains)[0]

    def evaluate(k, gains):
        Ak, Qk = step_fn(*gains)
        try:
            return solve_lyapunov(Ak, 0.5 * (Qk + Qk.T)), None
        except LyapunovError as exc:
            hint = _gamma_message(plant)
            if hint:
                raise RiccatiError(f"{who}: the iterates diverge (the Lyapunov equation of iterate {k} failed)."
                                   + hint) from None
            raise ConvergenceError(f"{who}: the Lyapunov equation of iterate {k} failed: {exc}") from None

    def improve(k, P, info, gains):
        return np.linalg.solve(plant.R, plant.B.T @ P), P

    def unstable(k, alpha):
        if k == 1:
            return NotStabilizingError(
                f"{who}: the initial gain F0 does not stabilize the plant: A - B F0 has an eigenvalue with real part "
                f"{alpha:.6g} >= 0. Pass a stabilizing F0 (m x n), e.g. an LQR gain, or omit F0 so that the "
                "model-based method computes one."
            )
        return RiccatiError(
            f"{who}: iterate {k} lost closed-loop stability (spectral abscissa of A_k = {alpha:.6g})."
            + (_gamma_message(plant) or " Start from a better F0 (e.g. the LQR gain).")
        )

    # The seed stops on ||F_k - F_(k-1)|| alone; that stops at k = 1 when F0 is already the CARE gain
    # (N_0 = 0 makes the first step a plain Kleinman step).  Also require P to settle (seed-notes, H3).
    run = policy_iteration(
        evaluate, improve, (F0, None), tol=tol, max_iter=max_iter, who=who, start=1, gain_of=lambda g: g[0],
        closed_loop=closed_loop, on_unstable=unstable, check_last=False, step_label="||F_k - F_(k-1)||_F",
        advice=lambda: "increase max_iter or gamma, or start from a better F0." + _gamma_message(plant),
    )
    history = [_record(plant, s.k, s.gains[0], s.P, s.gain_step, P_step=s.P_step) for s in run.steps]
    F, P = run.gains
    res = gare_residual(plant.A, plant.B, plant.Q, plant.R, P, plant.D, plant.gamma)
    if not res <= 1e-9 or not is_psd(P, 1e-9):
        wmin = float(np.linalg.eigvalsh(P)[0])
        raise RiccatiError(
            f"{who}: converged to a P that is not the stabilizing PSD GARE solution (GARE residual {res:.3g}, "
            f"smallest eigenvalue {wmin:.3g})." + _gamma_message(plant)
        )
    return F, P, history, res


def alg1(plant: HinfPlant, F0: ArrayLike | None = None, *, variant: str = "seed", tol: float = 1e-12,
         max_iter: int = 200) -> HinfDesign:
    """Algorithm 1 (4.33)-(4.35): Kleinman iteration with a disturbance gain.

    From ``F_0`` (``A - B F_0`` Hurwitz) and ``N_0 = 0``, for ``k = 1, 2, ...``
    solve for ``P_k`` the Lyapunov equation

    * ``variant="seed"`` (4.33): ``P_k A_k + A_k' P_k + F_{k-1}' R F_{k-1} + Q = 0`` with
      ``A_k = A - B F_{k-1} + 1/2 D N_{k-1}``;
    * ``variant="newton"`` (the standard game Kleinman/Newton step):
      ``A_k = A - B F_{k-1} + D N_{k-1}`` and the extra term ``- gamma^2 N_{k-1}' N_{k-1}``;

    then ``F_k = R^-1 B' P_k`` (4.34), ``N_k = gamma^-2 D' P_k`` (4.35), until
    ``||F_k - F_{k-1}||_F <= tol max(1, ||F_k||_F)`` and the same for ``P_k`` (the seed checks
    F only, which stops at k = 1 when F0 is the CARE gain); ``K = F_k C+``, ``N_o = N_k C+``.
    Both variants have the GARE (4.14) as fixed point (the 1/2 is what makes the
    seed's variant right; see docs/seed-notes.md, H2).

    Raises
    ------
    NotStabilizingError
        ``A - B F0`` not Hurwitz.
    RiccatiError
        An iterate loses stability or the limit is not the stabilizing PSD GARE solution
        (``gamma <= gamma*``).
    ConvergenceError
        Not converged within ``max_iter``.
    """
    if variant not in ALG1_VARIANTS:
        raise ParameterError(f"alg1: variant must be one of {ALG1_VARIANTS}, got {variant!r}")
    A, B, D, Q, R, g = plant.A, plant.B, plant.D, plant.Q, plant.R, plant.gamma
    half = 0.5 if variant == "seed" else 1.0

    def step(F, P_prev):
        N = np.zeros((plant.p, plant.n)) if P_prev is None else D.T @ P_prev / g**2
        Ak = A - B @ F + half * (D @ N)
        Qk = Q + F.T @ R @ F
        if variant == "newton":
            Qk = Qk - g**2 * (N.T @ N)
        return Ak, Qk

    F0_ = initial_gain(plant) if F0 is None else F0
    F, P, hist, res = _iterate(plant, F0_, step, f"alg1 ({variant})", tol, max_iter)
    return _design(plant, "alg1", F, P, hist, len(hist), True, {"variant": variant, "gare_residual": res})


def alg2(plant: HinfPlant, F0: ArrayLike | None = None, *, tol: float = 1e-12, max_iter: int = 200) -> HinfDesign:
    """Algorithm 2 (4.36)-(4.37): modified Kleinman iteration that updates only the control gain.

    From ``F_0`` and ``P_0 = 0``: solve
    ``P_k A_k + A_k' P_k + F_{k-1}' R F_{k-1} + Q + gamma^-2 P_{k-1} D D' P_{k-1} = 0`` with
    ``A_k = A - B F_{k-1}``, then ``F_k = R^-1 B' P_k``.  Its fixed point is the GARE (4.14).

    Raises
    ------
    Same as :func:`alg1`.
    """
    A, B, D, Q, R, g = plant.A, plant.B, plant.D, plant.Q, plant.R, plant.gamma

    def step(F, P_prev):
        Qk = Q + F.T @ R @ F
        if P_prev is not None:
            Qk = Qk + (P_prev @ D) @ (D.T @ P_prev) / g**2
        return A - B @ F, Qk

    F0_ = initial_gain(plant) if F0 is None else F0
    F, P, hist, res = _iterate(plant, F0_, step, "alg2", tol, max_iter)
    return _design(plant, "alg2", F, P, hist, len(hist), True, {"gare_residual": res})
