"""Delay-stability analysis of the formation error dynamics (seed section 2.3, eqs. 2.45-2.57).

All functions are pure functions of matrices; nothing reads files or keeps state.

Models
------
* retarded (seed 2.48):    ``x'(t) = A0 x(t) + A1 x(t - tau)``,
  characteristic function ``Delta(s) = s I - A0 - A1 e^{-s tau}``;
* distributed (seed 2.52): ``x'(t) = A0 x(t) + A1 int_{-tau}^0 x(t + s) ds``,
  ``Delta(s) = s I - A0 - A1 (1 - e^{-s tau}) / s``.  The quotient has a
  removable singularity at ``s = 0`` (value ``tau``), so ``Delta(0) = -A0 - tau A1``
  and ``s = 0`` is a root only if ``det(A0 + tau A1) = 0``.

The seed's forms are ``A0 = J^c``, ``A1 = beta J^c`` (:func:`seed_delay_matrices`);
the physical per-link model is built by :func:`physical_delay_matrices`.

What is computed
----------------
* :func:`formation_matrix`, :func:`theorem2` - ``J^c`` of (2.46) and Theorem 2.
* :func:`sup_rho`, :func:`beta_max_delay_independent` - Theorem 3's frequency
  test.  With ``A0`` Hurwitz and ``A0 + A1`` Hurwitz, the retarded system is
  stable for every ``tau >= 0`` **if and only if**
  ``rho((j w I - A0)^-1 A1) < 1`` for all ``w > 0`` (Chen & Latchman 1995,
  "Frequency sweeping tests for stability independent of delay").  For
  ``A1 = beta J`` the radius tends to ``|beta|`` as ``w -> 0`` because
  ``(-J)^-1 J = -I``.
* :func:`rightmost_roots` / :func:`characteristic_roots` - exact roots: a
  Chebyshev collocation of the infinitesimal generator (Breda, Maset and
  Vermiglio, SIAM J. Sci. Comput. 27, 2005), Newton refinement on
  ``det Delta``, multiplicities by the argument principle.
* :func:`delay_margin` - smallest ``tau`` that puts a root on the imaginary
  axis, from the crossing condition, verified by the roots just below and
  above.
* :func:`lmi_seed`, :func:`lmi_corrected`, :func:`lmi_corrected_tau_max` -
  Theorem 4's LMI (2.57) as printed (never feasible) and the corrected
  Lyapunov-Krasovskii LMI for the distributed delay.

Conventions: roots are sorted by real part, descending (ties: larger
imaginary part first) and repeated according to multiplicity.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linear_sum_assignment, minimize_scalar
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from uavgames.analysis._spectral import cheb, clencurt, dphi1, phi1
from uavgames.control.backstepping import BacksteppingGains
from uavgames.errors import ConvergenceError, DelayError, GraphError, NotFiniteError, ShapeError
from uavgames.graphs.digraph import Digraph, is_m_matrix
from uavgames.linalg.checks import as_matrix, as_square, spectral_abscissa

__all__ = [
    "formation_matrix",
    "seed_delay_matrices",
    "physical_delay_matrices",
    "theorem2",
    "Theorem2Result",
    "sup_rho",
    "SupRhoResult",
    "beta_max_delay_independent",
    "BetaMaxResult",
    "characteristic_roots",
    "rightmost_roots",
    "RootsResult",
    "delay_margin",
    "DelayMarginResult",
    "lmi_seed",
    "lmi_corrected",
    "lmi_corrected_tau_max",
    "LmiResult",
    "characteristic_matrix",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_EPS = np.finfo(float).eps
#: Relative residual sigma_min(Delta(s)) / scale below which a refined candidate is accepted as a root.
_ACCEPT_RESIDUAL = 1e-9
#: Largest collocation matrix (rows) that characteristic_roots builds per block.
MAX_COLLOCATION_SIZE = 4000


# =============================================================================
# input checks
# =============================================================================
def _as_tau(tau: Any, name: str = "tau") -> float:
    try:
        arr = np.asarray(tau, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DelayError(f"{name} must be a number of seconds, got {tau!r}; pass a finite value >= 0.") from exc
    if arr.size != 1:
        raise ShapeError(f"{name} must be a scalar delay, got an array with shape {arr.shape}; pass one value.")
    t = float(arr.reshape(()))
    if math.isnan(t):
        raise DelayError(f"{name} is NaN; pass a finite delay >= 0 in seconds.")
    if math.isinf(t):
        raise DelayError(
            f"{name} is infinite; pass a finite delay >= 0 (use delay_margin to ask whether every delay is stable)."
        )
    if t < 0:
        raise DelayError(f"{name} = {t:g} s is negative; delays must be >= 0 (a negative delay would be a prediction).")
    return t


def _as_real_scalar(name: str, value: Any) -> float:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{name} must be a real number, got {value!r}.") from exc
    if arr.size != 1:
        raise ShapeError(f"{name} must be a scalar, got an array with shape {arr.shape}.")
    v = float(arr.reshape(()))
    if not math.isfinite(v):
        raise NotFiniteError(f"{name} must be finite, got {v}; pass a finite number.")
    return v


def _pair(A0: ArrayLike, A1: ArrayLike) -> tuple[FloatArray, FloatArray]:
    A0 = as_square("A0", A0)
    n = A0.shape[0]
    if n == 0:
        raise ShapeError("A0 is empty; pass an n x n system matrix with n >= 1.")
    A1m = as_matrix("A1", A1)
    if A1m.shape != (n, n):
        raise ShapeError(
            f"A1 must have the same shape as A0 ({n}x{n}) but has shape {A1m.shape[0]}x{A1m.shape[1]}; "
            "pass the delayed-state matrix of the same system."
        )
    return A0, A1m


def _check_gains(gains: Any) -> BacksteppingGains:
    if not isinstance(gains, BacksteppingGains):
        raise TypeError(
            f"gains must be a uavgames.control.backstepping.BacksteppingGains, got {type(gains).__name__}; "
            "build one with BacksteppingGains(K1=(...), K2=(...))."
        )
    return gains


def _graph_parts(graph_lg: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(L + G, adjacency A, diagonal d + g) from a Digraph or an L + G matrix."""
    if isinstance(graph_lg, Digraph):
        return graph_lg.lg, np.array(graph_lg.adjacency), graph_lg.in_degree + graph_lg.pinning
    LG = as_square("graph_lg", graph_lg)
    if LG.shape[0] == 0:
        raise GraphError("graph_lg is empty; pass L + G for N >= 1 followers.")
    off = LG - np.diag(np.diag(LG))
    scale = max(1.0, float(np.max(np.abs(LG))))
    if np.any(off > 1e-12 * scale):
        i, j = np.argwhere(off > 1e-12 * scale)[0]
        raise GraphError(
            f"graph_lg is not an L + G matrix: entry ({i + 1},{j + 1}) = {LG[i, j]:g} is positive, but the "
            "off-diagonal entries of L + G are -a_ij <= 0; pass L + G (or a Digraph)."
        )
    g = LG.sum(axis=1)
    if np.any(g < -1e-12 * scale):
        i = int(np.flatnonzero(g < -1e-12 * scale)[0])
        raise GraphError(
            f"graph_lg is not an L + G matrix: row {i + 1} sums to {g[i]:g} < 0, but the row sums of L + G are "
            "the pinning gains g_i >= 0; pass L + G (or a Digraph)."
        )
    return LG, np.maximum(-off, 0.0), np.diag(LG).copy()


# =============================================================================
# Theorem 2: J^c of (2.46)
# =============================================================================
def formation_matrix(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> FloatArray:
    """Closed-loop formation error matrix ``J^c`` of seed eq. (2.46).

    ``J^c = [[0, I_{3N}], [-(L+G) kron (K1 K2 + I), -(L+G) kron (K1 + K2)]]``
    for the state ``x^c = [e_p^c; e_v^c]`` (agent-major, axis-minor stacking
    of (2.36)).

    Parameters
    ----------
    graph_lg : Digraph or array_like, shape (N, N)
        The graph, or ``L + G`` itself.
    gains : BacksteppingGains
        Diagonal K1, K2 of (2.22).

    Returns
    -------
    ndarray, shape (6N, 6N)
    """
    gains = _check_gains(gains)
    LG, _, _ = _graph_parts(graph_lg)
    N = LG.shape[0]
    n = 3 * N
    J = np.zeros((2 * n, 2 * n))
    J[:n, n:] = np.eye(n)
    J[n:, :n] = -np.kron(LG, np.diag(gains.kp))
    J[n:, n:] = -np.kron(LG, np.diag(gains.kd))
    return J


def seed_delay_matrices(
    graph_lg: Digraph | ArrayLike, gains: BacksteppingGains, beta: float = 1.0
) -> tuple[FloatArray, FloatArray]:
    """``(A0, A1) = (J^c, beta J^c)`` of the seed's forms (2.48) and (2.52)."""
    beta = _as_real_scalar("beta", beta)
    J = formation_matrix(graph_lg, gains)
    return J, beta * J


def physical_delay_matrices(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> tuple[FloatArray, FloatArray]:
    """``(A0, A1)`` of the per-link delay model ``x' = A0 x + A1 x(t - tau)``.

    Each follower i uses its own position and velocity undelayed and
    receives neighbour j's position and velocity ``tau`` seconds late:

    ``e_pi(t) = sum_j a_ij (xi_j(t-tau) - Delta_j - xi_i(t) + Delta_i) + g_i (xi_0(t-tau) - xi_i(t) + Delta_i)``

    (and ``e_vi`` likewise with velocities), then the force of (2.43) gives
    ``V_i' = V_0' + (K1 + K2) e_vi + (I + K1 K2) e_pi`` (with ``F = F_d``).

    State: ``x = [delta; delta']`` with ``delta_i = xi_i - Delta_i - xi_0``
    (per-follower formation error, agent-major, axis-minor).  For a constant
    leader (the leader's reference is constant in error coordinates, so
    ``xi_0(t - tau) = xi_0``):

    ``A0 = [[0, I], [-(D+G) kron Kp, -(D+G) kron Kd]]``,
    ``A1 = [[0, 0], [A kron Kp, A kron Kd]]``,

    with ``Kp = I + K1 K2``, ``Kd = K1 + K2``, ``D`` the in-degrees, ``G`` the
    pinning gains and ``A`` the adjacency.  ``A0 + A1`` equals ``J^c`` (2.46):
    at ``tau = 0`` the model is the seed's (2.45).  Whether the leader's
    signal ``g_i xi_0`` is also delayed does not change ``A0, A1``: for a
    moving leader it adds the forcing ``g_i (xi_0(t - tau) - xi_0(t))``, a
    tracking lag of about ``V_0 tau``, not a change of stability.

    Parameters
    ----------
    graph_lg : Digraph or array_like, shape (N, N)
        The graph, or ``L + G`` (then ``A = -offdiag(L+G)`` and
        ``D + G = diag(L+G)``).
    gains : BacksteppingGains

    Returns
    -------
    (A0, A1) : ndarrays, shape (6N, 6N)
    """
    gains = _check_gains(gains)
    _, A, dg = _graph_parts(graph_lg)
    N = A.shape[0]
    n = 3 * N
    Kp = np.diag(gains.kp)
    Kd = np.diag(gains.kd)
    A0 = np.zeros((2 * n, 2 * n))
    A0[:n, n:] = np.eye(n)
    A0[n:, :n] = -np.kron(np.diag(dg), Kp)
    A0[n:, n:] = -np.kron(np.diag(dg), Kd)
    A1 = np.zeros((2 * n, 2 * n))
    A1[n:, :n] = np.kron(A, Kp)
    A1[n:, n:] = np.kron(A, Kd)
    return A0, A1


def _sorted_desc(z: ArrayLike) -> ComplexArray:
    z = np.asarray(z, dtype=complex).ravel()
    if z.size == 0:
        return z
    key_re = np.round(z.real, 10)
    order = np.lexsort((-z.imag, -key_re))
    return z[order]


@dataclass(frozen=True)
class Theorem2Result:
    """Theorem 2 (seed): eigenvalues of ``L + G`` and of ``J^c``, and the verdict."""

    lg_eigenvalues: ComplexArray
    jc_eigenvalues: ComplexArray
    lg_nonsingular_m_matrix: bool
    spanning_tree: bool
    hurwitz: bool
    max_real_eig: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "lg_eigenvalues": [[float(z.real), float(z.imag)] for z in self.lg_eigenvalues],
            "jc_eigenvalues": [[float(z.real), float(z.imag)] for z in self.jc_eigenvalues],
            "lg_nonsingular_m_matrix": self.lg_nonsingular_m_matrix,
            "spanning_tree": self.spanning_tree,
            "hurwitz": self.hurwitz,
            "max_real_eig": self.max_real_eig,
        }


def theorem2(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> Theorem2Result:
    """Theorem 2: ``L + G`` a nonsingular M-matrix => ``J^c`` Hurwitz.

    Returns the eigenvalues of ``L + G`` and ``J^c`` (sorted, descending real
    part), whether ``L + G`` is a nonsingular M-matrix, whether the graph has
    a spanning tree rooted at the leader (Assumption 2), and whether ``J^c``
    is Hurwitz.  Nothing is raised for a graph that fails Assumption 2: the
    verdict says so.
    """
    gains = _check_gains(gains)
    LG, A, dg = _graph_parts(graph_lg)
    g = np.maximum(dg - A.sum(axis=1), 0.0)
    tree = Digraph(A, g).has_spanning_tree_from_leader()
    Jc = formation_matrix(LG, gains)
    ev = np.linalg.eigvals(Jc)
    smax = float(np.max(ev.real))
    return Theorem2Result(
        lg_eigenvalues=_sorted_desc(np.linalg.eigvals(LG)),
        jc_eigenvalues=_sorted_desc(ev),
        lg_nonsingular_m_matrix=bool(is_m_matrix(LG, nonsingular=True)),
        spanning_tree=bool(tree),
        hurwitz=bool(smax < 0),
        max_real_eig=smax,
    )


# =============================================================================
# structure: independent diagonal blocks
# =============================================================================
@dataclass
class _Block:
    idx: NDArray[np.int64]
    A0: FloatArray
    A1: FloatArray
    copies: int = 1


def _blocks(A0: FloatArray, A1: FloatArray) -> list[_Block]:
    """Split ``(A0, A1)`` into decoupled diagonal blocks (connected components of the
    sparsity pattern); identical blocks are kept once with a copy count.

    The roots of a block-diagonal system are the union of the blocks' roots,
    so each block is analysed alone (e.g. the three axes of ``J^c``).
    """
    pat = (A0 != 0) | (A1 != 0)
    pat = pat | pat.T
    ncomp, labels = connected_components(csr_matrix(pat), directed=False)
    out: dict[tuple, _Block] = {}
    for c in range(ncomp):
        idx = np.flatnonzero(labels == c)
        b0 = A0[np.ix_(idx, idx)]
        b1 = A1[np.ix_(idx, idx)]
        key = (b0.shape, b0.tobytes(), b1.tobytes())
        if key in out:
            out[key].copies += 1
        else:
            out[key] = _Block(idx, b0, b1)
    return list(out.values())


# =============================================================================
# frequency sweeps
# =============================================================================
class _CommutingSweep:
    """``rho((j w I - J)^-1 beta J) = |beta| max_k |mu_k / (j w - mu_k)|`` by spectral mapping
    (``mu_k`` the eigenvalues of ``J``).  Exact for ``A1 = beta J``, and unlike the
    eigenvalues of the matrix ``(j w I - J)^-1 J`` it does not amplify the rounding of a
    defective ``J`` near ``w -> 0`` (where ``rho -> |beta|``)."""

    def __init__(self, J: FloatArray, beta: float) -> None:
        self.mu = np.linalg.eigvals(J)
        self.beta = abs(beta)
        self.norm0 = float(np.linalg.norm(J, 2))
        self.norm1 = self.beta * self.norm0
        self.r = self.mu.size if self.beta > 0 else 0

    def omega_hi(self) -> float:
        return 1.05 * (self.norm0 + self.norm1) + 1e-12

    def rho(self, w: float) -> float:
        if self.r == 0:
            return 0.0
        d = 1j * w - self.mu
        if np.any(d == 0):
            return math.inf
        return float(self.beta * np.max(np.abs(self.mu / d)))


class _Sweep:
    """Eigenvalues ``mu(w)`` whose unit modulus marks an imaginary-axis root ``s = j w``.

    retarded:     ``mu`` = eigenvalues of ``(j w I - A0)^-1 A1``;
    distributed:  ``mu`` = eigenvalues of ``(w^2 I + j w A0 + A1)^-1 A1``.

    In both cases ``s = j w`` is a root for the delay ``tau`` iff some ``mu``
    equals ``e^{j w tau}``, i.e. ``|mu| = 1`` and
    ``w tau = arg(mu) (mod 2 pi)``.  (Distributed: multiply
    ``Delta(j w) = j w I - A0 - A1 (1 - z)/(j w)``, ``z = e^{-j w tau}``, by
    ``-j w``: ``(w^2 I + j w A0 + A1) - z A1`` is singular.)  Only the nonzero
    eigenvalues matter, so ``A1 = B C`` (rank r) is factored and the r x r
    matrix ``C (.)^-1 B`` is used; the retarded case reuses one complex
    Schur form of ``A0``.
    """

    def __init__(self, A0: FloatArray, A1: FloatArray, distributed: bool) -> None:
        self.n = A0.shape[0]
        self.distributed = distributed
        self.norm0 = float(np.linalg.norm(A0, 2))
        self.norm1 = float(np.linalg.norm(A1, 2))
        U, s, Vh = np.linalg.svd(A1)
        r = int(np.sum(s > max(A1.shape) * _EPS * s[0])) if s.size and s[0] > 0 else 0
        self.r = r
        if r == 0:
            return
        B = U[:, :r] * s[:r]
        C = Vh[:r]
        if distributed:
            self.A0, self.A1, self.B, self.C = A0, A1, B, C
        else:
            T, Q = sla.schur(A0.astype(complex), output="complex")
            self.T = T
            self.QhB = Q.conj().T @ B
            self.CQ = C @ Q

    def omega_hi(self) -> float:
        """Above this frequency every ``|mu| < 1`` (so no crossing)."""
        if self.distributed:
            # ||N|| <= ||A1|| / (w^2 - w ||A0|| - ||A1||) < 1  iff  w^2 - w||A0|| - 2||A1|| > 0
            w = 0.5 * (self.norm0 + math.sqrt(self.norm0**2 + 8.0 * self.norm1))
        else:
            # ||M|| <= ||A1|| / (w - ||A0||) < 1  iff  w > ||A0|| + ||A1||
            w = self.norm0 + self.norm1
        return 1.05 * w + 1e-12

    def eig(self, w: float) -> ComplexArray:
        if self.r == 0:
            return np.zeros(0, dtype=complex)
        try:
            if self.distributed:
                Pm = (w * w) * np.eye(self.n) + 1j * w * self.A0 + self.A1
                K = self.C @ np.linalg.solve(Pm, self.B)
            else:
                Tw = 1j * w * np.eye(self.n) - self.T
                K = self.CQ @ sla.solve_triangular(Tw, self.QhB)
        except (np.linalg.LinAlgError, ValueError):
            return np.full(self.r, np.inf + 0j)
        if not np.all(np.isfinite(K)):
            return np.full(self.r, np.inf + 0j)
        return np.linalg.eigvals(K)

    def rho(self, w: float) -> float:
        mu = self.eig(w)
        return float(np.max(np.abs(mu))) if mu.size else 0.0


def _grid(w_lo: float, w_hi: float, n_grid: int) -> FloatArray:
    return np.geomspace(w_lo, w_hi, n_grid)


def _sup_over_omega(sw: _Sweep | _CommutingSweep, w_lo: float, w_hi: float, n_grid: int) -> tuple[float, float]:
    """max over w in [w_lo, w_hi] of rho(w): log grid + bounded Brent around the best local maxima."""
    ws = _grid(w_lo, w_hi, n_grid)
    vals = np.array([sw.rho(w) for w in ws])
    if not np.all(np.isfinite(vals)):
        i = int(np.flatnonzero(~np.isfinite(vals))[0])
        return math.inf, float(ws[i])
    best_val, best_w = float(vals.max()), float(ws[int(vals.argmax())])
    # interior local maxima, best first (top 4)
    peaks = [i for i in range(1, len(ws) - 1) if vals[i] >= vals[i - 1] and vals[i] >= vals[i + 1]]
    peaks = sorted(peaks, key=lambda i: -vals[i])[:4]
    for i in peaks:
        lo, hi = math.log(ws[i - 1]), math.log(ws[i + 1])
        res = minimize_scalar(lambda u: -sw.rho(math.exp(u)), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10})
        v = -float(res.fun)
        if v > best_val:
            best_val, best_w = v, math.exp(float(res.x))
    return best_val, best_w


def _rho_at_zero(A0: FloatArray, A1: FloatArray) -> float:
    """``lim_{w -> 0} rho((j w I - A0)^-1 A1) = rho(A0^-1 A1)`` (inf when A0 is singular)."""
    try:
        X = np.linalg.solve(A0, A1)
    except np.linalg.LinAlgError:
        return math.inf
    if not np.all(np.isfinite(X)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(X))))


@dataclass(frozen=True)
class SupRhoResult:
    """Theorem 3's frequency test for ``x' = A0 x + beta A1 x(t - tau)`` (seed form: ``A0 = A1 = J``).

    Attributes
    ----------
    sup_rho : float
        ``sup_{w > 0} rho((j w I - A0)^-1 beta A1)`` including the ``w -> 0`` limit.
    omega_peak : float
        Where the sup is reached [rad/s]; ``0.0`` when it is only the ``w -> 0`` limit.
    limit_at_zero : float
        ``rho(A0^-1 beta A1)`` (= ``|beta|`` for ``A1 = J``).
    max_positive_omega : float
        Largest radius found at a frequency ``w > 0`` (grid and refinement).
    a0_hurwitz, sum_hurwitz : bool
        ``A0`` Hurwitz; ``A0 + beta A1`` Hurwitz (stability at ``tau = 0``).
    delay_independent : bool
        The test certifies stability for every ``tau >= 0``: both Hurwitz and
        ``rho < 1`` at every ``w > 0`` checked.  With ``A0`` Hurwitz the test
        is necessary and sufficient, so ``False`` (with both Hurwitz) means a
        finite delay margin exists.
    boundary : bool
        ``sup_rho`` is within 1e-6 of 1 (a marginal certificate, e.g. ``beta = 1``
        with a ``J`` whose eigenvalues are all real: ``rho -> 1`` only as ``w -> 0``).
    verdict : str
    """

    beta: float
    sup_rho: float
    omega_peak: float
    limit_at_zero: float
    max_positive_omega: float
    omega_searched: tuple[float, float]
    a0_hurwitz: bool
    sum_hurwitz: bool
    delay_independent: bool
    boundary: bool
    verdict: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "beta": self.beta,
            "sup_rho": self.sup_rho,
            "omega_peak": self.omega_peak,
            "limit_at_zero": self.limit_at_zero,
            "max_positive_omega": self.max_positive_omega,
            "omega_searched": list(self.omega_searched),
            "a0_hurwitz": self.a0_hurwitz,
            "sum_hurwitz": self.sum_hurwitz,
            "delay_independent": self.delay_independent,
            "boundary": self.boundary,
            "verdict": self.verdict,
        }


def _omega_range(sweeps: list, w_lo: float | None, w_hi: float | None) -> tuple[float, float]:
    hi = max([s.omega_hi() for s in sweeps] + [1e-12]) if w_hi is None else float(w_hi)
    lo = 1e-6 * hi if w_lo is None else float(w_lo)
    if not (0 < lo < hi) or not math.isfinite(hi):
        raise ValueError(f"need 0 < omega_min < omega_max, got {lo}, {hi}")
    return lo, hi


def sup_rho(
    J: ArrayLike,
    beta: float = 1.0,
    *,
    A1: ArrayLike | None = None,
    n_grid: int = 400,
    omega_min: float | None = None,
    omega_max: float | None = None,
) -> SupRhoResult:
    """Theorem 3's test: ``sup_{w > 0} rho((j w I - J)^-1 beta J)`` and its verdict.

    Parameters
    ----------
    J : array_like, shape (n, n)
        ``A0`` (the seed's ``J^c``).
    beta : float, default 1.0
        Gain of the delayed term.
    A1 : array_like, shape (n, n), optional
        Delayed-state matrix before the gain; default ``J`` (seed form 2.48).
        Pass the ``A1`` of :func:`physical_delay_matrices` for the link model.
        When omitted, ``rho`` is evaluated by spectral mapping,
        ``|beta| max_k |mu_k / (j w - mu_k)|`` over the eigenvalues ``mu_k``
        of ``J`` (exact, since ``A1 = beta J`` commutes with ``J``); otherwise
        from the eigenvalues of ``C (j w I - A0)^-1 B`` with ``beta A1 = B C``.
    n_grid : int, default 400
        Log-spaced frequencies on ``[omega_min, omega_max]``; the best local
        maxima are refined by bounded scalar optimisation.
    omega_min, omega_max : float, optional
        Default ``omega_max = 1.05 (||A0|| + ||beta A1||)`` (beyond it
        ``rho < 1`` is guaranteed) and ``omega_min = 1e-6 omega_max``.  Below
        ``omega_min`` the ``w -> 0`` limit ``rho(A0^-1 beta A1)`` is used.

    Returns
    -------
    SupRhoResult
    """
    A0 = as_square("J", J)
    if A0.shape[0] == 0:
        raise ShapeError("J is empty; pass an n x n matrix with n >= 1.")
    beta = _as_real_scalar("beta", beta)
    base = A0 if A1 is None else _pair(A0, A1)[1]
    if n_grid < 8:
        raise ValueError("n_grid must be at least 8")
    A1b = beta * base
    blocks = _blocks(A0, A1b)
    if A1 is None:
        sweeps: list = [_CommutingSweep(b.A0, beta) for b in blocks]
    else:
        sweeps = [_Sweep(b.A0, b.A1, distributed=False) for b in blocks]
    lo, hi = _omega_range(sweeps, omega_min, omega_max)
    pos_max, w_peak = 0.0, 0.0
    for sw in sweeps:
        v, w = _sup_over_omega(sw, lo, hi, n_grid)
        if v > pos_max:
            pos_max, w_peak = v, w
    lim0 = abs(beta) if A1 is None else _rho_at_zero(A0, A1b)  # (-J)^-1 beta J = -beta I
    a0_h = spectral_abscissa(A0) < 0
    sum_h = spectral_abscissa(A0 + A1b) < 0
    if lim0 >= pos_max:
        sup, w_sup = lim0, 0.0
    else:
        sup, w_sup = pos_max, w_peak
    certified = bool(a0_h and sum_h and pos_max < 1.0 and lim0 <= 1.0)
    boundary = bool(abs(sup - 1.0) <= 1e-6)
    if not a0_h:
        verdict = "not certified: A0 is not Hurwitz (necessary for stability independent of delay)"
    elif not sum_h:
        verdict = "not certified: A0 + beta A1 is not Hurwitz, so the system is unstable already at tau = 0"
    elif certified:
        tail = (" (boundary: rho -> 1 only in the limit w -> 0)" if boundary else "")
        verdict = (f"certified: rho < 1 for all w > 0 checked (sup {sup:.6g}{tail}) and A0, A0 + beta A1 Hurwitz: "
                   "stable for every tau >= 0")
    else:
        verdict = (f"not certified: rho = {pos_max:.6g} >= 1 at w = {w_peak:.6g} rad/s; since rho -> 0 as w -> inf, "
                   "some eigenvalue has modulus 1 at a finite w, so a root reaches the imaginary axis at a finite "
                   "delay (NOT stable independent of delay; see delay_margin)")
    return SupRhoResult(
        beta=beta, sup_rho=float(sup), omega_peak=float(w_sup), limit_at_zero=float(lim0),
        max_positive_omega=float(pos_max), omega_searched=(lo, hi), a0_hurwitz=bool(a0_h),
        sum_hurwitz=bool(sum_h), delay_independent=certified, boundary=boundary, verdict=verdict,
    )


@dataclass(frozen=True)
class BetaMaxResult:
    """Largest ``|beta|`` certified by Theorem 3's test.

    Every ``|beta| < beta_max`` is certified (then ``A0 + beta A1`` is
    Hurwitz automatically); ``beta = +beta_max`` / ``-beta_max`` only when the
    corresponding flag is set.  ``rho_star`` is the sup for ``beta = 1``.
    """

    beta_max: float
    rho_star: float
    omega_peak: float
    plus_boundary_certified: bool
    minus_boundary_certified: bool
    interval: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "beta_max": None if math.isinf(self.beta_max) else self.beta_max,
            "rho_star": self.rho_star,
            "omega_peak": self.omega_peak,
            "plus_boundary_certified": self.plus_boundary_certified,
            "minus_boundary_certified": self.minus_boundary_certified,
            "interval": self.interval,
        }


def beta_max_delay_independent(
    J: ArrayLike, *, A1: ArrayLike | None = None, n_grid: int = 400
) -> BetaMaxResult:
    """Largest ``|beta|`` for which Theorem 3's test certifies ``x' = J x + beta A1 x(t - tau)``.

    ``beta_max = 1 / sup_{w>0} rho((j w I - J)^-1 A1)`` (``A1`` defaults to
    ``J``; ``rho`` is linear in ``|beta|``), combined with the requirement
    that ``J (1 + beta)`` (generally ``J + beta A1``) is Hurwitz.  For
    ``A1 = J`` the ``w -> 0`` limit is 1, so ``beta_max <= 1``, with equality
    iff ``rho < 1`` at every ``w > 0`` (e.g. all eigenvalues of ``J`` real);
    for an eigenvalue ``a + j b`` of ``J``, ``sup_w |mu / (j w - mu)| = |mu| / |a|``,
    so ``beta_max = min |Re mu| / |mu|`` (the smallest damping ratio).

    Returns
    -------
    BetaMaxResult
    """
    A0 = as_square("J", J)
    base = None if A1 is None else _pair(A0, A1)[1]
    if spectral_abscissa(A0) >= 0:
        return BetaMaxResult(0.0, math.inf, 0.0, False, False, "none (J is not Hurwitz)")
    r = sup_rho(A0, 1.0, A1=base, n_grid=n_grid)
    rho_star = r.sup_rho
    if rho_star <= 0:
        return BetaMaxResult(math.inf, 0.0, 0.0, True, True, "all real beta (rho = 0)")
    bmax = 1.0 / rho_star
    attained = r.max_positive_omega >= r.limit_at_zero  # sup reached at some w > 0
    flags = []
    for sgn in (1.0, -1.0):
        if attained:
            flags.append(False)
            continue
        rr = sup_rho(A0, sgn * bmax, A1=base, n_grid=n_grid)
        flags.append(bool(rr.delay_independent))
    plus, minus = flags
    interval = f"{'[' if minus else '('}{-bmax:.6g}, {bmax:.6g}{']' if plus else ')'}"
    return BetaMaxResult(float(bmax), float(rho_star), float(r.omega_peak), plus, minus, interval)


# =============================================================================
# characteristic function and roots
# =============================================================================
def characteristic_matrix(
    A0: ArrayLike, A1: ArrayLike, tau: float, s: complex, distributed: bool = False
) -> ComplexArray:
    """``Delta(s)``: ``s I - A0 - A1 e^{-s tau}``, or if distributed ``s I - A0 - A1 (1 - e^{-s tau}) / s``
    (value ``-A0 - tau A1`` at ``s = 0``)."""
    A0m, A1m = _pair(A0, A1)
    tau = _as_tau(tau)
    return _Char(A0m, A1m, tau, distributed).delta(complex(s))[0]


class _Char:
    """``Delta(s)``, ``Delta'(s)`` and a scale for relative residuals."""

    def __init__(self, A0: FloatArray, A1: FloatArray, tau: float, distributed: bool) -> None:
        self.A0 = A0.astype(complex)
        self.A1 = A1.astype(complex)
        self.I = np.eye(A0.shape[0], dtype=complex)
        self.tau = tau
        self.distributed = distributed
        self.n0 = float(np.linalg.norm(A0, 2))
        self.n1 = float(np.linalg.norm(A1, 2))

    def coef(self, s: complex) -> tuple[complex, complex]:
        """(c(s), c'(s)) with Delta = s I - A0 - c(s) A1."""
        t = self.tau
        with np.errstate(over="ignore", invalid="ignore"):
            if self.distributed:
                z = s * t
                return t * phi1(z), t * t * dphi1(z)
            e = complex(np.exp(-s * t))
            return e, -t * e

    def delta(self, s: complex) -> tuple[ComplexArray, ComplexArray, float]:
        c, dc = self.coef(s)
        D = s * self.I - self.A0 - c * self.A1
        Dp = self.I - dc * self.A1
        scale = abs(s) + self.n0 + abs(c) * self.n1 + 1e-300
        return D, Dp, scale

    def log_det_derivative(self, s: complex) -> complex:
        """``d/ds log det Delta(s) = tr(Delta^-1 Delta')`` (nan when singular / not finite)."""
        D, Dp, _ = self.delta(s)
        if not (np.all(np.isfinite(D)) and np.all(np.isfinite(Dp))):
            return complex(np.nan)
        try:
            X = np.linalg.solve(D, Dp)
        except np.linalg.LinAlgError:
            return complex(np.inf)
        return complex(np.trace(X))

    def rel_residual(self, s: complex) -> float:
        D, _, scale = self.delta(s)
        if not np.all(np.isfinite(D)):
            return math.inf
        return float(np.linalg.svd(D, compute_uv=False)[-1] / scale)


def _newton(ch: _Char, s0: complex, maxit: int = 100, mult: int = 1,
            max_drift: float = math.inf) -> tuple[complex, bool, float]:
    """Newton on det Delta: ``s <- s - m / tr(Delta^-1 Delta')``.

    Quadratic for simple roots (or the right multiplicity ``m``), linear with
    ratio ``(k-1)/k`` for a root of multiplicity ``k > m``; it stops at the
    rounding floor (steps stop decreasing), which for a defective root of
    multiplicity k is about ``eps^(1/k)`` - the root's own conditioning.
    Returns (best iterate, diverged, last accepted step size); ``diverged`` is
    also set when an iterate moves farther than ``max_drift`` from ``s0``.
    """
    s = complex(s0)
    real = s.imag == 0.0
    best_s, best_step = s, math.inf
    stalls = 0
    for _ in range(maxit):
        tr = ch.log_det_derivative(s)
        if tr == complex(np.inf):  # exactly singular: s is a root
            return s, False, 0.0
        if not np.isfinite(tr) or tr == 0:
            break
        step = mult / tr
        if real:
            step = complex(step.real, 0.0)
        if abs(step) > 10.0 * (1.0 + abs(s0)):
            return best_s, True, best_step
        s = s - step
        if abs(s - s0) > max_drift:
            return best_s, True, best_step
        a = abs(step)
        if a < best_step:
            best_step, best_s = a, s
            stalls = 0
        else:
            stalls += 1
            if stalls >= 4:
                break
        if a <= 4 * _EPS * (1.0 + abs(s)):
            return s, False, a
    return best_s, False, best_step


def _contour_moments(ch: _Char, c: complex, r: float, K: int = 64) -> tuple[float, complex, float]:
    """Zero count ``m``, centroid of the zeros of ``det Delta`` inside ``|s - c| = r``, and an error estimate.

    ``m = (1/2 pi j) \\oint tr(Delta^-1 Delta') ds`` and
    ``sum = (1/2 pi j) \\oint s tr(Delta^-1 Delta') ds`` by the trapezoid rule
    (exponentially accurate for these analytic periodic integrands; the error
    estimate is the change from K/2 to K points).  The integrand is evaluated
    at distance ``r`` from the zeros, so the centroid ``sum / m`` of a
    multiple (even defective) root is accurate where Newton stalls at
    ``eps^(1/m)``.  Returns ``(nan, nan, inf)`` when unreliable.
    """
    th = 2 * np.pi * np.arange(K) / K
    t0 = np.zeros(K, dtype=complex)
    t1 = np.zeros(K, dtype=complex)
    for k, t in enumerate(th):
        e = np.exp(1j * t)
        z = c + r * e
        tr = ch.log_det_derivative(z)
        if not np.isfinite(tr):
            return math.nan, complex(math.nan), math.inf
        t0[k] = tr * e
        t1[k] = tr * e * z
    m0 = t0.sum() * r / K
    if abs(m0.imag) > 0.25 or abs(m0.real - round(m0.real)) > 0.25 or round(m0.real) < 1:
        return math.nan, complex(math.nan), math.inf
    m = float(round(m0.real))
    m1 = t1.sum() * r / K
    m1_half = t1[::2].sum() * 2 * r / K
    return m, complex(m1 / m), float(abs(m1 - m1_half) / m)


def _generator(A0: FloatArray, A1: FloatArray, tau: float, M: int, distributed: bool) -> FloatArray:
    """Chebyshev collocation of the infinitesimal generator on [-tau, 0] (M + 1 nodes, theta_0 = 0).

    Rows of node 0 hold the right-hand side (``A0 phi(0) + A1 phi(-tau)``, or
    ``A0 phi(0) + A1 sum_k w_k phi(theta_k)`` with Clenshaw-Curtis weights);
    the other rows hold ``phi' = (2/tau) D phi``.
    """
    n = A0.shape[0]
    x, D = cheb(M)
    Dt = (2.0 / tau) * D
    G = np.zeros((n * (M + 1), n * (M + 1)))
    G[:n, :n] = A0
    if distributed:
        w = 0.5 * tau * clencurt(M)
        G[:n, :] += np.kron(w[None, :], A1)
    else:
        G[:n, n * M:] += A1
    G[n:, :] = np.kron(Dt[1:, :], np.eye(n))
    return G


def _refine(ch: _Char, cand: ComplexArray, count: int) -> tuple[list[complex], int]:
    """Newton-refine collocation eigenvalues (right to left) until ``count`` accepted roots
    are safely known; drop candidates that do not converge to a root nearby; fix
    multiplicities and clustered roots by contour integrals.

    Only the closed upper half plane is refined; the lower half is its mirror
    image (``A0``, ``A1`` are real), so the output is exactly
    conjugate-symmetric.  Returns (roots, number of candidates dropped).
    """
    order = np.argsort(-cand.real, kind="stable")
    acc: list[tuple[complex, float]] = []  # (root with Im >= 0, last relative Newton step)
    n_found = 0  # roots represented by acc (a complex one stands for its pair)
    dropped = 0
    tried = 0
    max_tries = 6 * count + 40
    for i in order:
        c = complex(cand[i])
        if c.imag < -1e-9 * (1.0 + abs(c)):
            continue  # handled by its conjugate
        if n_found >= count:
            kth = sorted((z.real for z, _ in acc), reverse=True)[min(count, len(acc)) - 1]
            if c.real < kth - 0.05 * (1.0 + abs(kth)):
                break
        tried += 1
        if tried > max_tries:
            break
        start = complex(c.real, 0.0) if abs(c.imag) <= 1e-9 * (1.0 + abs(c)) else c
        drift = 0.1 * (1.0 + abs(c))
        z, diverged, step = _newton(ch, start, max_drift=drift)
        if diverged or abs(z - c) > drift or ch.rel_residual(z) > _ACCEPT_RESIDUAL:
            dropped += 1
            continue
        if z.imag < 0:
            z = z.conjugate()
        if z.imag <= 1e-12 * (1.0 + abs(z)):
            z = complex(z.real, 0.0)
        acc.append((z, step))
        n_found += 1 if z.imag == 0 else 2
    # clusters: multiple roots, or two candidates that found the same root
    zs = [z for z, _ in acc]
    groups = _group_idx(zs, 1e-4)
    centers = [complex(np.mean([zs[k] for k in g])) for g in groups]
    upper: list[complex] = []
    for gi, g in enumerate(groups):
        members = [zs[k] for k in g]
        if len(g) == 1:
            upper.append(members[0])
            continue
        c = centers[gi]
        spread = max(abs(z - c) for z in members)
        others = [abs(c - centers[j]) for j in range(len(groups)) if j != gi]
        others += [abs(c - w.conjugate()) for w in centers if abs(c - w.conjugate()) > 0]
        # the largest safe circle first: at distance r from a defective root of multiplicity k,
        # cond(Delta) ~ r^-k, so a wider circle gives a more accurate centroid
        rmax = 0.4 * min(others) if others else math.inf
        radii = [min(f * (1.0 + abs(c)), rmax) for f in (0.1, 0.03, 0.01)]
        radii = sorted({r for r in radii if r > 2 * spread}, reverse=True)
        m, centroid = math.nan, complex(math.nan)
        for r in radii:
            mr, cr, err = _contour_moments(ch, c, r)
            if mr == len(g) and err <= 1e-10 * (1.0 + abs(c)):
                m, centroid = mr, cr
                break
        if not math.isfinite(m):
            r = min(max(10 * spread, 1e-3 * (1.0 + abs(c))), rmax)
            m, centroid, _ = _contour_moments(ch, c, r) if r > 0 else (math.nan, complex(math.nan), 0.0)
        if not math.isfinite(m):
            upper.extend(members)
            continue
        mi = int(m)
        if mi == len(g):
            # close but distinct simple roots? (each alone in a small circle of its own)
            sep = min(abs(a - b) for ia, a in enumerate(members) for b in members[ia + 1:])
            if sep > 1e-7 * (1.0 + abs(c)) and all(
                _contour_moments(ch, z, 0.3 * sep)[0] == 1.0 for z in members
            ):
                upper.extend(members)
                continue
        if mi < len(g):
            dropped += len(g) - mi
        root = centroid
        if abs(root.imag) <= 1e-12 * (1.0 + abs(root)):
            root = complex(root.real, 0.0)
        upper.extend([root] * mi)
    out: list[complex] = []
    for z in upper:
        out.append(z)
        if z.imag != 0:
            out.append(z.conjugate())
    return out, dropped


def _group_idx(zs: list[complex], tol: float) -> list[list[int]]:
    """Single-linkage clusters (indices) of points closer than ``tol (1 + |z|)``."""
    n = len(zs)
    parent = list(range(n))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(zs[i] - zs[j]) <= tol * (1.0 + abs(zs[i])):
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def _match_err(a: ComplexArray, b: ComplexArray) -> float:
    if len(a) != len(b):
        return math.inf
    if len(a) == 0:
        return 0.0
    C = np.abs(a[:, None] - b[None, :]) / (1.0 + np.abs(a[:, None]))
    r, c = linear_sum_assignment(C)
    return float(C[r, c].max())


@dataclass(frozen=True)
class RootsResult:
    """Rightmost characteristic roots and how they were obtained.

    ``roots`` are sorted by real part, descending, repeated by multiplicity;
    ``nodes`` is the number of Chebyshev intervals M of the last level per
    block; ``residuals`` are ``sigma_min(Delta(s)) / (|s| + ||A0|| + |c(s)| ||A1||)``.
    """

    roots: ComplexArray
    nodes: tuple[int, ...]
    residuals: FloatArray
    converged: bool
    dropped: int
    tau: float
    distributed: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "roots": [[float(z.real), float(z.imag)] for z in self.roots],
            "nodes": list(self.nodes),
            "max_residual": float(np.max(self.residuals)) if self.residuals.size else 0.0,
            "converged": self.converged,
            "tau": self.tau,
            "distributed": self.distributed,
        }


def _block_roots(
    A0: FloatArray, A1: FloatArray, tau: float, distributed: bool, count: int, max_nodes: int, rtol: float
) -> tuple[ComplexArray, int, bool, int]:
    n = A0.shape[0]
    ch = _Char(A0, A1, tau, distributed)
    s_norm = ch.n0 + ch.n1 * (tau if distributed else 1.0)
    cap = min(max_nodes, MAX_COLLOCATION_SIZE // n - 1)
    if cap < 4:
        raise ConvergenceError(
            f"a decoupled block of size {n} is too large for the collocation (needs n(M+1) <= "
            f"{MAX_COLLOCATION_SIZE} with M >= 4); raise uavgames.analysis.delay.MAX_COLLOCATION_SIZE."
        )
    M = int(min(cap, max(10, math.ceil(4 + 0.1 * tau * s_norm))))
    prev: ComplexArray | None = None
    dropped = 0
    while True:
        cand = np.linalg.eigvals(_generator(A0, A1, tau, M, distributed))
        roots, dropped = _refine(ch, cand, count)
        top = _sorted_desc(roots)[:count]
        if prev is not None and _match_err(top, prev) <= rtol:
            return top, M, True, dropped
        if M >= cap:
            return top, M, False, dropped
        prev = top
        M = min(cap, int(math.ceil(1.5 * M)))


def characteristic_roots(
    A0: ArrayLike,
    A1: ArrayLike,
    tau: float,
    distributed: bool = False,
    count: int = 6,
    *,
    max_nodes: int = 120,
    rtol: float = 1e-7,
) -> RootsResult:
    """Rightmost characteristic roots with diagnostics; see :func:`rightmost_roots`."""
    A0m, A1m = _pair(A0, A1)
    tau = _as_tau(tau)
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or count < 1:
        raise ValueError(f"count must be a positive integer, got {count!r}")
    count = int(count)
    if tau == 0.0:
        A = A0m if distributed else A0m + A1m
        ev = _sorted_desc(np.linalg.eigvals(A))[:count]
        ch = _Char(A0m, A1m, 0.0, distributed)
        res = np.array([ch.rel_residual(z) for z in ev])
        return RootsResult(ev, (0,), res, True, 0, 0.0, bool(distributed))
    allroots: list[complex] = []
    nodes: list[int] = []
    conv = True
    dropped = 0
    for b in _blocks(A0m, A1m):
        top, M, ok, d = _block_roots(b.A0, b.A1, tau, bool(distributed), count, max_nodes, rtol)
        allroots.extend(list(top) * b.copies)
        nodes.append(M)
        conv = conv and ok
        dropped += d
    roots = _sorted_desc(allroots)[:count]
    ch = _Char(A0m, A1m, tau, bool(distributed))
    res = np.array([ch.rel_residual(z) for z in roots])
    return RootsResult(roots, tuple(nodes), res, bool(conv), dropped, tau, bool(distributed))


def rightmost_roots(
    A0: ArrayLike,
    A1: ArrayLike,
    tau: float,
    distributed: bool = False,
    count: int = 6,
    *,
    max_nodes: int = 120,
    rtol: float = 1e-7,
) -> ComplexArray:
    """Rightmost characteristic roots of a linear delay system.

    ``distributed=False``: ``x' = A0 x + A1 x(t - tau)``, roots of
    ``det(s I - A0 - A1 e^{-s tau}) = 0``;
    ``distributed=True``: ``x' = A0 x + A1 int_{-tau}^0 x(t + s) ds``, roots of
    ``det(s I - A0 - A1 (1 - e^{-s tau}) / s) = 0`` (no spurious root at 0:
    ``s = 0`` is a root only if ``det(A0 + tau A1) = 0``).

    Method: Chebyshev collocation of the infinitesimal generator on
    ``[-tau, 0]`` (Breda-Maset-Vermiglio), Newton refinement of the
    candidates on ``det Delta`` (``s <- s - 1 / tr(Delta^-1 Delta')``),
    candidates that do not converge to a nearby root are dropped, and
    multiplicities are counted by the argument principle.  The number of
    nodes starts at ``max(10, 4 + tau (||A0|| + ||A1||)/10)`` and grows by 1.5x
    until the refined rightmost roots agree to ``rtol`` between two levels.
    Decoupled diagonal blocks (e.g. the three axes of ``J^c``) are solved
    separately.  ``tau = 0`` gives ``eig(A0 + A1)`` (``eig(A0)`` if distributed).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    tau : float
        Delay [s], ``>= 0``.
    distributed : bool, default False
    count : int, default 6
        How many roots to return (fewer if the system has fewer, e.g.
        ``tau = 0`` or a finite spectrum).

    Returns
    -------
    ndarray of complex, shape (<= count,)
        Sorted by real part, descending; repeated by multiplicity.

    Raises
    ------
    ShapeError, NotFiniteError
        Non-square, mismatched or non-finite matrices.
    DelayError
        ``tau`` negative, NaN or infinite.
    ConvergenceError
        The roots did not settle within ``max_nodes`` collocation intervals.
    """
    r = characteristic_roots(A0, A1, tau, distributed, count, max_nodes=max_nodes, rtol=rtol)
    if not r.converged:
        raise ConvergenceError(
            f"the rightmost roots did not settle with up to {max(r.nodes)} Chebyshev intervals; "
            "pass a larger max_nodes or a looser rtol (characteristic_roots returns the last estimate)."
        )
    return r.roots


# =============================================================================
# delay margin
# =============================================================================
@dataclass(frozen=True)
class DelayMarginResult:
    """Delay margin of a retarded or distributed-delay system.

    Attributes
    ----------
    tau : float
        Smallest ``tau >= 0`` with a root on the imaginary axis; ``inf`` when
        there is none (stable independent of delay); ``0.0`` when the system is
        unstable already at ``tau = 0`` (``stable_at_zero`` is then False).
    omega : float
        Crossing frequency [rad/s] (``0.0`` for a real root through ``s = 0``,
        ``nan`` when ``tau`` is inf or the system is unstable at 0).
    crossings : tuple of (tau, omega)
        Every crossing found (first branch ``w tau = arg mu`` at each
        frequency; later branches are ``tau + 2 pi k / omega``), sorted; the
        ones more than 2 % above the smallest are estimates to about 1e-4.
    verified_below, verified_above : bool or None
        Rightmost root real part < 0 at ``tau (1 - 2e-3)`` / > 0 at
        ``tau (1 + 2e-3)`` (None when not applicable).
    method : str
        ``'frequency-sweep'``, ``'scan'`` (fallback: a crossing found by
        scanning the rightmost root), ``'unstable-at-zero'``.
    """

    tau: float
    omega: float
    stable_at_zero: bool
    delay_independent: bool
    crossings: tuple[tuple[float, float], ...]
    verified_below: bool | None
    verified_above: bool | None
    method: str
    distributed: bool
    message: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "delay_margin_s": None if math.isinf(self.tau) else self.tau,
            "omega": None if not math.isfinite(self.omega) else self.omega,
            "stable_at_zero": self.stable_at_zero,
            "delay_independent": self.delay_independent,
            "crossings": [list(c) for c in self.crossings],
            "verified_below": self.verified_below,
            "verified_above": self.verified_above,
            "method": self.method,
            "distributed": self.distributed,
            "message": self.message,
        }


#: A crossing whose eigenvalue modulus stays within this of 1 across its grid bracket is not
#: resolved above rounding (e.g. a defective eigenvalue hugging the unit circle as w -> 0 in the
#: boundary case beta = 1); it is reported as marginal, not as a crossing.
MARGINAL_MODULUS = 1e-6


def _unit_crossings(sw: _Sweep, ws: FloatArray) -> tuple[list[tuple[float, complex]], list[float]]:
    """Frequencies where an eigenvalue of the sweep matrix has modulus 1, with that eigenvalue;
    and the frequencies of unresolved (marginal) brackets."""
    if sw.r == 0:
        return [], []
    cache: dict[float, ComplexArray] = {}

    def eig(w: float) -> ComplexArray:
        if w not in cache:
            cache[w] = sw.eig(w)
        return cache[w]

    def count(w: float) -> int:
        return int(np.sum(np.abs(eig(w)) > 1.0))

    def dist(w: float) -> float:
        mu = eig(w)
        return float(np.min(np.abs(np.abs(mu) - 1.0))) if mu.size else math.inf

    found: list[tuple[float, complex]] = []
    marginal: list[float] = []

    def record(w: float, ranks: range | None = None) -> None:
        """The eigenvalue(s) of modulus rank ``ranks`` (descending) at ``w``: the ones that cross."""
        mu = eig(w)
        if ranks is None:  # a tangency: the eigenvalue closest to the circle
            found.append((w, complex(mu[int(np.argmin(np.abs(np.abs(mu) - 1.0)))])))
            return
        order = np.argsort(-np.abs(mu), kind="stable")
        for k in ranks:
            found.append((w, complex(mu[order[k]])))

    brackets: list[tuple[float, float, int, int]] = []

    def bisect(lo: float, hi: float, clo: int, chi: int, depth: int = 0, rtol: float = 1e-4,
               out: list | None = None) -> None:
        if clo == chi:
            return
        if hi / lo - 1.0 < rtol or depth > 60:
            (brackets if out is None else out).append((lo, hi, clo, chi))
            return
        mid = math.sqrt(lo * hi)
        cm = count(mid)
        bisect(lo, mid, clo, cm, depth + 1, rtol, out)
        bisect(mid, hi, cm, chi, depth + 1, rtol, out)

    def resolved(wa: float, wb: float, ca: int, cb: int) -> bool:
        """The eigenvalue(s) that cross (ranks min(ca,cb)..max(ca,cb)-1 by modulus) leave the
        unit circle by more than MARGINAL_MODULUS at one end of the bracket."""
        ma = np.sort(np.abs(eig(wa)))[::-1]
        mb = np.sort(np.abs(eig(wb)))[::-1]
        ks = range(min(ca, cb), max(ca, cb))
        return any(max(abs(ma[k] - 1.0), abs(mb[k] - 1.0)) > MARGINAL_MODULUS for k in ks)

    counts = [count(float(w)) for w in ws]
    dists = [dist(float(w)) for w in ws]
    for i in range(len(ws) - 1):
        if counts[i] == counts[i + 1]:
            continue
        if resolved(float(ws[i]), float(ws[i + 1]), counts[i], counts[i + 1]):
            bisect(float(ws[i]), float(ws[i + 1]), counts[i], counts[i + 1])
        else:
            marginal.append(float(math.sqrt(ws[i] * ws[i + 1])))
    # tangencies / double crossings inside one grid interval
    for i in range(1, len(ws) - 1):
        if counts[i - 1] == counts[i] == counts[i + 1] and dists[i] <= dists[i - 1] and dists[i] <= dists[i + 1] \
                and dists[i] < 0.05 and min(dists[i - 1], dists[i + 1]) > MARGINAL_MODULUS:
            lo, hi = math.log(ws[i - 1]), math.log(ws[i + 1])
            res = minimize_scalar(lambda u: dist(math.exp(u)), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12})
            wm = math.exp(float(res.x))
            cm = count(wm)
            if cm != counts[i]:
                bisect(float(ws[i - 1]), wm, counts[i - 1], cm)
                bisect(wm, float(ws[i + 1]), cm, counts[i + 1])
            elif dist(wm) < 1e-9:
                record(wm)
    # coarse brackets (1e-4): estimate tau = arg(mu) / w; refine to 1e-8 only those that can be the
    # smallest (the secant polish in delay_margin does the rest)
    est = []
    for lo, hi, clo, chi in brackets:
        w = math.sqrt(lo * hi)
        mu = eig(w)
        order = np.argsort(-np.abs(mu), kind="stable")
        th = [float(np.angle(mu[order[k]])) % (2 * np.pi) for k in range(min(clo, chi), max(clo, chi))]
        wrap = any(t < 1e-2 or t > 2 * np.pi - 1e-2 for t in th)
        est.append((min(th) / w if not wrap else 0.0, lo, hi, clo, chi))
    if est:
        tmin = min(e[0] for e in est if e[0] > 0) if any(e[0] > 0 for e in est) else 0.0
        for t, lo, hi, clo, chi in est:
            if t <= 1.02 * tmin:
                fine: list = []
                bisect(lo, hi, clo, chi, rtol=1e-8, out=fine)
                for a, b, ca, cb in fine:
                    record(math.sqrt(a * b), range(min(ca, cb), max(ca, cb)))
            else:
                record(math.sqrt(lo * hi), range(min(clo, chi), max(clo, chi)))
    return found, marginal


def _polish_crossing(A0: FloatArray, A1: FloatArray, dist: bool, tau0: float, w0: float) -> tuple[float, float]:
    """Refine a crossing ``(tau0, w0)`` by a secant iteration on ``Re s(tau) = 0``.

    ``s(tau)`` is the centroid of the roots inside a small circle around
    ``j w0`` (contour integrals, so a multiple or defective root - e.g. the
    directed chain (2.59), where ``L + G`` is a Jordan block - is as accurate
    as a simple one).  Returns the input when the iteration does not settle.
    """
    if w0 <= 0 or not math.isfinite(tau0) or tau0 <= 0:
        return tau0, w0
    r = 1e-3 * (1.0 + w0)

    def root(t: float, c: complex) -> complex:
        m, z, _ = _contour_moments(_Char(A0, A1, t, dist), c, r)
        return z if math.isfinite(m) else complex(math.nan)

    t0, t1 = tau0, tau0 * (1 + 1e-6)
    z0 = root(t0, 1j * w0)
    z1 = root(t1, z0) if np.isfinite(z0) else complex(math.nan)
    for _ in range(12):
        if not (np.isfinite(z0) and np.isfinite(z1)) or z1.real == z0.real:
            break
        t2 = t1 - z1.real * (t1 - t0) / (z1.real - z0.real)
        if not (0 < t2 and abs(t2 - tau0) <= 1e-2 * tau0):
            break
        z2 = root(t2, z1)
        t0, z0, t1, z1 = t1, z1, t2, z2
        if np.isfinite(z1) and abs(t1 - t0) <= 1e-13 * t1:
            break
    if np.isfinite(z1) and abs(z1.real) <= 1e-9 * (1.0 + abs(z1)) and abs(t1 - tau0) <= 1e-2 * tau0:
        return float(t1), float(abs(z1.imag))
    return tau0, w0


def _alpha(A0: FloatArray, A1: FloatArray, tau: float, distributed: bool) -> float:
    r = characteristic_roots(A0, A1, tau, distributed, count=2)
    return float(np.max(r.roots.real))


def delay_margin(
    A0: ArrayLike,
    A1: ArrayLike,
    distributed: bool = False,
    *,
    n_grid: int = 400,
    omega_min: float | None = None,
    omega_max: float | None = None,
    verify: bool = True,
) -> DelayMarginResult:
    """Smallest delay ``tau >= 0`` at which a characteristic root reaches the imaginary axis.

    Retarded (``x' = A0 x + A1 x(t - tau)``): ``s = j w`` is a root for some
    delay iff an eigenvalue ``mu`` of ``(j w I - A0)^-1 A1`` has ``|mu| = 1``;
    then ``tau = (arg mu mod 2 pi) / w`` (plus ``2 pi k / w``).  Distributed
    (``x' = A0 x + A1 int_{-tau}^0 x(t+s) ds``): the same with
    ``mu`` = eigenvalues of ``(w^2 I + j w A0 + A1)^-1 A1`` (the delay enters
    only through ``z = e^{-j w tau}``, linearly), plus real roots through
    ``s = 0`` at the ``tau > 0`` with ``det(A0 + tau A1) = 0``.

    The frequencies with ``|mu| = 1`` are bracketed on a log grid over
    ``[omega_min, omega_max]`` (``omega_max`` is a bound beyond which
    ``|mu| < 1``) by changes in the number of eigenvalues outside the unit
    circle, then bisected to 1e-4, and those whose delay can be the smallest to
    1e-8 (a bracket across which the crossing
    eigenvalue's modulus stays within ``MARGINAL_MODULUS`` = 1e-6 of 1 is not
    resolved above rounding and is only mentioned in ``message``: this is
    the boundary case ``beta = 1`` with a defective ``J`` whose eigenvalues
    are real); tangencies are searched at local minima of
    ``min ||mu| - 1|``.  The smallest crossings (within 2 %) are polished by a secant
    iteration on the real part of the root near ``j w`` (contour-integral
    centroid, robust for multiple roots).  The smallest candidate is checked with
    :func:`rightmost_roots` at ``tau (1 -+ 2e-3)``; if the system is not
    stable just below it, the margin is recomputed by scanning the rightmost
    root on ``[0, tau]`` and bisecting (``method = 'scan'``).

    Returns
    -------
    DelayMarginResult
        ``tau = inf`` if no crossing exists (delay-independent); ``tau = 0``
        with ``stable_at_zero = False`` if the system is unstable at ``tau = 0``.
    """
    A0m, A1m = _pair(A0, A1)
    dist = bool(distributed)
    a_zero = spectral_abscissa(A0m if dist else A0m + A1m)
    if a_zero >= 0:
        return DelayMarginResult(
            0.0, math.nan, False, False, (), None, None, "unstable-at-zero", dist,
            f"unstable at tau = 0 (rightmost eigenvalue real part {a_zero:.6g} >= 0 of "
            f"{'A0' if dist else 'A0 + A1'}); delay margin reported as 0",
        )
    blocks = _blocks(A0m, A1m)
    sweeps = [_Sweep(b.A0, b.A1, dist) for b in blocks]
    lo, hi = _omega_range(sweeps, omega_min, omega_max)
    ws = _grid(lo, hi, n_grid)
    cands: list[tuple[float, float]] = []
    marginal: list[float] = []
    for sw in sweeps:
        found, marg = _unit_crossings(sw, ws)
        marginal.extend(marg)
        for w, mu in found:
            th = float(np.angle(mu)) % (2 * np.pi)
            cands.append((th / w, w))
    note = ""
    if marginal:
        note = (f"; {len(marginal)} unresolved near-unit-modulus bracket(s) at w <= {max(marginal):.3g} rad/s "
                f"(|mu| within {MARGINAL_MODULUS:g} of 1, rounding level: a boundary case) were not counted")
    if dist:
        # real roots through s = 0: det(A0 + tau A1) = 0, tau > 0
        with np.errstate(all="ignore"):
            gev = sla.eigvals(A0m, -A1m)
        for t in gev:
            if np.isfinite(t) and abs(t.imag) <= 1e-9 * (1 + abs(t)) and t.real > 0:
                cands.append((float(t.real), 0.0))
    cands = sorted(set(cands))
    if cands:
        # polish the candidates that can be the smallest (the rest are only estimates, to ~1e-4)
        near = [c for c in cands if c[0] <= 1.02 * cands[0][0]][:8]
        cands = sorted([_polish_crossing(A0m, A1m, dist, t, w) for t, w in near] + cands[len(near):])
    if not cands:
        return DelayMarginResult(
            math.inf, math.nan, True, True, (), None, None, "frequency-sweep", dist,
            f"no imaginary-axis crossing for w in [{lo:.3g}, {hi:.3g}] rad/s: stable for every tau >= 0" + note,
        )
    tau_s, w_s = cands[0]
    method = "frequency-sweep"
    vb = va = None
    if verify:
        vb = _alpha(A0m, A1m, tau_s * (1 - 2e-3), dist) < 0
        if not vb:
            # a crossing was missed: scan the rightmost root on [0, tau_s] and bisect
            ts = np.linspace(0.0, tau_s, 41)[1:]
            prev = 0.0
            for t in ts:
                if _alpha(A0m, A1m, float(t), dist) >= 0:
                    a, b = prev, float(t)
                    for _ in range(40):
                        m = 0.5 * (a + b)
                        if _alpha(A0m, A1m, m, dist) >= 0:
                            b = m
                        else:
                            a = m
                    tau_s, w_s, method = b, math.nan, "scan"
                    r = characteristic_roots(A0m, A1m, b, dist, count=2).roots
                    w_s = float(abs(r[0].imag))
                    break
                prev = float(t)
            vb = _alpha(A0m, A1m, tau_s * (1 - 2e-3), dist) < 0
        va = _alpha(A0m, A1m, tau_s * (1 + 2e-3), dist) > 0
    msg = (f"first crossing at tau = {tau_s:.6g} s, w = {w_s:.6g} rad/s"
           + ("" if va is None or va else " (the root touches the axis and returns: no change of stability there)")
           + note)
    return DelayMarginResult(
        float(tau_s), float(w_s), True, False, tuple(cands), vb, va, method, dist, msg,
    )


# =============================================================================
# Theorem 4: LMIs
# =============================================================================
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
    import cvxpy as cp

    P = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    cons = build(cp, P, S)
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


def _sym(cp, M):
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

    def build(cp, P, S):
        F1 = P @ A + A.T @ P
        F2 = cp.bmat([[beta * S, P @ A], [A.T @ P, -beta * S]])
        return [P >> I1, S >> I1, _sym(cp, F1) << -I1, _sym(cp, F2) << -I2]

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
    tau = _as_tau(tau)
    n = A0m.shape[0]
    I1, I2 = np.eye(n), np.eye(2 * n)

    def build(cp, P, S):
        cons = [P >> I1, S >> I1]
        if tau == 0.0:
            cons.append(_sym(cp, P @ A0m + A0m.T @ P) << -I1)
        else:
            F = cp.bmat([[P @ A0m + A0m.T @ P + tau * S, P @ A1m], [A1m.T @ P, -S / tau]])
            cons.append(_sym(cp, F) << -I2)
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
    and ``tau_hi`` if feasible there.  A lower bound on the distributed-delay margin.
    """
    A0m, A1m = _pair(A0, A1)
    tau_hi = _as_tau(tau_hi, "tau_hi")
    if tau_hi == 0.0:
        raise DelayError("tau_hi must be > 0; pass the upper end of the delay range to search.")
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
