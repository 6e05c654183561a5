"""Certificates computed by us for every H-infinity design.

For the applied policies ``u = -Kx x`` and the worst-case disturbance
``d = Nx x`` (for an OPFB design ``Kx = K C`` and ``Nx = N C``, i.e.
``u = -K y``, ``d = N y`` of (4.19)-(4.20)) the certificate reports

* the closed-loop eigenvalues with ``d = 0`` (``A - B Kx``) and with the
  worst-case disturbance (``A - B Kx + D Nx``);
* the L2 gain from an external ``d`` to ``z`` (``||z||^2 = x'Qx + u'Ru``, 4.2)
  of the loop closed by ``u = -Kx x``, i.e. the H-infinity norm of
  ``(A - B Kx, D, [Q^1/2; -R^1/2 Kx], 0)``, from python-control/slycot
  (:func:`l2_gain`); :func:`l2_gain_hamiltonian` is an independent bisection;
* the sufficient conditions ``B R^-1 B' >= c gamma^-2 D D'`` with ``c = 1``
  (Theorem 6) and ``c = 2`` (Corollary 1, Algorithms 1-2);
* Assumptions 3-5;
* the cost ``tr(P X0)`` (4.21) of the design's ``P`` and the cost of the
  policies actually applied, ``tr(P_cl X0)`` with ``P_cl`` the solution of
  the Lyapunov equation (4.22)/(4.26) for these gains.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

import control
from uavgames.core.arrays import readonly
from uavgames.core.jsonio import to_jsonable
from uavgames.errors import LyapunovError
from uavgames.hinf.plant import HinfPlant
from uavgames.linalg import as_matrix, is_detectable, is_stabilizable, solve_lyapunov

__all__ = [
    "Certificate",
    "certify",
    "l2_gain",
    "l2_gain_hamiltonian",
    "sufficient_condition_margin",
    "assumption4_holds",
    "assumption5_holds",
    "performance_output",
]

FloatArray = NDArray[np.float64]


def performance_output(Q: ArrayLike, R: ArrayLike, Kx: ArrayLike) -> FloatArray:
    """``Cz`` with ``||Cz x||^2 = x'Qx + u'Ru`` for ``u = -Kx x`` (4.2): ``[Q^1/2; -R^1/2 Kx]``."""
    Q = np.asarray(Q, float)
    R = np.asarray(R, float)
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    keep = w > 1e-14 * max(1.0, float(np.max(np.abs(w))) if w.size else 1.0)
    Qh = (np.sqrt(w[keep])[:, None] * V[:, keep].T) if np.any(keep) else np.zeros((0, Q.shape[0]))
    Rh = np.linalg.cholesky(0.5 * (R + R.T)).T  # Rh' Rh = R
    return np.vstack([Qh, -Rh @ np.asarray(Kx, float)])


def l2_gain(A: ArrayLike, Bw: ArrayLike, Cz: ArrayLike) -> float:
    """H-infinity norm of ``(A, Bw, Cz, 0)`` by python-control (slycot ``ab13dd``).

    Returns ``inf`` when ``A`` is not Hurwitz (the L2 gain is unbounded).
    """

    A = np.asarray(A, float)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    Bw = np.asarray(Bw, float)
    Cz = np.asarray(Cz, float)
    sys = control.ss(A, Bw, Cz, np.zeros((Cz.shape[0], Bw.shape[1])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gpeak, _ = control.linfnorm(sys, tol=1e-10)
    return float(gpeak)


def _has_imaginary_eig(A: FloatArray, Bw: FloatArray, Cz: FloatArray, g: float) -> bool:
    H = np.block([[A, (Bw @ Bw.T) / g**2], [-(Cz.T @ Cz), -A.T]])
    lam = np.linalg.eigvals(H)
    scale = max(1.0, float(np.linalg.norm(H, 2)))
    return bool(np.any(np.abs(lam.real) <= 1e-9 * scale))


def l2_gain_hamiltonian(A: ArrayLike, Bw: ArrayLike, Cz: ArrayLike, *, rtol: float = 1e-9) -> float:
    """Independent H-infinity norm of ``(A, Bw, Cz, 0)``: bisection on the Hamiltonian test.

    For Hurwitz ``A``, ``||G||_inf < g`` iff ``[[A, Bw Bw'/g^2], [-Cz'Cz, -A']]`` has
    no eigenvalue on the imaginary axis.  The lower bound starts from the largest
    singular value of ``G(j w)`` on a frequency grid (always a true lower bound).
    Returns ``inf`` for non-Hurwitz ``A``.
    """
    A = np.asarray(A, float)
    Bw = np.asarray(Bw, float)
    Cz = np.asarray(Cz, float)
    lam = np.linalg.eigvals(A)
    if np.max(lam.real) >= 0:
        return float("inf")
    n = A.shape[0]
    wmax = max(10.0, 10 * float(np.max(np.abs(lam))))
    grid = np.concatenate([[0.0], np.logspace(-4, np.log10(wmax), 400), np.abs(lam.imag)])
    lo = 0.0
    for w in grid:
        G = Cz @ np.linalg.solve(1j * w * np.eye(n) - A, Bw)
        lo = max(lo, float(np.linalg.norm(G, 2)))
    if lo == 0.0:
        return 0.0
    hi = 2.0 * lo
    while _has_imaginary_eig(A, Bw, Cz, hi):
        hi *= 2.0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if _has_imaginary_eig(A, Bw, Cz, mid):
            lo = mid
        else:
            hi = mid
    return hi


def sufficient_condition_margin(B: ArrayLike, R: ArrayLike, D: ArrayLike, gamma: float, factor: float = 2.0) -> float:
    """Smallest eigenvalue of ``B R^-1 B' - factor gamma^-2 D D'``, relative to ``||B R^-1 B'||_2``.

    The sufficient condition of Theorem 6 (``factor = 1``) or Corollary 1 and
    Algorithms 1-2 (``factor = 2``) holds iff the margin is ``>= -1e-12``.
    """
    B = np.asarray(B, float)
    D = np.asarray(D, float)
    W = B @ np.linalg.solve(np.asarray(R, float), B.T)
    M = W - factor / gamma**2 * (D @ D.T)
    scale = max(float(np.linalg.norm(W, 2)), np.finfo(float).tiny)
    return float(np.linalg.eigvalsh(0.5 * (M + M.T))[0]) / scale


def assumption4_holds(A: ArrayLike, C: ArrayLike, tol: float = 1e-8) -> bool:
    """Assumption 4: the row space of C contains the right eigenvectors of the unstable modes of A."""
    A = np.asarray(A, float)
    C = np.asarray(C, float)
    lam, V = np.linalg.eig(A)
    proj = np.linalg.pinv(C) @ C
    for k in np.flatnonzero(lam.real >= -1e-12 * max(1.0, float(np.max(np.abs(lam))))):
        v = V[:, k]
        if np.linalg.norm(v - proj @ v) > tol * np.linalg.norm(v):
            return False
    return True


def assumption5_holds(C: ArrayLike) -> bool:
    """Assumption 5: the non-zero columns of C are linearly independent."""
    C = np.asarray(C, float)
    cols = C[:, np.linalg.norm(C, axis=0) > 0]
    if cols.shape[1] == 0:
        return False
    return int(np.linalg.matrix_rank(cols)) == cols.shape[1]


@dataclass(frozen=True, eq=False)
class Certificate:
    """What we computed about a design (never copied from the seed).

    Attributes
    ----------
    stable : bool
        ``A - B Kx`` Hurwitz (``d = 0``).
    stable_worst_case : bool
        ``A - B Kx + D Nx`` Hurwitz (worst-case disturbance ``d = Nx x``).
    max_real_eig, max_real_eig_worst_case : float
        Spectral abscissas of the two loops.
    eigenvalues, eigenvalues_worst_case : ndarray (complex)
        Sorted by real part.
    l2_gain : float
        L2 gain from d to z of the ``d = 0`` loop (python-control); ``inf`` if unstable.
    gamma : float
        The prescribed attenuation level.
    l2_gain_below_gamma : bool
        ``l2_gain < gamma`` (4.3).
    sufficient_condition : bool
        ``B R^-1 B' >= 2 gamma^-2 D D'`` (Corollary 1, Algorithms 1-2).
    sufficient_condition_theorem6 : bool
        ``B R^-1 B' >= gamma^-2 D D'`` (Theorem 6).
    assumption3, assumption4, assumption5 : bool
        ``(A, B)`` stabilizable and ``(A, C)`` detectable; unstable eigenvectors in the row space of C;
        non-zero columns of C independent.
    cost : float
        ``tr(P X0)`` with the design's P (4.21).
    cost_closed_loop : float
        ``tr(P_cl X0)`` where ``P_cl`` solves (4.22) for the applied ``Kx``, ``Nx`` (the game value of the
        policies actually used); ``inf`` when the worst-case loop is unstable.
    residual_4_26 : float
        Relative residual of (4.26) with the design's P and the applied gains (0 when the design's P is
        the value of the applied policies).
    P_min_eig : float
        Smallest eigenvalue of the design's P.
    """

    stable: bool
    stable_worst_case: bool
    max_real_eig: float
    max_real_eig_worst_case: float
    eigenvalues: NDArray[np.complex128]
    eigenvalues_worst_case: NDArray[np.complex128]
    l2_gain: float
    gamma: float
    l2_gain_below_gamma: bool
    sufficient_condition: bool
    sufficient_condition_theorem6: bool
    assumption3: bool
    assumption4: bool
    assumption5: bool
    cost: float
    cost_closed_loop: float
    residual_4_26: float
    P_min_eig: float

    def to_dict(self) -> dict:
        """The certificate as plain values; an infinite ``l2_gain`` (unstable loop) is ``None`` (JSON ``null``)."""
        return to_jsonable({
            "stable": bool(self.stable),
            "stable_worst_case": bool(self.stable_worst_case),
            "max_real_eig": self.max_real_eig,
            "max_real_eig_worst_case": self.max_real_eig_worst_case,
            "l2_gain": self.l2_gain,
            "gamma": self.gamma,
            "l2_gain_below_gamma": bool(self.l2_gain_below_gamma),
            "sufficient_condition": bool(self.sufficient_condition),
            "sufficient_condition_theorem6": bool(self.sufficient_condition_theorem6),
            "assumption3": bool(self.assumption3),
            "assumption4": bool(self.assumption4),
            "assumption5": bool(self.assumption5),
            "cost": self.cost,
            "cost_closed_loop": self.cost_closed_loop,
            "residual_4_26": self.residual_4_26,
            "P_min_eig": self.P_min_eig,
            "eigenvalues": self.eigenvalues,
            "eigenvalues_worst_case": self.eigenvalues_worst_case,
        })


def _sorted_eig(M: FloatArray) -> NDArray[np.complex128]:
    e = np.linalg.eigvals(M).astype(complex)
    return e[np.lexsort((e.imag, e.real))]


def certify(plant: HinfPlant, Kx: ArrayLike, Nx: ArrayLike, P: ArrayLike, Q: ArrayLike | None = None) -> Certificate:
    """Certificate of the policies ``u = -Kx x``, ``d = Nx x`` on ``plant``.

    Parameters
    ----------
    plant : HinfPlant
    Kx : array_like, shape (m, n)
        Applied control gain on the state (``K C`` for OPFB, ``F~ O`` for Algorithm 4).
    Nx : array_like, shape (p, n)
        Worst-case disturbance gain on the state (``N C`` for OPFB).
    P : array_like, shape (n, n)
        The design's value matrix (for ``tr(P X0)`` and the residual of 4.26).
    Q : array_like, optional
        State weight used by the design (``plant.Q`` by default; ``k C'C`` for Algorithm 4).
    """
    n, m, p = plant.n, plant.m, plant.p
    Kx = as_matrix("Kx", Kx, (m, n))
    Nx = as_matrix("Nx", Nx, (p, n))
    P = as_matrix("P", P, (n, n))
    Q = plant.Q if Q is None else as_matrix("Q", Q, (n, n))
    A0 = plant.A - plant.B @ Kx
    Aw = A0 + plant.D @ Nx
    e0 = _sorted_eig(A0)
    ew = _sorted_eig(Aw)
    a0 = float(np.max(e0.real))
    aw = float(np.max(ew.real))
    Cz = performance_output(Q, plant.R, Kx)
    gain = l2_gain(A0, plant.D, Cz)
    g = plant.gamma
    Qcl = Q + Kx.T @ plant.R @ Kx - g**2 * (Nx.T @ Nx)
    T = P @ Aw + Aw.T @ P + Qcl
    denom = 2 * np.linalg.norm(P @ Aw) + np.linalg.norm(Qcl)
    res426 = float(np.linalg.norm(T) / denom) if denom > 0 else float(np.linalg.norm(T))
    cost_cl = float("inf")
    if aw < 0:
        try:
            Pcl = solve_lyapunov(Aw, 0.5 * (Qcl + Qcl.T))
            cost_cl = float(np.trace(Pcl @ plant.X0))
        except LyapunovError:
            cost_cl = float("inf")
    a3 = bool(is_stabilizable(plant.A, plant.B) and is_detectable(plant.A, plant.C))
    return Certificate(
        stable=a0 < 0,
        stable_worst_case=aw < 0,
        max_real_eig=a0,
        max_real_eig_worst_case=aw,
        eigenvalues=readonly(e0, dtype=None),
        eigenvalues_worst_case=readonly(ew, dtype=None),
        l2_gain=gain,
        gamma=g,
        l2_gain_below_gamma=bool(gain < g),
        sufficient_condition=sufficient_condition_margin(plant.B, plant.R, plant.D, g, 2.0) >= -1e-12,
        sufficient_condition_theorem6=sufficient_condition_margin(plant.B, plant.R, plant.D, g, 1.0) >= -1e-12,
        assumption3=a3,
        assumption4=assumption4_holds(plant.A, plant.C),
        assumption5=assumption5_holds(plant.C),
        cost=float(np.trace(P @ plant.X0)),
        cost_closed_loop=cost_cl,
        residual_4_26=res426,
        P_min_eig=float(np.linalg.eigvalsh(0.5 * (P + P.T))[0]),
    )
