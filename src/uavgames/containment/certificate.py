"""Certificates of a containment design computed on the whole follower group (no equal-gain
assumption), and the local checks of Theorems 10-11.

The closed loop of all followers (5.11) with ``u_i = s c_i K_i xi_i`` (``s = +1`` the sign
that stabilizes, ``s = -1`` the print of (5.13)) and ``xi = -(H (x) C) delta``:

    delta' = [I (x) A  -  s blkdiag(c_i B K_i) (H (x) C)] delta + (I (x) D) w.

Its eigenvalues and its L2 gain from ``w`` to ``xi / ||C'C||^1/2`` (the left side of (5.12)) are
computed directly (python-control / slycot ``ab13dd``, cross-checked by Hamiltonian bisection).
The seed's Lemma 4 decouples the followers through ``T H T^-1 = Lambda``; that needs equal gains
and a diagonalisable ``H``, neither of which the shipped scenario has.

``worst_case``: the seed's simulation closes ``w_i = -N_i xi_i`` on the well-informed followers
(``form="game"``: the local game's ``w_i = gamma^-2 D'P_i delta_i`` (5.21)); the L2 gain is then
taken from all remaining disturbance inputs (an external ``w`` added on every follower).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavgames.containment.game import ContainmentDesign
from uavgames.hinf.certificate import l2_gain, l2_gain_hamiltonian, performance_output
from uavgames.linalg.riccati import solve_gare

__all__ = ["GlobalLoop", "global_loop", "cost_output", "worst_case_gains", "WORST_CASE_FORMS", "LocalCheck", "local_checks", "theorem10_gap"]

FloatArray = NDArray[np.float64]

#: forms of the worst-case disturbance on the well-informed followers (:func:`worst_case_gains`)
WORST_CASE_FORMS = ("seed", "game")


@dataclass(frozen=True, eq=False)
class GlobalLoop:
    A_cl: FloatArray
    B_w: FloatArray
    C_xi: FloatArray  #: ``-(H (x) C) / ||C'C||^1/2``
    eigenvalues: NDArray[np.complex128]
    l2_gain: float  #: ``w -> xi / ||C'C||^1/2``; inf when not Hurwitz
    l2_gain_check: float  #: Hamiltonian bisection (independent of slycot); NaN when not run
    C_cost: FloatArray  #: every follower's cost output (5.17), ``|z_i|^2 = d_i'Q_i d_i + u_i'R_i u_i / (c_i lambda_i)``
    l2_gain_cost: float  #: ``w -> z`` of all followers together (each local game bounds its own by gamma)

    @property
    def max_real_eig(self) -> float:
        return float(np.max(self.eigenvalues.real))

    @property
    def hurwitz(self) -> bool:
        return self.max_real_eig < 0


def _gain_blocks(d: ContainmentDesign) -> FloatArray:
    p = d.plant
    N, n, q = d.graph.n_followers, p.n, p.q
    blk = np.zeros((N * n, N * q))
    for f in d.followers:
        blk[f.index * n:(f.index + 1) * n, f.index * q:(f.index + 1) * q] = f.c * p.B @ f.K
    return blk


def worst_case_gains(d: ContainmentDesign, form: str) -> tuple[FloatArray, FloatArray]:
    """The worst-case disturbance on the well-informed followers as ``w = -S xi + G_x delta``.

    ``seed``: ``w_i = -N_i xi_i`` (section 5.4, Theorem 11's ``w = -N xi``): returns ``S`` = blkdiag of
    ``N_i`` (zero blocks elsewhere) and ``G_x = 0``.  ``game``: the local game's own worst case (5.21)
    ``w_i = gamma^-2 D'P_i delta_i`` with ``delta_i`` the follower's state minus its Lemma-3 target:
    ``S = 0``, ``G_x`` = blkdiag of ``gamma^-2 D'P_i``.  For a follower that listens to leaders only,
    ``xi_i = -lambda_i C delta_i``, so the seed's form is ``lambda_i`` times (5.21) (seed-notes C7).
    """
    if form not in WORST_CASE_FORMS:
        raise ValueError(f"worst-case form must be one of {WORST_CASE_FORMS}; got {form!r}")
    p, g = d.plant, d.graph
    N, n, q, pw = g.n_followers, p.n, p.q, p.D.shape[1]
    S, Gx = np.zeros((N * pw, N * q)), np.zeros((N * pw, N * n))
    for i in g.well_informed:
        f = d.followers[i]
        if form == "seed":
            S[i * pw:(i + 1) * pw, i * q:(i + 1) * q] = f.N
        else:
            Gx[i * pw:(i + 1) * pw, i * n:(i + 1) * n] = p.D.T @ f.P / d.gamma**2
    return S, Gx


#: up to this many states the L2 gain is cross-checked by Hamiltonian bisection (one 2n x 2n eigenvalue
#: problem per bisection step: 135 s at 600 states on 2 cores)
CHECK_MAX_STATES = 200


def global_loop(d: ContainmentDesign, *, sign: int = +1, worst_case: bool = False, form: str = "seed",
                check: bool | None = None) -> GlobalLoop:
    """Closed loop of all followers (module doc).  ``worst_case`` closes the worst-case disturbance of
    ``form`` on the well-informed followers (:func:`worst_case_gains`)."""
    p, g = d.plant, d.graph
    N = g.n_followers
    HC = np.kron(g.pinned_laplacian, p.C)  # xi = -HC delta
    A = np.kron(np.eye(N), p.A) - sign * _gain_blocks(d) @ HC
    Bw = np.kron(np.eye(N), p.D)
    if worst_case:
        S, Gx = worst_case_gains(d, form)
        A = A + Bw @ (S @ HC + Gx)  # w = -S xi + Gx delta, xi = -HC delta
    Cxi = -HC / np.sqrt(np.linalg.norm(p.C.T @ p.C, 2))
    eig = np.linalg.eigvals(A)
    Cz = cost_output(d)
    if check is None:
        check = A.shape[0] <= CHECK_MAX_STATES
    return GlobalLoop(A, Bw, Cxi, eig[np.argsort(-eig.real)], l2_gain(A, Bw, Cxi),
                      l2_gain_hamiltonian(A, Bw, Cxi) if check else float("nan"), Cz, l2_gain(A, Bw, Cz))


def cost_output(d: ContainmentDesign) -> FloatArray:
    """``z = C_z delta`` stacking every follower's ``[Q_i^1/2 delta_i; (R_i / (c_i lambda_i))^1/2 u_i]`` with
    ``u_i = c_i K_i xi_i`` and ``xi = -(H (x) C) delta``: the outputs the local games (5.17) weigh."""
    p, g = d.plant, d.graph
    N, n, m = g.n_followers, p.n, p.B.shape[1]
    HC = np.kron(g.pinned_laplacian, p.C)
    rows = []
    for f in d.followers:
        i = f.index
        Qh = performance_output(d.Q[i], np.eye(m), np.zeros((m, n)))[:-m]  # Q_i^1/2 (its nonzero rows)
        sel = np.zeros((Qh.shape[0], N * n))
        sel[:, i * n:(i + 1) * n] = Qh
        Rh = np.linalg.cholesky(d.R[i] / (f.c * f.lam)).T
        u_i = -f.c * f.K @ HC[i * p.q:(i + 1) * p.q]  # u_i as a function of delta
        rows += [sel, Rh @ u_i]
    return np.vstack(rows)


@dataclass(frozen=True)
class LocalCheck:
    """Follower ``i``'s loop (5.14) with ``c_i lambda_i``: what Theorem 11 claims about it."""

    index: int
    max_real_eig: float  #: of ``A - c_i lambda_i B K_i C``
    max_real_eig_worst_case: float  #: with ``w = gamma^-2 D'P_i delta`` (5.21)
    max_real_eig_worst_case_seed: float  #: with Theorem 11's ``w = -N_i xi_i = lambda_i gamma^-2 D'P_i delta`` (C7)
    l2_gain_cost: float  #: w -> z with ``||z||^2 = d'Q_i d + u'R_i u / (c_i lambda_i)`` (the cost (5.17)); <= gamma
    l2_gain_xi: float  #: w -> ``xi = -lambda_i C delta`` / ||C'C||^1/2 (the left side of (5.12))

    def to_dict(self) -> dict:
        return {"follower": self.index + 1, "max_real_eig": self.max_real_eig,
                "max_real_eig_worst_case": self.max_real_eig_worst_case,
                "max_real_eig_worst_case_seed": self.max_real_eig_worst_case_seed, "l2_gain_cost": self.l2_gain_cost,
                "l2_gain_xi": self.l2_gain_xi}


def local_checks(d: ContainmentDesign) -> list[LocalCheck]:
    p = d.plant
    out = []
    for f in d.followers:
        cl = f.c * f.lam
        Kx = cl * f.K @ p.C  # u = -Kx delta
        A_cl = p.A - p.B @ Kx
        A_wc = A_cl + p.D @ (p.D.T @ f.P) / d.gamma**2
        A_seed = A_cl + f.lam * p.D @ f.N @ p.C  # w = -N xi with xi = -lambda C delta
        Cz = performance_output(d.Q[f.index], d.R[f.index] / cl, Kx)
        Cxi = f.lam * p.C / np.sqrt(np.linalg.norm(p.C.T @ p.C, 2))
        out.append(LocalCheck(f.index, float(np.max(np.linalg.eigvals(A_cl).real)),
                              float(np.max(np.linalg.eigvals(A_wc).real)), float(np.max(np.linalg.eigvals(A_seed).real)),
                              l2_gain(A_cl, p.D, Cz),
                              l2_gain(A_cl, p.D, Cxi)))
    return out


def theorem10_gap(d: ContainmentDesign) -> float:
    """Theorem 10 checked: solve the graphical-game ARE (5.31) with ``F = A + gamma^-2 D D'P_i`` and
    ``Qtilde_i`` (5.41) independently (a CARE) and return ``max_i ||Ptilde_i - P_i|| / ||P_i||``."""
    p = d.plant
    gap = 0.0
    for f in d.followers:
        F = p.A + p.D @ p.D.T @ f.P / d.gamma**2
        Qt = 0.5 * (f.Q_tilde + f.Q_tilde.T)
        Pt = np.asarray(solve_gare(F, p.B, Qt, d.R[f.index] / (f.c * f.lam)).P)
        gap = max(gap, float(np.linalg.norm(Pt - f.P, 2) / np.linalg.norm(f.P, 2)))
    return gap
