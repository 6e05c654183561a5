r"""Model-free off-policy IRL: Algorithms 3 and 4 (seed eqs. 4.38-4.55).

The code is split so that the learners cannot read the model:

* :func:`~uavgames.hinf.data.collect_data` (:mod:`uavgames.hinf.data`, re-exported
  here) is the laboratory: it simulates the *true* plant under a behaviour
  policy and probing signals and returns a :class:`StateData` or an
  :class:`OutputData` object -- sampled signals only.
* :func:`alg3` (state data) and :func:`alg4` (output data) receive that data
  object and the design choices (``Q`` or ``k``, ``R``, ``gamma``, the initial
  gain, ``C``); never ``A``, ``B`` or ``D``.

Both learners run :func:`~uavgames.linalg.policy_iteration` and solve, once
per iteration, the least-squares problem (4.48)-(4.55) built from the same
data (off-policy):

.. math::

    [\bar z(t+T) - \bar z(t)]' \mathrm{svec}(P_k)
    - 2\gamma^2 \Big(\int z\otimes d\Big)' \mathrm{vec}(G_{k+1})
    - 2 \Big(\int z\otimes(u + F_k z)\Big)'(I\otimes R)\,\mathrm{vec}(F_{k+1})
    = \Big(\int z\otimes z\Big)' \mathrm{vec}(\bar Q_k),

``Qbar_k = -F_k' R F_k - Q - gamma^2 G_k' G_k`` (4.41), over ``s1`` data
groups (intervals of length ``T``), with the integrals computed by the learner
from the samples (composite Simpson rule).  Here ``z = x`` for Algorithm 3 and
the output-derivative coordinates for Algorithm 4.  Differences from the
seed's printed (4.48)-(4.55) -- the gamma^2 missing from (4.53), the sign of
(4.54), the size n(n+1)/2 -- are in docs/seed-notes.md (H5-H7).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import NotPersistentlyExcitingError, NotStabilizingError, RiccatiError, ShapeError
from uavgames.hinf.data import OutputData, ProbingNoise, StateData, collect_data
from uavgames.hinf.result import IterationRecord
from uavgames.linalg import (
    PolicyIteration,
    as_matrix,
    as_positive_scalar,
    is_psd,
    policy_iteration,
    quad_basis,
    require_pd,
    require_psd,
    right_inverse,
    tri_size,
    unsvec,
    unvec,
)

__all__ = [
    # the laboratory, from uavgames.hinf.data
    "ProbingNoise",
    "StateData",
    "OutputData",
    "collect_data",
    # the learners
    "LearningResult",
    "alg3",
    "alg4",
    "min_data_groups",
    "fd_weights",
    "output_derivatives",
]

FloatArray = NDArray[np.float64]


def min_data_groups(n: int, m: int, p: int) -> int:
    """Number of unknowns of (4.55): ``n(n+1)/2 + n p + n m`` (Remark 15)."""
    return tri_size(n) + n * p + n * m


# --------------------------------------------------------------------------- least squares core


def _simpson(steps: int, dt: float) -> FloatArray:
    w = np.ones(steps + 1)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return w * dt / 3.0


@dataclass(frozen=True)
class _Regressors:
    dzq: FloatArray  # (s1, r(r+1)/2)
    Izz: FloatArray  # (s1, r*r)  kron(z, z)
    Izu: FloatArray  # (s1, r*m)  kron(z, u)
    Izd: FloatArray  # (s1, r*p)  kron(z, d)


def _regressors(Z: FloatArray, U: FloatArray, Dd: FloatArray, starts, steps: int, dt: float) -> _Regressors:
    idx = np.asarray(starts)[:, None] + np.arange(steps + 1)[None, :]
    w = _simpson(steps, dt)
    zw = Z[idx]  # (s1, steps+1, r)

    def integ(a, b):
        return np.einsum("j,sja,sjb->sab", w, a, b).reshape(a.shape[0], -1)

    zq = quad_basis(Z[np.asarray(starts)]), quad_basis(Z[np.asarray(starts) + steps])
    return _Regressors(dzq=zq[1] - zq[0], Izz=integ(zw, zw), Izu=integ(zw, U[idx]), Izd=integ(zw, Dd[idx]))


@dataclass(frozen=True)
class _Fit:
    """What one least-squares policy evaluation (4.53) finds besides ``P_k``."""

    F: FloatArray  # F_(k+1)
    G: FloatArray  # G_(k+1)
    ls_residual: float
    ls_condition: float


def _policy_iteration(reg: _Regressors, Qz, R, gamma, F0, *, who: str, tol: float, max_iter: int,
                      rcond: float, max_residual: float) -> tuple[PolicyIteration, int]:
    """Iterate (4.44)/(4.47) by least squares on fixed data; return the run and the number of unknowns.

    The gains of iteration k are ``(F_k, G_k)`` (``G_0 = 0``); each step's ``gains`` are
    ``(F_(k+1), G_(k+1))`` and its ``info`` is a :class:`_Fit`.
    """
    s1 = reg.dzq.shape[0]
    r = F0.shape[1]
    m = F0.shape[0]
    p = reg.Izd.shape[1] // r
    nP = tri_size(r)
    n_unknowns = nP + r * p + r * m
    if s1 < n_unknowns:
        raise NotPersistentlyExcitingError(
            f"{who}: {s1} data groups for {n_unknowns} unknowns (n(n+1)/2 + n p + n m with n = {r}, p = {p}, "
            f"m = {m}, Remark 15); collect at least {n_unknowns} groups (about twice that is a safe choice)."
        )
    IR = np.kron(np.eye(r), R)
    cond0: list[float] = []  # condition number of iteration 0 (for the divergence message)

    def evaluate(k, gains):
        F, G = gains
        Izv = reg.Izu + reg.Izz @ np.kron(np.eye(r), F).T  # int z kron (u + F_k z)
        Phi = np.hstack([reg.dzq, -2.0 * gamma**2 * reg.Izd, -2.0 * Izv @ IR])
        Qbar = -F.T @ R @ F - Qz - gamma**2 * (G.T @ G)
        Psi = reg.Izz @ Qbar.reshape(-1)
        scale = np.linalg.norm(Phi, axis=0)
        if np.any(scale == 0):
            raise NotPersistentlyExcitingError(
                f"{who}: iteration {k}: {int(np.sum(scale == 0))} regressor column(s) are identically zero (a "
                "state, input or disturbance channel is never excited); add probing noise on every input and "
                "disturbance channel."
            )
        Phis = Phi / scale
        sv = np.linalg.svd(Phis, compute_uv=False)
        cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
        if not sv[-1] > rcond * sv[0]:
            rank = int(np.sum(sv > rcond * sv[0]))
            if k > 0:
                raise RiccatiError(
                    f"{who}: iteration {k}: the same data were exciting at iteration 0 (condition number "
                    f"{cond0[0]:.3g}) but the iterate F_k (||F_k||_F = {np.linalg.norm(F):.3g}, "
                    f"||F_0||_F = {np.linalg.norm(F0):.3g}) makes Phi singular (condition {cond:.3g}): the iteration "
                    f"diverges. gamma = {gamma:.6g} is probably at or below the critical level gamma*; increase gamma."
                )
            raise NotPersistentlyExcitingError(
                f"{who}: iteration {k}: the least-squares matrix Phi of (4.53) ({s1} x {n_unknowns}) has numerical "
                f"rank {rank} < {n_unknowns} (condition number {cond:.3g} > 1/rcond = {1 / rcond:.3g}): the data are "
                "not persistently exciting. Use more data groups, richer probing noise (more sines, wider band) "
                "or a longer interval T."
            )
        if k == 0:
            cond0.append(cond)
        theta_s, *_ = np.linalg.lstsq(Phis, Psi, rcond=None)
        theta = theta_s / scale
        resid = float(np.linalg.norm(Phi @ theta - Psi) / max(np.linalg.norm(Psi), np.finfo(float).tiny))
        if not resid <= max_residual:
            raise NotPersistentlyExcitingError(
                f"{who}: iteration {k}: the data do not fit the Bellman equation (4.44)/(4.47): relative "
                f"least-squares residual {resid:.3g} > {max_residual:.3g}. The sampling is too coarse for the "
                "plant (use more steps per interval) or, for Algorithm 4, the output derivatives contain input "
                "terms (use fewer derivative blocks, n_blocks)."
            )
        P = unsvec(theta[:nP])
        if not is_psd(P, 1e-8):
            w = np.linalg.eigvalsh(P)
            if k == 0:
                raise NotStabilizingError(
                    f"{who}: the value P_0 of the initial gain, learned from the data, is not positive "
                    f"semidefinite (smallest eigenvalue {w[0]:.3g}); the initial gain does not stabilize the "
                    "plant. Pass a stabilizing F0."
                )
            raise RiccatiError(
                f"{who}: iteration {k}: the learned P_k is not positive semidefinite (smallest eigenvalue "
                f"{w[0]:.3g}); gamma = {gamma:.6g} is probably at or below the critical level gamma*. Increase gamma."
            )
        return P, _Fit(F=unvec(theta[nP + r * p:], (m, r)), G=unvec(theta[nP:nP + r * p], (p, r)),
                       ls_residual=resid, ls_condition=cond)

    # stop on F and P (the seed's F-only test stops at k = 0 when F0 is already optimal for G = 0)
    run = policy_iteration(
        evaluate, lambda k, P, fit, gains: (fit.F, fit.G), (F0, np.zeros((p, r))), tol=tol, max_iter=max_iter,
        who=who, gain_of=lambda g: g[0], step_label="||F_(k+1) - F_k||_F",
        advice="increase max_iter or gamma, or collect more (and richer) data.",
    )
    return run, n_unknowns


@dataclass(frozen=True, eq=False)
class LearningResult:
    """Result of :func:`alg3` or :func:`alg4` (computed from data only).

    Attributes
    ----------
    method : str
        ``"alg3"`` or ``"alg4"``.
    F, G : ndarray
        Learned ``F_{k+1}`` and ``G_{k+1}`` (alg3: on x, (m, n), (p, n); alg4: ``F~``, ``G~`` on
        ``Y = [y; y'; ...]``, (m, nu q), (p, nu q)).
    P : ndarray
        Learned ``P_k`` (alg3: (n, n); alg4: ``P~`` (nu q, nu q)).
    K, N : ndarray or None
        alg3: OPFB gains ``F C+``, ``G C+`` (Algorithm 3 step 4); alg4: None (the control is ``u = -F~ Y``).
    iterations : int
    converged : bool
    history : tuple of IterationRecord
    n_groups, n_unknowns : int
        Data groups used and the count n(n+1)/2 + np + nm of unknowns (n -> nu q for alg4 without reduction).
    ls_residual, ls_condition : float
        Relative least-squares residual and condition number of the last iteration.
    n_blocks : int
        alg4: number of blocks ``nu`` in ``Y = [y; y'; ...; y^(nu-1)]`` (1 for alg3).
    basis : ndarray or None
        alg4: orthonormal basis ``U`` (nu q, n) of the data subspace, ``Y = U z``.
    """

    method: str
    F: FloatArray
    G: FloatArray
    P: FloatArray
    K: FloatArray | None
    N: FloatArray | None
    iterations: int
    converged: bool
    history: tuple[IterationRecord, ...]
    n_groups: int
    n_unknowns: int
    ls_residual: float
    ls_condition: float
    n_blocks: int = 1
    basis: FloatArray | None = None


def _records(run: PolicyIteration, X0z, coords) -> tuple[IterationRecord, ...]:
    """One record per iteration: ``coords(F, G) -> (F, K, N)`` of the record, cost ``tr(P_k X0z)``."""
    out = []
    for s in run.steps:
        F, K, N = coords(*s.gains)
        out.append(IterationRecord(k=s.k, F=readonly(F), K=readonly(K), N=readonly(N),
                                   cost=float(np.trace(s.P @ X0z)), step=s.gain_step,
                                   extra=MappingProxyType({"ls_residual": s.info.ls_residual,
                                                           "ls_condition": s.info.ls_condition})))
    return tuple(out)


def alg3(
    data: StateData,
    Q: ArrayLike,
    R: ArrayLike,
    gamma: float,
    F0: ArrayLike,
    C: ArrayLike,
    *,
    X0: ArrayLike | None = None,
    tol: float = 1e-10,
    max_iter: int = 50,
    rcond: float = 1e-10,
    max_residual: float = 1e-4,
) -> LearningResult:
    """Algorithm 3: off-policy IRL from state data (4.38)-(4.44), least squares (4.48)-(4.55).

    Parameters
    ----------
    data : StateData
        From :func:`collect_data` (``measure="state"``); the only plant information used.
    Q, R, gamma :
        Design weights and attenuation level (4.5).
    F0 : array_like, shape (m, n)
        Initial stabilizing gain (step 1); ``G_0 = 0``.
    C : array_like, shape (q, n)
        Output matrix (known sensors, Remark 14) for ``K = F C+``.
    X0 : array_like, optional
        For the cost ``J_k = tr(P_k X0)``; identity by default.
    tol : float, default 1e-10
        Stop when ``||F_{k+1} - F_k||_F <= tol max(1, ||F_{k+1}||_F)`` and
        ``||P_k - P_{k-1}||_F <= tol max(1, ||P_k||_F)``.
    rcond : float, default 1e-10
        Smallest admissible ``sigma_min / sigma_max`` of the column-scaled Phi.
    max_residual : float, default 1e-4
        Largest admissible relative least-squares residual (data consistency).

    Raises
    ------
    NotPersistentlyExcitingError
        Fewer groups than unknowns, rank-deficient Phi, or inconsistent data.
    NotStabilizingError
        The learned P_0 is not PSD (F0 does not stabilize the plant).
    RiccatiError
        A later P_k is not PSD (gamma at or below gamma*).
    ConvergenceError
        Not converged within ``max_iter``.
    """
    if not isinstance(data, StateData):
        raise TypeError("alg3 needs StateData (collect_data(..., measure='state')).")
    n = data.x.shape[1]
    m = data.u.shape[1]
    Q = require_psd("Q", as_matrix("Q", Q, (n, n)))
    R = require_pd("R", as_matrix("R", R, (m, m)))
    gamma = as_positive_scalar("gamma", gamma)
    F0 = as_matrix("F0", F0, (m, n))
    C = as_matrix("C", C, (None, n))
    Cp = right_inverse(C)
    X0 = np.eye(n) if X0 is None else as_matrix("X0", X0, (n, n))
    reg = _regressors(np.asarray(data.x), np.asarray(data.u), np.asarray(data.d), data.starts, data.steps, data.dt)
    run, nu = _policy_iteration(reg, Q, R, gamma, F0, who="alg3", tol=tol, max_iter=max_iter, rcond=rcond,
                                max_residual=max_residual)
    recs = _records(run, X0, lambda F_, G_: (F_, F_ @ Cp, G_ @ Cp))
    F, G = run.gains
    last = run.steps[-1].info
    return LearningResult(method="alg3", F=readonly(F), G=readonly(G), P=readonly(run.P), K=readonly(F @ Cp),
                          N=readonly(G @ Cp), iterations=run.iterations, converged=True, history=recs,
                          n_groups=data.n_groups, n_unknowns=nu, ls_residual=last.ls_residual,
                          ls_condition=last.ls_condition)


# --------------------------------------------------------------------------- Algorithm 4


def fd_weights(order: int, half_width: int) -> FloatArray:
    """Central finite-difference weights ``w_s``, ``s = -h..h``: ``y^(order)(t) ~ sum_s w_s y(t + s dt) / dt^order``.

    Exact for polynomials of degree ``2 h``: the Taylor-series construction the
    seed sketches after (4.45), extended to ``2 h + 1`` points.
    """
    h = int(half_width)
    if order < 0 or order > 2 * h:
        raise ShapeError(f"a {2 * h + 1}-point stencil gives derivatives of order 0..{2 * h}, not {order}.")
    s = np.arange(-h, h + 1, dtype=float)
    V = np.vander(s, 2 * h + 1, increasing=True).T  # V[k, j] = s_j^k
    rhs = np.zeros(2 * h + 1)
    rhs[order] = float(np.prod(np.arange(1, order + 1)))  # k! delta_{k,order}
    return np.linalg.solve(V, rhs)


def output_derivatives(y: ArrayLike, dt: float, n_blocks: int, half_width: int = 3) -> FloatArray:
    """``Y = [y; y'; ...; y^(n_blocks-1)]`` at every sample by central differences.

    Returns an array (N, n_blocks q); the first and last ``half_width`` rows are
    zero (no centred stencil there) and must not be used.
    """
    y = np.asarray(y, float)
    N, q = y.shape
    h = int(half_width)
    Y = np.zeros((N, n_blocks * q))
    Y[:, :q] = y
    for j in range(1, n_blocks):
        w = fd_weights(j, h)
        acc = np.zeros((N - 2 * h, q))
        for s, ws in zip(range(-h, h + 1), w):
            acc += ws * y[h + s:N - h + s]
        Y[h:N - h, j * q:(j + 1) * q] = acc / dt**j
    return Y


def _numerical_rank(M: FloatArray, rank_tol: float) -> tuple[int, FloatArray]:
    """Numerical rank of the column-scaled ``M`` and its singular values relative to the largest."""
    scale = np.linalg.norm(M, axis=0)
    scale[scale == 0] = 1.0
    s = np.linalg.svd(M / scale, compute_uv=False)
    return int(np.sum(s > rank_tol * s[0])), s / s[0]


def alg4(
    data: OutputData,
    R: ArrayLike,
    gamma: float,
    k: float,
    K0: ArrayLike,
    n_states: int,
    *,
    n_blocks: int | None = None,
    reduce: bool = True,
    half_width: int = 3,
    rank_tol: float = 1e-6,
    tol: float = 1e-10,
    max_iter: int = 50,
    rcond: float = 1e-10,
    max_residual: float = 1e-4,
) -> LearningResult:
    """Algorithm 4: off-policy IRL from output data only (4.45)-(4.47), ``Q = k C'C``.

    The learner forms ``Y = [y; y'; ...; y^(nu-1)]`` from the sampled outputs by
    central finite differences (:func:`output_derivatives`) and runs the
    least-squares iteration of :func:`alg3` on it, with ``Qhat = k [I 0 ..]'[I 0 ..]``
    (``x'Qx = k y'y``) and the initial gain ``F~_0 = [K0, 0, ..., 0]`` (``u = -K0 y``).

    What is right and what the seed writes differ in two places (docs/seed-notes.md, H9-H10):

    * ``P~ = O_L' P O_L`` has ``nu q (nu q + 1)/2`` entries but ``Y`` only spans the
      ``n``-dimensional range of ``O``: the full least squares (``reduce=False``, the
      seed's literal (4.47)) is rank deficient.  With ``reduce=True`` (default) the
      learner finds an orthonormal basis ``U`` of the span of its ``Y`` samples
      (SVD of the data, rank ``n_states``), iterates on ``z = U'Y`` and returns
      ``F~ = F_z U'`` -- the minimum-norm solution, unique on the data subspace.
    * ``Y = O x`` holds only while the derivatives used contain no input terms
      (``C A^j B = 0``, ``C A^j D = 0`` for ``j <= nu - 2``).  ``n_blocks=None`` picks
      the smallest ``nu`` for which the samples of ``Y`` have rank ``n_states``; a
      rank above ``n_states`` means input terms and raises.  The seed's choice is
      ``n_blocks = n_states``.

    Parameters
    ----------
    data : OutputData
        From :func:`collect_data` (``measure="output"``).
    R, gamma :
        Weights and attenuation level.
    k : float
        ``Q = k C'C``.
    K0 : array_like, shape (m, q)
        Initial stabilizing output-feedback gain (behaviour ``u = -K0 y + e``).
    n_states : int
        State dimension n (the seed's "n-dimensional observable system", Theorem 8).

    Raises
    ------
    NotPersistentlyExcitingError
        Too few groups, rank-deficient Phi (e.g. ``reduce=False``), Y of rank < n (not
        observable / not exciting) or > n (input terms in the derivatives), or inconsistent data.
    NotStabilizingError, RiccatiError, ConvergenceError
        As for :func:`alg3`.
    """
    if not isinstance(data, OutputData):
        raise TypeError("alg4 needs OutputData (collect_data(..., measure='output')).")
    y = np.asarray(data.y)
    q = y.shape[1]
    m = data.u.shape[1]
    n = int(n_states)
    R = require_pd("R", as_matrix("R", R, (m, m)))
    gamma = as_positive_scalar("gamma", gamma)
    k = as_positive_scalar("k", k)
    K0 = as_matrix("K0", K0, (m, q))
    h = int(half_width)
    starts = np.asarray(data.starts)
    if starts[0] - h < 0 or starts[-1] + data.steps + h > y.shape[0] - 1:
        raise ShapeError(f"alg4: the data need {h} guard samples before the first and after the last group for the "
                         f"finite-difference stencil; collect with guard >= {h}.")
    idx = (starts[:, None] + np.arange(data.steps + 1)[None, :]).ravel()

    def blocks(nu: int):
        Y = output_derivatives(y, data.dt, nu, h)
        rank, sv = _numerical_rank(Y[idx], rank_tol)
        return Y, rank, sv

    if n_blocks is None:
        nu = 1
        Y, rank, sv = blocks(nu)
        while rank < n and nu < n:
            nu += 1
            Y, rank, sv = blocks(nu)
    else:
        nu = int(n_blocks)
        if nu < 1:
            raise ShapeError(f"n_blocks must be >= 1, got {n_blocks}.")
        Y, rank, sv = blocks(nu)
    if rank < n:
        raise NotPersistentlyExcitingError(
            f"alg4: Y = [y; ...; y^({nu - 1})] spans only {rank} < n = {n} dimensions in the data (relative singular "
            f"values {np.array2string(sv[:n + 1], precision=2)}): (A, C) is not observable with {nu} blocks or the "
            "data are not exciting; add derivative blocks, probing noise, or use Algorithm 3."
        )
    if rank > n:
        raise NotPersistentlyExcitingError(
            f"alg4: Y = [y; ...; y^({nu - 1})] spans {rank} > n = {n} dimensions in the data (relative singular "
            f"values {np.array2string(sv[:rank + 1], precision=2)}): the output derivatives contain input terms "
            "(C A^j B u or C A^j D d), so Y = O x (4.45) does not hold. Use fewer derivative blocks (n_blocks) "
            "or Algorithm 3 with state data."
        )
    Qhat = np.zeros((nu * q, nu * q))
    Qhat[:q, :q] = k * np.eye(q)
    Ft0 = np.zeros((m, nu * q))
    Ft0[:, :q] = K0
    if reduce:
        scale = np.linalg.norm(Y[idx], axis=0)
        scale[scale == 0] = 1.0
        _, _, Vt = np.linalg.svd(Y[idx] / scale, full_matrices=False)
        U, _ = np.linalg.qr(scale[:, None] * Vt[:n].T)  # orthonormal basis of the data span, (nu q, n)
    else:
        U = np.eye(nu * q)
    Z = Y @ U
    y0 = Y[starts[0]]
    z0 = U.T @ y0
    reg = _regressors(Z, np.asarray(data.u), np.asarray(data.d), starts, data.steps, data.dt)
    run, nunk = _policy_iteration(reg, U.T @ Qhat @ U, R, gamma, Ft0 @ U, who="alg4", tol=tol, max_iter=max_iter,
                                  rcond=rcond, max_residual=max_residual)
    # back to Y coordinates: F~ = F_z U', G~ = G_z U' (the record's K is F~)
    recs = _records(run, np.outer(z0, z0), lambda F_, G_: (F_ @ U.T, F_ @ U.T, G_ @ U.T))
    Fz, Gz = run.gains
    last = run.steps[-1].info
    return LearningResult(method="alg4", F=readonly(Fz @ U.T), G=readonly(Gz @ U.T), P=readonly(U @ run.P @ U.T),
                          K=None, N=None, iterations=run.iterations, converged=True, history=recs,
                          n_groups=data.n_groups, n_unknowns=nunk, ls_residual=last.ls_residual,
                          ls_condition=last.ls_condition, n_blocks=nu, basis=readonly(U))
